"""The continuum's banding prediction against the DEM (cohesive.verification.banding): rows compared, the DEM's own flow
curve, the held-out split, the calibration of l, domain reasons and the confusion matrix."""
import math

import numpy as np
import pandas as pd
import pytest

from cohesive.verification.banding import (
    DATA_SOURCE,
    NO_PREDICTION,
    FlowSource,
    SolveCache,
    calibrate_length,
    comparison_rows,
    confusion_matrix,
    continuum_state,
    data_source,
    dem_flow_curves,
    law_source,
    predict,
    scores,
    split_banded,
)
from continuum import example_flow_curve, flow_curve_from_law, flow_curve_from_points
from rheology.fit import FitResult
from rheology.laws import LAWS

WEAKENING = dict(mu_s=0.27, mu_2=0.75, I_0=0.4, b=0.05, I_1=0.03)


def fit_of(name, params):
    """A FitResult holding `params` (no fitting: the law is known exactly)."""
    values = {**LAWS[name].defaults, **params}
    return FitResult(law=name, params=values, stderr={}, fixed=(), chisqr=0.0, redchi=0.0, aic=0.0, bic=0.0,
                     ndata=1, nvarys=0, residuals=np.zeros(1))


def law_table(name, params, I, C, K=1e-3, H=60.0):
    """Rows of one law's exact mu on I x C, classed by the law's own continuum (filled in by the tests)."""
    law = LAWS[name]
    values = {**law.defaults, **params}
    rows = [{"I": i, "C": c, "K": K, "I_imposed": i, "C_imposed": c, "K_imposed": K, "H": H,
             "mu": float(law.mu(i, c, K, **values)), "mu_err": 1e-3, "banding_class": "homogeneous",
             "run": f"I{i:g}_C{c:g}", "delta_v": 0.0} for i in I for c in C]
    return pd.DataFrame(rows)


def test_the_dem_flow_curve_of_a_law_gives_the_laws_own_continuum_class():
    """On rows made from a law with a weakening branch (C = 40, I < 0.03), mu(I) interpolated per series
    gives the class, L_c within a few per cent and the band of the law itself, at each row."""
    fit = fit_of("macaulay", WEAKENING)
    table = law_table("macaulay", WEAKENING, I=np.geomspace(0.002, 0.5, 25), C=[0.0, 40.0])
    rows, dropped, rule = comparison_rows(table)
    assert dropped.empty and rule == "a finite mu"
    curves = dem_flow_curves(rows)
    law, data = law_source(fit), data_source(curves)
    picked = rows[np.isin(rows["I"].round(6), np.round(np.geomspace(0.002, 0.5, 25)[[4, 8, 20]], 6))]
    l = 1.0
    p = predict(picked, [law, data], l)
    by = {name: g.sort_values("row") for name, g in p.groupby("source")}
    assert list(by["macaulay"]["class_continuum"]) == list(by[DATA_SOURCE]["class_continuum"])
    assert set(by["macaulay"]["class_continuum"]) == {"banded", "homogeneous"}  # both classes are tested
    banded = by["macaulay"]["class_continuum"].to_numpy() == "banded"
    np.testing.assert_allclose(by[DATA_SOURCE]["L_c"].to_numpy()[banded], by["macaulay"]["L_c"].to_numpy()[banded],
                               rtol=0.05)
    np.testing.assert_allclose(by[DATA_SOURCE]["delta_v"].to_numpy(), by["macaulay"]["delta_v"].to_numpy(), atol=0.03)


def test_the_measured_flow_curve_interpolates_and_is_flat_outside_its_points():
    flow = flow_curve_from_points([0.3, 0.01, 0.1], [0.7, 0.6, 0.5])  # any order
    assert float(flow.mu(0.1)) == 0.5 and float(flow.mu(1e-5)) == 0.6 and float(flow.mu(3.0)) == 0.7
    assert float(flow.dmu_dI(0.05)) < 0 < float(flow.dmu_dI(0.2)) and float(flow.dmu_dI(2.0)) == 0.0
    grid = np.geomspace(0.01, 0.1, 50)
    assert np.all(np.diff(flow.mu(grid)) <= 1e-15)  # monotone between two points: no overshoot
    with pytest.raises(ValueError, match="two distinct"):
        flow_curve_from_points([0.1, 0.1], [0.5, 0.6])


