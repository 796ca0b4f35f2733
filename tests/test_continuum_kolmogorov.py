"""The Kolmogorov flow of the fluidity model (continuum.kolmogorov): the local limit solved independently,
the nonlocal creep into the zones below yield, the transient's approach to the steady state."""
import numpy as np
import pytest

from continuum import example_flow_curve
from continuum.flow_curve import FlowCurve
from continuum.kolmogorov import (
    forced_stress,
    local_forced,
    local_profile,
    solve_forced,
    solve_forced_transient,
    stress_amplitude,
)

MU_S = 0.26
LINEAR = FlowCurve(lambda I: MU_S + I, lambda I: np.ones_like(I), label="mu_s + I")


def test_the_stress_follows_from_the_body_force():
    assert stress_amplitude(0.1, 0.8, 50.0) == pytest.approx(0.8 * 0.1 * 50 / (2 * np.pi))
    assert forced_stress([0.0, 12.5, 25.0], 0.5, 50.0, mu_m=0.1) == pytest.approx([0.6, 0.1, -0.4])


def test_the_local_law_inverts_the_flow_curve_pointwise():
    """mu_loc = mu_s + I: I = |mu| - mu_s where |mu| > mu_s, rigid elsewhere (solved by hand)."""
    p = local_forced(LINEAR, 0.5, 40.0, n_elements=400)
    assert np.allclose(p.I, np.maximum(np.abs(p.mu) - MU_S, 0.0), atol=1e-12)
    assert np.all(np.sign(p.shear_rate[p.I > 0]) == np.sign(p.mu[p.I > 0]))
    # a weakening law: the flowing branch (the largest root) where it exists
    weak = example_flow_curve()
    I = local_profile(weak, [0.5, 0.3])
    assert float(weak.mu(I[0])) == pytest.approx(0.5, rel=1e-9) and I[0] > 0.0607 and I[1] == 0.0


@pytest.mark.parametrize("l", [0.2, 0.05])
def test_the_nonlocal_profile_tends_to_the_local_one_as_l_vanishes(l):
    local = local_forced(LINEAR, 0.5, 40.0, n_elements=800)
    p = solve_forced(LINEAR, 0.5, 40.0, l, n_elements=800)
    error = np.sqrt(np.mean((p.v - local.v) ** 2)) / np.abs(local.v).max()
    assert error < 0.1 * l     # rms velocity error of order l/H (0.0075 at l = 0.2, 0.0021 at l = 0.05)
    flowing = np.abs(p.mu) > MU_S + 0.1
    assert np.allclose(p.I[flowing], local.I[flowing], atol=0.3 * l)


def test_the_nonlocal_law_creeps_below_yield_over_a_length_of_l():
    """Where |mu| < mu_s the local law is rigid; the nonlocal one creeps, decaying the further below
    yield (length l/(mu_s - |mu|)^(1/2)), and more for a larger l."""
    short = solve_forced(LINEAR, 0.5, 40.0, 0.2, n_elements=800)
    long = solve_forced(LINEAR, 0.5, 40.0, 0.8, n_elements=800)
    quarter = np.argmin(np.abs(short.y - 10.0))          # the node mu = 0 at y = H/4
    edge = np.argmin(np.abs(np.abs(short.mu[:quarter]) - (MU_S - 0.02)))   # just below yield
    assert short.I[edge] > 1e-6 and short.I[edge] > 1e3 * short.I[quarter]
    assert long.I[edge] > short.I[edge]


def test_the_transient_relaxes_to_the_steady_state():
    steady = solve_forced(LINEAR, 0.5, 40.0, 0.3, n_elements=400)
    early, late = solve_forced_transient(LINEAR, 0.5, 40.0, 0.3, [0.5, 200.0], n_elements=400)
    assert np.abs(late.I - steady.I).max() < 1e-4 < np.abs(early.I - steady.I).max()
    assert late.t == pytest.approx(200.0)


def test_bad_inputs_are_named():
    with pytest.raises(ValueError, match=r"l = 0.0 is out of range"):
        solve_forced(LINEAR, 0.5, 40.0, 0.0)
    with pytest.raises(ValueError, match=r"mu_0 = -0.1 is out of range"):
        solve_forced(LINEAR, -0.1, 40.0, 0.5)
    with pytest.raises(ValueError, match=r"times"):
        solve_forced_transient(LINEAR, 0.5, 40.0, 0.5, [2.0, 1.0])
