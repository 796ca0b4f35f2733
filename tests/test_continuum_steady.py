"""Steady states (model B): homogeneous on a stable branch, threshold, selected stress, lever rule, mesh
convergence, jammed bands.  Reference values come from the example law of continuum.md section 1.4."""
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from continuum import ConvergenceError, example_flow_curve, flow_curve_from_law, solve_steady
from rheology.laws import LAWS

# a shear-weakening Macaulay law (the registry's starting values before the fit to the DEM data), pinned so
# that these tests do not follow the fitted defaults
WEAKENING = {"mu_s": 0.26, "mu_2": 0.9, "I_0": 0.5, "b": 0.2, "I_1": 0.02}


def _example_mu(I):
    return (0.26 + I) * (1 + 0.02 / (I + 0.01))


@pytest.fixture(scope="module")
def rule():
    """(mu*, I_hi) of the weighted equal-area rule, by quad and brentq (independent of continuum)."""
    I_min = math.sqrt(0.005) - 0.01

    def I_hi(m):
        return brentq(lambda s: _example_mu(s) - m, I_min, 5.0, xtol=1e-15)

    def area(m):
        return quad(lambda s: (_example_mu(s) - m) * s, 0.0, I_hi(m), limit=200, epsabs=1e-14)[0]

    m = brentq(area, _example_mu(I_min) + 1e-9, _example_mu(0.0) - 1e-9, xtol=1e-14)
    return m, I_hi(m)


def test_stable_branch_gives_the_homogeneous_state():
    state = solve_steady(example_flow_curve(), 0.2, 80.0, 1.0, n_elements=400, start="noise")
    p = state.profile
    assert p.delta_v2 < 1e-10
    assert p.mu == pytest.approx(_example_mu(0.2), abs=1e-8)
    assert not p.banded and p.band_count == 0
    assert state.residuals[-1] < 1e-10 and state.iterations >= 1


def test_monotonic_macaulay_law_flows_homogeneously():
    flow = flow_curve_from_law(LAWS["macaulay"], 0.0, 1e-3)
    p = solve_steady(flow, 0.01, 100.0, 0.5, n_elements=400).profile
    assert p.delta_v2 < 1e-10
    assert p.mu == pytest.approx(float(LAWS["macaulay"].mu(0.01, 0.0, 1e-3)), abs=1e-8)


@pytest.mark.parametrize("ratio, banded", [(0.9, False), (0.97, False), (1.03, True), (1.15, True)])
def test_instability_threshold_from_noise(ratio, banded):
    """L_c = 2 pi l/sqrt(-I mu') = 10 pi at I = 0.04, l = 1 (mu' = -1): noise decays below, bands above."""
    L = ratio * 10 * math.pi
    state = solve_steady(example_flow_curve(), 0.04, L, 1.0, n_elements=int(L / 0.1), start="noise")
    assert state.unstable == banded
    if banded:
        assert state.profile.delta_v > 0.25 and state.profile.band_count == 1
    else:
        assert state.profile.delta_v < 1e-6


def test_selected_stress_is_the_weighted_equal_area_rule(rule):
    mu_star, _ = rule
    p = solve_steady(example_flow_curve(), 0.04, 80.0, 0.5, n_elements=800).profile
    assert p.banded
    assert p.mu == pytest.approx(mu_star, abs=1e-5)  # finite l/L: 1.2e-7 above the rule
    assert abs(p.mu - 0.4464990) > 0.02              # not the unweighted rule
    assert np.ptp(p.fluidity * p.mu - p.I) < 1e-12   # I = g mu, with one uniform stress


