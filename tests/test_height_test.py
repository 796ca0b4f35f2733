"""The critical period L_c = 2 pi l / (-I mu')^(1/2) and the cell-height test (cohesive.verification.height_test)."""
import math

import numpy as np
import pandas as pd
import pytest

from cohesive.verification.banding import FlowSource, SolveCache
from cohesive.verification.height_test import (
    critical_period,
    critical_period_or_reason,
    height_outcome,
    height_test,
    spec_points,
)
from continuum import example_flow_curve, solve_steady
from continuum.stability import growth_rate
from rheology.fit import FitResult
from rheology.laws import LAWS


def test_critical_period_is_where_the_longest_mode_of_the_linear_stability_is_neutral():
    flow = example_flow_curve()
    for I, l in ((0.04, 1.0), (0.02, 0.5)):
        L_c = critical_period(flow, I, l=l)
        assert growth_rate(flow, I, l, 2 * math.pi / L_c) == pytest.approx(0.0, abs=1e-12)
        longer, shorter = 2 * math.pi / (1.1 * L_c), 2 * math.pi / (0.9 * L_c)
        assert growth_rate(flow, I, l, longer) > 0 > growth_rate(flow, I, l, shorter)
    # and the steady solver agrees on both sides of it (docs: 0.9 L_c homogeneous, 1.15 L_c banded)
    L_c = critical_period(flow, 0.04, l=1.0)
    assert solve_steady(flow, 0.04, 0.9 * L_c, 1.0, n_elements=400).profile.delta_v < 1e-3
    assert solve_steady(flow, 0.04, 1.15 * L_c, 1.0, n_elements=400).profile.delta_v > 0.3


def test_critical_period_refuses_where_the_flow_does_not_weaken():
    flow = example_flow_curve()
    with pytest.raises(ValueError, match="no weakening at I = 0.2"):
        critical_period(flow, 0.2, l=1.0)
    value, why = critical_period_or_reason(flow, 0.2, 1.0)
    assert math.isnan(value) and "dmu/dI" in why
    with pytest.raises(ValueError, match="l"):
        critical_period(flow, 0.04, l=0.0)


def test_critical_period_of_a_fit_is_the_laws_at_its_c_and_k():
    params = {**LAWS["macaulay"].defaults, "b": 0.05, "I_1": 0.03}
    fit = FitResult(law="macaulay", params=params, stderr={}, fixed=(), chisqr=0.0, redchi=0.0, aic=0.0, bic=0.0,
                    ndata=1, nvarys=0, residuals=np.zeros(1))
    slope = float(LAWS["macaulay"].dmu_dI(0.005, 40.0, 1e-3, **params))
    assert slope < 0
    expected = 2 * math.pi * 0.3 / math.sqrt(-0.005 * slope)
    assert critical_period(fit, 0.005, 40.0, 1e-3, l=0.3) == pytest.approx(expected)
    with pytest.raises(ValueError, match="C and K are required"):
        critical_period(fit, 0.005, l=0.3)


def _stand_in(I, classes, H, delta_v, runs, mu=0.45):
    """Height runs at one point (C = 0, K = 1e-3) of the example flow curve, in the table schema."""
    return pd.DataFrame({"I": I, "I_imposed": I, "C": 0.0, "C_imposed": 0.0, "K": 1e-3, "K_imposed": 1e-3, "mu": mu,
                         "H": H, "N": [int(h * h) for h in H], "banding_class": classes, "delta_v": delta_v,
                         "run": runs})


def _example_source():
    flow = example_flow_curve()
    return flow, FlowSource("example", "law", lambda row: flow)


def test_height_test_sets_the_dem_beside_the_continuum_at_each_height():
    """A stand-in height table: one weakening point at H = 20, 40 and 80 d (L_c = 31.4 d at l = 1): the
    continuum is homogeneous below L_c and banded above; each row keeps its DEM class and Delta v."""
    flow, source = _example_source()
    stand_in = _stand_in(0.04, ["homogeneous", "homogeneous", "banded"], [20.0, 40.0, 80.0], [0.05, 0.1, 0.6],
                         ["h20", "h40", "h80"])
    h = height_test(stand_in, [source], 1.0, SolveCache())
    assert list(h["H"]) == [20.0, 40.0, 80.0] and list(h["class_dem"]) == ["homogeneous", "homogeneous", "banded"]
    assert list(h["class_continuum"]) == ["homogeneous", "banded", "banded"]
    np.testing.assert_allclose(h["L_c"], 2 * math.pi / math.sqrt(-0.04 * float(flow.dmu_dI(0.04))))
    assert list(h["delta_v_dem"]) == [0.05, 0.1, 0.6] and (h["delta_v"].iloc[1:] > 0.15).all()


def test_the_spec_of_the_height_campaign_is_listed():
    spec = spec_points()
    assert set(zip(spec["I"], spec["C"])) == {(0.1, 10.0), (0.02, 5.0)}
    assert sorted(set(spec["N"])) == [2500, 10000, 40000]
    assert spec_points("no/such/spec.toml").empty


def test_the_outcome_bounds_l_by_every_run_and_says_when_no_l_explains_them():
    """The stand-in of the test above at l = 1 (L_c = 31.4 d): homogeneous at 20 d needs l >= 20/31.4,
    banded at 80 d needs l < 80/31.4, so the cell height explains the runs (and l = 1 d is inside); a
    homogeneous run at 40 d moves l_min past 1 d, and one at 100 d past l_max: then no l does."""
    flow, source = _example_source()
    stand_in = _stand_in(0.04, ["homogeneous", "intermittent", "banded"], [20.0, 40.0, 80.0], [0.05, 0.2, 0.6],
                         ["h20", "h40", "h80"])
    L_c = 2 * math.pi / math.sqrt(-0.04 * float(flow.dmu_dI(0.04)))
    for l in (1.0, 0.5):  # the bounds do not depend on the l the study used
        h = height_test(stand_in, [source], l, SolveCache())
        o = height_outcome(h, l).iloc[0]
        assert o.runs == 2 and o.undetermined == 1  # the intermittent run is apart
        assert o.l_min == pytest.approx(20.0 / L_c) and o.l_max == pytest.approx(80.0 / L_c)
        assert o.l_min_run == "h20" and o.l_max_run == "h80" and o.consistent
    assert "is inside that range" in height_outcome(height_test(stand_in, [source], 1.0), 1.0).iloc[0].outcome
    assert "is outside" in height_outcome(height_test(stand_in, [source], 3.0), 3.0).iloc[0].outcome
    tall = stand_in.assign(banding_class=["homogeneous", "homogeneous", "banded"], H=[20.0, 100.0, 80.0])
    o = height_outcome(height_test(tall, [source], 1.0), 1.0).iloc[0]
    assert o.l_min == pytest.approx(100.0 / L_c) and o.l_min_run == "h40"  # the run at H = 100 d
    assert not o.consistent and "no l explains" in o.outcome


def test_a_band_where_the_flow_does_not_weaken_is_explained_by_no_cell_height():
    _, source = _example_source()  # mu rises with I at I = 0.2: no L_c
    rows = _stand_in(0.2, ["homogeneous", "banded"], [50.0, 100.0], [0.05, 0.5], ["a", "b"], mu=0.5)
    o = height_outcome(height_test(rows, [source], 1.0), 1.0).iloc[0]
    assert o.runs == 2 and not o.consistent and "b (H = 100 d)" in o.banded_without_weakening
    with pytest.raises(ValueError, match="l"):
        height_outcome(height_test(rows, [source], 1.0), 0.0)
