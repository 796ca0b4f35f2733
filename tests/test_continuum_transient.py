"""Transients of model A (momentum, kinematics, fluidity): steady limit, conservation, positivity."""
import math

import numpy as np
import pytest

from continuum import ConvergenceError, example_flow_curve, flow_curve_from_law, solve_steady, solve_transient
from rheology.laws import LAWS

# a shear-weakening Macaulay law (the registry's starting values before the fit to the DEM data), pinned so
# that these tests do not follow the fitted defaults
WEAKENING = {"mu_s": 0.26, "mu_2": 0.9, "I_0": 0.5, "b": 0.2, "I_1": 0.02}


@pytest.fixture(scope="module")
def banded_run():
    # only the end state is compared: a coarse resolution of the linear growth phase is enough
    return solve_transient(example_flow_curve(), 0.04, 40.0, 1.0, n_elements=400, t_end=20000.0,
                           growth_resolution=0.5, time_tol=1e-2)


def test_transient_and_steady_agree_at_steady_state(banded_run):
    steady = solve_steady(example_flow_curve(), 0.04, 40.0, 1.0, n_elements=400).profile
    run = banded_run
    assert run.reached_steady
    assert run.profile.banded and run.profile.band_count == 1
    assert run.profile.mu == pytest.approx(steady.mu, abs=1e-4)
    assert run.profile.delta_v == pytest.approx(steady.delta_v, abs=1e-3)
    # the band grew from the seeded noise: the metric started near zero
    assert run.delta_v[0] < 1e-2 and run.delta_v[-1] > 0.3


def test_transient_conserves_momentum_and_keeps_fluidity_nonnegative(banded_run):
    assert np.abs(banded_run.momentum).max() < 1e-12
    assert (banded_run.profile.fluidity >= 0).all() and (banded_run.profile.I >= 0).all()
    assert np.isfinite(banded_run.residuals).all()
    assert banded_run.iterations >= banded_run.steps > 10


def test_noise_decays_on_a_stable_branch():
    run = solve_transient(example_flow_curve(), 0.2, 40.0, 1.0, n_elements=200, t_end=5000.0)
    assert run.reached_steady
    assert run.profile.delta_v2 < 1e-10
    assert run.profile.mu == pytest.approx((0.26 + 0.2) * (1 + 0.02 / 0.21), abs=1e-8)


def test_transient_below_the_critical_period_stays_homogeneous():
    L = 0.9 * 10 * math.pi  # L_c = 10 pi at I = 0.04, l = 1
    run = solve_transient(example_flow_curve(), 0.04, L, 1.0, n_elements=int(L / 0.1), t_end=5000.0)
    assert run.profile.delta_v < 1e-5 and not run.profile.banded


def test_jammed_band_in_a_transient_has_no_nan():
    flow = flow_curve_from_law(LAWS["macaulay"], 20.0, 1e-3, WEAKENING)
    run = solve_transient(flow, 0.01, 40.0, 0.5, n_elements=450, t_end=20000.0, growth_resolution=0.5,
                          time_tol=1e-2)
    p = run.profile
    assert p.banded and np.isfinite(p.v).all() and np.isfinite(run.mu).all()
    assert (p.fluidity >= 0).all() and p.fluidity.min() < 1e-12 * p.fluidity.max()  # a rigid part
    steady = solve_steady(flow, 0.01, 40.0, 0.5, n_elements=450).profile
    assert p.mu == pytest.approx(steady.mu, abs=1e-4)


def test_a_transient_that_cannot_converge_raises():
    with pytest.raises(ConvergenceError, match="Newton failed or the step collapsed"):
        solve_transient(example_flow_curve(), 0.04, 40.0, 1.0, n_elements=100, t_end=10.0, max_newton=1,
                        tol=1e-300)


def test_transient_bad_inputs_raise():
    with pytest.raises(ValueError, match="rho_b"):
        solve_transient(example_flow_curve(), 0.04, 40.0, 1.0, rho_b=0.0)
    with pytest.raises(ValueError, match="growth"):
        solve_transient(example_flow_curve(), 0.04, 40.0, 1.0, growth=0.5)


def test_two_bands_coarsen_into_one():
    """L = 80, l = 1: the fastest mode (k*^2 ~ -I mu'/(2 l^2), wavelength ~ 44) makes two bands first; they
    merge into the single band of the steady solve (continuum.md section 2, test 10)."""
    run = solve_transient(example_flow_curve(), 0.04, 80.0, 1.0, n_elements=800, t_end=20000.0,
                          growth_resolution=0.3, time_tol=1e-2)
    assert 2 in run.band_count and run.band_count[-1] == 1
    first_two = np.flatnonzero(run.band_count == 2)[0]
    assert (run.band_count[first_two:] <= 2).all()  # no new band after the pair formed
    steady = solve_steady(example_flow_curve(), 0.04, 80.0, 1.0, n_elements=800).profile
    assert run.profile.delta_v == pytest.approx(steady.delta_v, abs=1e-3)
    assert np.abs(run.momentum).max() < 1e-12


def test_linear_growth_follows_the_inertial_dispersion_relation():
    """L = 40 > L_c: only m = 1 grows; in the linear phase Delta v ~ exp(s t) with s the larger root of the
    model-A quadratic (continuum.stability.inertial_growth_rate).  Implicit Euler at dt = 1 adds s dt/2."""
    from continuum.stability import growth_rate, inertial_growth_rate

    flow, k = example_flow_curve(), 2 * math.pi / 40.0
    run = solve_transient(flow, 0.04, 40.0, 1.0, n_elements=100, t_end=350.0, rho_b=0.8, dt_initial=1.0,
                          dt_max=1.0, growth=1.0)
    window = run.times > 150.0
    assert run.delta_v[window].max() < 1e-3  # still linear
    measured = np.polyfit(run.times[window], np.log(run.delta_v[window]), 1)[0]
    expected = inertial_growth_rate(flow, 0.04, 1.0, k, rho_b=0.8)
    assert measured == pytest.approx(expected, rel=5e-3)
    assert expected < 0.5 * growth_rate(flow, 0.04, 1.0, k)  # inertia matters here
    quasistatic = growth_rate(flow, 0.04, 1.0, k)
    assert inertial_growth_rate(flow, 0.04, 1.0, k, rho_b=1e-9) == pytest.approx(quasistatic, rel=1e-6)


def test_band_onset_time_converges_with_the_step_control():
    """The time at which Delta v first exceeds 0.15 converges (first order) as time_tol and growth_resolution
    shrink: 1549 -> 1611 -> 1623 t_i for (1e-2, 0.1), (1e-3, 0.02), (1e-4, 0.005).  Without the growth
    resolution the onset came 14% early."""
    onset = []
    for time_tol, resolution in ((1e-2, 0.1), (1e-3, 0.02)):
        run = solve_transient(example_flow_curve(), 0.04, 40.0, 1.0, n_elements=200, t_end=1700.0,
                              time_tol=time_tol, growth_resolution=resolution)
        onset.append(run.times[np.argmax(run.delta_v > 0.15)])
    assert onset[0] > 1000.0
    assert onset[1] == pytest.approx(onset[0], rel=0.05)