def test_delta_v_approaches_the_lever_rule_for_sharp_bands(rule):
    """Sharp limit Delta v = 1 - I/I_hi; the deficit shrinks like l^2 as l/L -> 0."""
    _, I_hi = rule
    lever = 1 - 0.04 / I_hi
    gaps = []
    for l in (1.0, 0.5, 0.25):
        p = solve_steady(example_flow_curve(), 0.04, 80.0, l, n_elements=int(80 / (l / 5))).profile
        gaps.append(lever - p.delta_v)
    assert all(g > 0 for g in gaps)
    assert gaps[-1] < 6e-3
    rate = np.polyfit(np.log([1.0, 0.5, 0.25]), np.log(gaps), 1)[0]
    assert 1.6 < rate < 2.2


def test_mesh_convergence_of_mu_and_delta_v():
    results = [solve_steady(example_flow_curve(), 0.04, 40.0, 1.0, n_elements=n).profile for n in (100, 200, 400, 800)]
    mu = np.array([p.mu for p in results])
    dv = np.array([p.delta_v for p in results])
    assert abs(mu[-1] - mu[-2]) < 1e-6 and abs(dv[-1] - dv[-2]) < 1e-4
    for values in (mu, dv):
        changes = np.abs(np.diff(values))
        rate = np.polyfit(np.log([200, 400, 800]), np.log(changes), 1)[0]
        assert -2.3 < rate < -1.7  # second order in h


def test_band_position_does_not_change_the_metric():
    """The band is a neutral translation mode: moved across the period wrap, same mu and Delta v."""
    flow = example_flow_curve()
    here = solve_steady(flow, 0.04, 40.0, 1.0, n_elements=400, start="band").profile
    there = solve_steady(flow, 0.04, 40.0, 1.0, n_elements=400, start="band", band_centre=-17.35).profile
    assert abs(there.y[np.argmax(there.I)] + 17.35) < 0.1  # the band stayed where it was put, across the wrap
    assert there.mu == pytest.approx(here.mu, abs=1e-9)
    assert there.delta_v == pytest.approx(here.delta_v, abs=1e-6)


def test_creep_tail_decays_with_the_solid_length():
    """In the jammed band I ~ exp(-|y|/lambda), lambda = l/sqrt(mu_loc(0) - mu) (continuum.md 1.3)."""
    p = solve_steady(example_flow_curve(), 0.04, 80.0, 1.0, n_elements=800).profile
    lam = 1.0 / math.sqrt(_example_mu(0.0) - p.mu)
    edge = p.y[p.I > 0.5 * p.I.max()].max()
    # where I << I_1 = 0.01 (mu_loc ~ mu_loc(0)) and away from the middle of the solid band (cosh shape)
    window = (p.y > edge + 7 * lam) & (p.y < edge + 11 * lam)
    assert p.I[window].max() < 1e-3
    slope = np.polyfit(p.y[window], np.log(p.I[window]), 1)[0]
    assert -1 / slope == pytest.approx(lam, rel=0.02)


def test_jammed_band_has_nonnegative_fluidity_and_no_nan():
    """Strong cohesion: mu_loc(0) - mu* ~ 1.2, so the solid band is jammed down to round-off."""
    flow = flow_curve_from_law(LAWS["macaulay"], 20.0, 1e-3, WEAKENING)
    p = solve_steady(flow, 0.01, 100.0, 0.5, n_elements=1100).profile
    assert p.banded and p.band_count == 1
    assert np.isfinite(p.I).all() and np.isfinite(p.v).all()
    assert (p.I >= 0).all() and (p.fluidity >= 0).all()
    assert p.I.min() < 1e-20


def test_a_solve_that_cannot_converge_raises():
    with pytest.raises(ConvergenceError, match="pseudo-time steps"):
        solve_steady(example_flow_curve(), 0.04, 80.0, 1.0, n_elements=400, start="noise", max_steps=2)


def test_band_start_needs_a_weakening_law_and_bad_inputs_raise():
    flow = flow_curve_from_law(LAWS["macaulay"], 0.0, 1e-3)
    with pytest.raises(ValueError, match="monotonic"):
        solve_steady(flow, 0.01, 100.0, 0.5, start="band")
    with pytest.raises(ValueError, match="I_mean"):
        solve_steady(example_flow_curve(), -0.1, 80.0, 1.0)
    with pytest.raises(ValueError, match="start"):
        solve_steady(example_flow_curve(), 0.04, 80.0, 1.0, start="sideways")
    with pytest.raises(ValueError, match="out of range for a band"):
        solve_steady(example_flow_curve(), 0.2, 80.0, 1.0, start="band")