def test_rows_compared_are_those_whose_mu_and_class_are_measured():
    table = law_table("macaulay", {}, I=[0.01, 0.1, 0.3], C=[5.0])
    table = pd.concat([table, table.iloc[[0]].assign(run="b")], ignore_index=True)
    table["banding_class"] = ["banded", "homogeneous", "unresolved", "intermittent"]
    table["mu_err_converged"] = [True, True, True, False]
    rows, dropped, rule = comparison_rows(table)
    assert list(rows["class_dem"]) == ["banded", "homogeneous"] and rule.startswith("mu_err_converged")
    assert sorted(dropped["reason"]) == ["banding class unresolved (not measured)",
                                         "mu not measured (mu_err_converged is False)"]
    # steady_mu (steady19) decides where the table has it
    rows, _, rule = comparison_rows(table.assign(steady_mu=[False, True, True, True]))
    assert rule.startswith("steady_mu") and list(rows["class_dem"]) == ["homogeneous", "intermittent"]
    rows, dropped, _ = comparison_rows(table.assign(body_force=[0.0, 0.1, 0.0, 0.0], mu_err_converged=True))
    assert "body force" in " ".join(dropped["reason"]) and len(rows) == 2


def test_the_split_never_puts_a_run_in_both_halves():
    runs = [f"run{i}" for i in range(9)]
    table = pd.DataFrame({"I": 0.02, "C": 5.0, "K": 1e-3, "mu": 0.6, "H": 100.0, "banding_class": "banded",
                          "run": runs + ["run3", "run5"]})  # two runs carry two rows (e.g. two tables)
    rows, _, _ = comparison_rows(table)
    calibration, test = split_banded(rows, seed=3)
    assert not set(calibration) & set(test) and sorted(calibration + test) == runs
    assert len(calibration) == 4 and len(test) == 5
    assert split_banded(rows, seed=3) == (calibration, test)  # deterministic
    assert any(split_banded(rows, seed=s)[0] != calibration for s in range(4, 10))  # the seed matters
    with pytest.raises(ValueError, match="at least 2"):
        split_banded(rows.iloc[:1], seed=0)


def example_source():
    flow = example_flow_curve()
    return FlowSource("example", "law", lambda row: flow)


@pytest.mark.parametrize("target", ["band_width", "delta_v"])
def test_l_is_recovered_from_band_widths_the_continuum_made_at_a_known_l(target):
    """Band widths (or Delta v) made by the continuum at l = 0.7 d in two cells give back l = 0.7."""
    source, l_true = example_source(), 0.7
    rows = pd.DataFrame({"I": [0.04, 0.03], "C": 0.0, "K": 1e-3, "H": [60.0, 50.0], "mu": 0.5,
                         "banding_class": "banded", "run": ["a", "b"]})
    rows, _, _ = comparison_rows(rows)
    states = [continuum_state(example_flow_curve(), r.I, r.H, l_true) for r in rows.itertuples()]
    rows["band_width"] = [s["band_width"] for s in states]
    rows["delta_v_dem"] = [s["delta_v"] for s in states]
    assert (rows["band_width"] > 0).all()
    found = calibrate_length(rows, source, target=target, cache=SolveCache(), grid=(0.2, 0.4, 0.8, 1.6, 3.2),
                             rtol=0.02)
    assert found.l == pytest.approx(l_true, rel=0.03) and not found.at_bound
    assert found.source.startswith("calibrated") and found.objective["objective"].min() < 1e-4


def test_a_law_outside_its_domain_says_why_and_is_not_a_failed_solve():
    """Berger's law needs I_c = I/(1 + a2 C)^(1/2) < 1: at I = 1.5, C = 0 the row has no prediction, with the
    law's reason, and the confusion matrix counts it apart."""
    fit = fit_of("berger", {})
    table = pd.DataFrame({"I": [1.5, 0.2], "C": 0.0, "K": 1e-3, "mu": 0.6, "H": 50.0,
                          "banding_class": ["homogeneous", "banded"], "run": ["a", "b"]})
    rows, _, _ = comparison_rows(table)
    p = predict(rows, [law_source(fit)], 1.0)
    assert p["class_continuum"].iloc[0] == NO_PREDICTION and "outside its domain" in p["reason"].iloc[0]
    assert "I_c" in p["reason"].iloc[0] and "converge" not in p["reason"].iloc[0]
    m = confusion_matrix(p)
    assert m.loc["DEM homogeneous", NO_PREDICTION] == 1
    s = scores(m)
    assert s["no_prediction"] == 1 and s["decided"] == 1 and s["missed_bands"] == 1 and s["agreement"] == 0.0


