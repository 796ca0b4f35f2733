"""Equal-area selection, lever rule, spinodal and linear stability against independent computations."""
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from continuum import (
    banding_map,
    critical_period,
    equal_area_stress,
    example_flow_curve,
    flow_curve_from_law,
    is_unstable,
    lever_rule_delta_v,
)
from continuum.selection import spinodal
from continuum.stability import growth_rate
from rheology.laws import LAWS


def _example_mu(I):
    """continuum.md section 1.4, written out again here: (0.26 + I)(1 + 0.02/(I + 0.01))."""
    return (0.26 + I) * (1 + 0.02 / (I + 0.01))


def _independent_rule(weight):
    """mu* with int_0^{I_hi} (mu(s) - mu*) weight(s) ds = 0, I_hi on the rising branch; by quad and brentq."""
    I_min = math.sqrt(0.02 * (0.26 - 0.01)) - 0.01  # analytic minimum of the example law

    def I_hi(m):
        return brentq(lambda s: _example_mu(s) - m, I_min, 5.0, xtol=1e-15)

    def area(m):
        return quad(lambda s: (_example_mu(s) - m) * weight(s), 0.0, I_hi(m), limit=200, epsabs=1e-14)[0]

    m = brentq(area, _example_mu(I_min) + 1e-9, _example_mu(0.0) - 1e-9, xtol=1e-14)
    return m, I_hi(m)


def test_spinodal_of_the_example_law_is_its_analytic_minimum():
    spin = spinodal(example_flow_curve())
    assert spin.I_a == 0.0
    assert spin.I_b == pytest.approx(math.sqrt(0.005) - 0.01, abs=1e-10)  # 0.0607107


def test_weighted_equal_area_stress_against_quad_and_brentq():
    b = equal_area_stress(example_flow_curve())
    m, I_hi = _independent_rule(lambda s: s)
    assert b.mu == pytest.approx(m, abs=1e-9)
    assert b.I_hi == pytest.approx(I_hi, abs=1e-8)
    assert b.I_lo == 0.0
    # a different gradient form selects a different stress: the rule is not the unweighted Maxwell one
    m_flat, _ = _independent_rule(lambda s: 1.0)
    assert abs(b.mu - m_flat) > 0.02


def test_monotonic_law_has_no_binodal():
    flow = flow_curve_from_law(LAWS["macaulay"], 0.0, 1e-3)
    assert spinodal(flow) is None and equal_area_stress(flow) is None


def test_lever_rule_delta_v():
    assert lever_rule_delta_v(0.04, 0.0, 0.1) == pytest.approx(1 - 0.04 / 0.1)
    f = (0.05 - 0.02) / (0.1 - 0.02)
    assert lever_rule_delta_v(0.05, 0.02, 0.1, n_bands=2) == pytest.approx(f * (1 - f) * 0.08 / 0.05 / 2)
    with pytest.raises(ValueError, match="I_mean"):
        lever_rule_delta_v(0.2, 0.0, 0.1)


def test_critical_period_of_the_example_law():
    flow = example_flow_curve()  # mu'(0.04) = -1 exactly, so -I mu' = 0.04
    assert critical_period(flow, 0.04, 1.0) == pytest.approx(2 * math.pi / 0.2, rel=1e-12)
    assert not is_unstable(flow, 0.04, 1.0, 0.99 * 10 * math.pi)
    assert is_unstable(flow, 0.04, 1.0, 1.01 * 10 * math.pi)
    assert math.isinf(critical_period(flow, 0.2, 1.0))  # rising branch
    k = 2 * math.pi / 50.0
    assert growth_rate(flow, 0.04, 1.0, k, t0=2.0) == pytest.approx((0.04 - k**2) / 2.0, rel=1e-12)


def test_banding_map_agrees_with_a_finite_difference_slope():
    law = LAWS["macaulay"]
    I = np.geomspace(2e-3, 0.4, 25)
    C = np.array([0.0, 5.0, 20.0, 40.0])
    bmap = banding_map(law, I, C, 1e-3, 0.5, 100.0)
    h = 1e-6 * I
    for j, c in enumerate(C):
        slope = (law.mu(I + h, c, 1e-3) - law.mu(I - h, c, 1e-3)) / (2 * h)
        np.testing.assert_allclose(bmap.drive[:, j], -I * slope, rtol=1e-5, atol=1e-9)
    assert not bmap.unstable[:, 0].any()           # no cohesion: mu_d rises, never unstable
    assert bmap.unstable[0, 2] and not bmap.unstable[-1, 1]  # weakening at small I, stable at large I
    assert bmap.threshold == pytest.approx((2 * math.pi * 0.5 / 100.0) ** 2)


def test_banding_map_rejects_bad_grids():
    with pytest.raises(ValueError, match="I"):
        banding_map(LAWS["macaulay"], [0.0, 0.1], [1.0], 1e-3, 0.5, 100.0)
    with pytest.raises(ValueError, match="K"):
        banding_map(LAWS["macaulay"], [0.1], [1.0], -1.0, 0.5, 100.0)


def test_flow_curve_from_law_rejects_unknown_names_and_floors_jammed_values():
    with pytest.raises(ValueError, match="mu_sss"):
        flow_curve_from_law(LAWS["macaulay"], 1.0, 1e-3, {"mu_sss": 0.3})
    flow = flow_curve_from_law(LAWS["macaulay"], 20.0, 1e-3)
    values = flow.mu(np.array([0.0, -1e-3, 1e-13]))
    assert np.all(np.isfinite(values)) and np.all(values == values[0])
    assert np.all(flow.dmu_dI(np.array([0.0, 1e-13])) == 0.0)


def test_discrete_linearisation_reproduces_the_growth_rate():
    """Eigenvalues of the steady solver's tangent at the homogeneous state, against s(k) for the first modes."""
    import scipy.linalg

    from continuum.cell import LeesEdwardsCell
    from continuum.steady import _SteadyProblem

    flow, I_mean, L, l = example_flow_curve(), 0.04, 50.0, 1.0
    cell = LeesEdwardsCell(L, 500)
    problem = _SteadyProblem(flow, cell, I_mean, l, t0=1.0)
    I = np.full(cell.y.size, I_mean)
    J = problem.jacobian(I, float(flow.mu(I_mean))).toarray()[:-1, :-1]
    s = np.sort(scipy.linalg.eigh(-J, problem.mass.toarray(), eigvals_only=True))[::-1]
    # s[0] is k = 0 (removed by the constraint); then pairs (cos, sin) for m = 1, 2, 3
    for m in (1, 2, 3):
        expected = growth_rate(flow, I_mean, l, 2 * math.pi * m / L)
        assert s[2 * m - 1] == pytest.approx(expected, abs=2e-4)
        assert s[2 * m] == pytest.approx(expected, abs=2e-4)
    assert s[1] > 0 > s[3]  # at L = 50 > L_c = 31.4 only the longest mode grows