def test_metastable_window_keeps_both_states(rule):
    """I_min = 0.0607 < I = 0.07 < I_hi = 0.0949: homogeneous flow is linearly stable, yet a seeded band
    persists (hysteresis), with a stress near the equal-area one, above mu_loc(I)."""
    flow = example_flow_curve()
    noise = solve_steady(flow, 0.07, 80.0, 1.0, n_elements=800, start="noise")
    band = solve_steady(flow, 0.07, 80.0, 1.0, n_elements=800, start="band")
    assert not noise.unstable and noise.profile.delta_v < 1e-6
    assert noise.profile.mu == pytest.approx(_example_mu(0.07), abs=1e-8)
    assert band.profile.banded and 0.15 < band.profile.delta_v < 1 - 0.07 / 0.0949
    assert band.profile.mu > _example_mu(0.07)
    assert band.profile.mu == pytest.approx(rule[0], abs=1e-3)


def test_newton_jacobian_is_the_derivative_of_the_residual_with_its_border():
    """On a jammed banded state (I = 0 on many nodes, so the border column has zeros): the Jacobian that
    _newton solves with matches central differences of the residual of an implicit Euler step, and is
    [[A, column], [int phi / L, 0]] as scipy.sparse.bmat builds it, entry for entry and in structure; the
    steady residual returned beside the step's is the residual at dt = inf."""
    import scipy.sparse as sp

    from continuum.cell import LeesEdwardsCell
    from continuum.steady import _SteadyProblem

    flow = flow_curve_from_law(LAWS["macaulay"], 20.0, 1e-3, WEAKENING)
    state = solve_steady(flow, 0.01, 100.0, 0.5, n_elements=300, start="band")
    cell = LeesEdwardsCell(100.0, 300)
    problem = _SteadyProblem(flow, cell, 0.01, 0.5, t0=1.0)
    assert np.array_equal(state.profile.y, cell.y)  # the same nodes
    # off the steady state, its jammed nodes kept
    I = np.maximum(state.profile.I + 1e-4 * np.sin(2 * np.pi * cell.y / 100.0), 0.0)
    mu, I_old, dt = state.profile.mu + 0.01, I * 1.01, 5.0
    assert (I == 0).sum() > 10
    J = problem.jacobian(I, mu, dt)
    R0, c0, steady = problem.residual_and_steady(I, mu, I_old, dt)
    assert steady == problem.size(*problem.residual(I, mu))
    n, eps = I.size, 1e-7
    for j in list(np.flatnonzero(I > 1e-3)[::40]) + [n]:  # flowing nodes (a one-sided I >= 0 kink at 0) and mu
        dI, dmu = (np.eye(n)[j] * eps, 0.0) if j < n else (np.zeros(n), eps)
        Rp, cp = problem.residual(I + dI, mu + dmu, I_old, dt)
        Rm, cm = problem.residual(I - dI, mu - dmu, I_old, dt)
        column = np.append(Rp - Rm, cp - cm) / (2 * eps)
        assert J[:, j].toarray().ravel() == pytest.approx(column, rel=1e-6, abs=1e-9)
    # the same matrix as bmat's, with the same stored entries
    A = J[:n, :n]
    border = sp.csr_matrix(J[:n, n].toarray())
    row = sp.csr_matrix((cell.weights / cell.period)[None, :])
    reference = sp.bmat([[A, border], [row, None]], format="csc")
    assert J.nnz == reference.nnz and (J != reference).nnz == 0
    assert J[:n, n].nnz == np.count_nonzero(J[:n, n].toarray()) < n