def test_confusion_matrix_counts_false_missed_and_intermittent_apart():
    p = pd.DataFrame({"class_dem": ["homogeneous", "homogeneous", "banded", "banded", "intermittent"],
                      "class_continuum": ["banded", "homogeneous", "homogeneous", "banded", "banded"]})
    m = confusion_matrix(p)
    assert int(m.to_numpy().sum()) == 5
    s = scores(m)
    assert (s["false_bands"], s["missed_bands"], s["found_bands"], s["intermittent"], s["decided"]) == (1, 1, 1, 1, 4)
    assert s["agreement"] == 0.5


def test_the_no_band_baseline_scores_the_homogeneous_share_and_a_balanced_accuracy_of_one_half():
    """On 9 homogeneous and 1 banded DEM rows, predicting no band agrees on 90 %; a continuum that finds the band
    at the price of 2 false ones agrees on 80 % but has balanced accuracy (1 + 7/9)/2; intermittent rows and
    rows without a prediction count in neither."""
    dem = ["homogeneous"] * 9 + ["banded", "intermittent", "homogeneous"]
    never = scores(confusion_matrix(pd.DataFrame({"class_dem": dem, "class_continuum": ["homogeneous"] * 11
                                                  + [NO_PREDICTION]})))
    assert never["agreement"] == pytest.approx(0.9) and never["no_band_agreement"] == pytest.approx(0.9)
    assert never["balanced_accuracy"] == pytest.approx(0.5)
    found = ["banded", "banded"] + ["homogeneous"] * 7 + ["banded", "homogeneous", NO_PREDICTION]
    s = scores(confusion_matrix(pd.DataFrame({"class_dem": dem, "class_continuum": found})))
    assert s["agreement"] == pytest.approx(0.8) and s["no_band_agreement"] == pytest.approx(0.9)
    assert s["balanced_accuracy"] == pytest.approx((1 + 7 / 9) / 2)
    none_banded = scores(confusion_matrix(pd.DataFrame({"class_dem": ["homogeneous"],
                                                        "class_continuum": ["homogeneous"]})))
    assert math.isnan(none_banded["balanced_accuracy"]) and none_banded["no_band_agreement"] == 1.0


def test_a_linearly_stable_row_is_homogeneous_without_a_solve_as_the_solver_finds_it():
    from continuum import solve_steady

    flow = example_flow_curve()
    stable = continuum_state(flow, 0.04, 25.0, 1.0)  # L_c = 31.4 > H
    assert not stable["solved"] and stable["delta_v"] == 0.0 and stable["L_c"] == pytest.approx(31.416, rel=1e-4)
    assert solve_steady(flow, 0.04, 25.0, 1.0, n_elements=400).profile.delta_v < 1e-4  # what a solve gives
    unstable = continuum_state(flow, 0.04, 40.0, 1.0)
    assert unstable["solved"] and unstable["delta_v"] > 0.3 and 0 < unstable["lever_fraction"] < 1


def test_the_law_source_takes_the_law_at_the_rows_own_c_and_k():
    fit = fit_of("macaulay", WEAKENING)
    row = pd.Series({"I": 0.01, "C": 40.0, "K": 1e-3})
    flow = law_source(fit).flow(row)
    expected = flow_curve_from_law(LAWS["macaulay"], 40.0, 1e-3, fit.params)
    assert float(flow.mu(0.02)) == pytest.approx(float(expected.mu(0.02)))


def test_a_table_without_body_force_combined_with_a_newer_one_keeps_its_plane_shear_rows():
    """Rows of a table gathered before the body_force column (NaN after concatenation) are plane shear."""
    from cohesive.verification.banding import combine_tables, comparison_rows

    old = pd.DataFrame({"I": [0.01, 0.1], "C": [5.0, 5.0], "K": [1e-3, 1e-3], "mu": [0.6, 0.7], "mu_err": [0.01, 0.01],
                        "H": [100.0, 100.0], "delta_v": [0.5, 0.05], "banding_class": ["banded", "homogeneous"],
                        "steady_mu": [True, True], "run": ["a", "b"]})
    newer = old.iloc[:1].assign(body_force=0.0, mu=0.61)
    rows, dropped, _ = comparison_rows(combine_tables(old, newer))
    assert len(rows) == 2 and dropped.empty
