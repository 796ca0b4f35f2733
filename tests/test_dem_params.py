"""ShearParams: the seed's constants derived from (I, C, K), and clear errors for bad input."""
import math

import pytest

from dem import ShearParams


def test_constants_follow_the_seed():
    p = ShearParams.from_numbers(0.07, 0.3, 1e-3, N=10000)
    assert p.shear_rate == pytest.approx(0.07)      # gdot = I / t_i, t_i = 1
    assert p.f0 == pytest.approx(0.3)               # f0 = C P0 d^2
    assert p.k == pytest.approx(1000.0)             # k = P0 d / K
    assert p.kt == pytest.approx(500.0)
    assert p.eta_b == pytest.approx(20.0)           # 20 P0 t_i / d
    assert p.width == pytest.approx(100.0)          # 100 d for 10^4 grains
    mean_mass = math.pi / 4 * (1 + 0.2**2 / 3)      # <d^2> of a uniform [0.8, 1.2]
    assert p.dt == pytest.approx(math.sqrt(mean_mass / 1000.0) / 20)
    ln = math.log(0.5)
    assert p.alpha == pytest.approx(-ln / math.sqrt(math.pi**2 + ln**2))


@pytest.mark.parametrize("args, name", [
    (dict(I=-0.1, C=0.0, K=1e-3), "I"),
    (dict(I=0.1, C=-1.0, K=1e-3), "C"),
    (dict(I=0.1, C=0.0, K=0.0), "K"),
    (dict(I=0.1, C=0.0, K=1e-3, e=0.0), "restitution"),
    (dict(I=0.1, C=0.0, K=1e-3, mu_p=-0.5), "mu_p"),
    (dict(I=0.1, C=0.0, K=1e-3, polydispersity=1.0), "polydispersity"),
    (dict(I=0.1, C=0.0, K=1e-3, N=0), "N"),
    (dict(I=0.1, C=0.0, K=1e-3, N=4), "width"),
])
def test_bad_input_names_the_parameter(args, name):
    with pytest.raises(ValueError, match=name):
        ShearParams.from_numbers(**args)


@pytest.mark.parametrize("nsteps", [0, -3, 2.5])
def test_advance_rejects_a_bad_step_count(nsteps):
    import dem

    params = ShearParams.from_numbers(0.1, 0.0, 1e-3, N=100)
    with pytest.raises(ValueError, match="nsteps"):
        dem.advance(dem.prepare(params), params, nsteps)


def test_advance_rejects_a_state_of_other_params():
    import dem

    params = ShearParams.from_numbers(0.1, 0.0, 1e-3, N=100)
    with pytest.raises(ValueError, match="n_grains"):
        dem.advance(dem.prepare(params), ShearParams.from_numbers(0.1, 0.0, 1e-3, N=121), 1)


def test_advance_rejects_a_state_of_another_time_step():
    import dataclasses

    import dem

    params = ShearParams.from_numbers(0.1, 0.0, 1e-3, N=100)
    with pytest.raises(ValueError, match="dt"):
        dem.advance(dem.prepare(params), dataclasses.replace(params, dt=params.dt / 2), 1)


def test_a_blown_up_state_is_reported_not_binned():
    import numpy as np

    import dem

    params = ShearParams.from_numbers(0.1, 0.0, 1e-3, N=100)
    state = dem.prepare(params)
    state.gear_pos[3, 0, 0] = np.nan
    state.needs_rebuild = True
    with pytest.raises(ValueError, match="blew up"):
        dem.advance(state, params, 1)
