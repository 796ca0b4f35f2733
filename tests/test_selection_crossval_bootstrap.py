"""Row selection with reasons, grouped cross-validation that never splits a series, the seeded bootstrap
over runs, and the fit report's warnings and from_dict round trip."""
import json

import numpy as np
import pandas as pd
import pytest

from cohesive.cli import main
from rheology.bootstrap import bootstrap, percentile_interval, resample_indices, win_shares
from rheology.crossval import cross_validate, group_folds
from rheology.fit import FitResult, fit_law
from rheology.selection import describe_dropped, select_rows, series_keys
from rheology.synthetic import synthetic_table

TRUE = dict(mu_s=0.28, mu_2=0.75, I_0=0.35, b=0.35, I_1=0.04)


@pytest.fixture(scope="module")
def table():
    t = synthetic_table("macaulay", TRUE, I=np.geomspace(0.005, 0.3, 6), C=[0, 2, 5, 10, 20], K=[1e-3, 1e-2],
                        noise=0.01, floor=0.02, seed=2)
    return t.assign(run=[f"run{i}" for i in range(len(t))])


def test_select_rows_drops_unsteady_then_banded_rows_and_says_why(table):
    t = table.assign(steady=True, homogeneous=True)
    t.loc[[0, 1], "steady"] = False
    t.loc[[1, 2, 3], "homogeneous"] = False  # row 1: both, reported once, as unsteady
    kept, dropped = select_rows(t)
    assert len(kept) == len(t) - 4 and list(dropped["reason"]) == ["unsteady (steady = False)"] * 2 + \
        ["banded (homogeneous = False)"] * 2
    assert describe_dropped(dropped, len(t)) == (f"kept {len(t) - 4} of {len(t)} rows; dropped 2 unsteady "
                                                 "(steady = False), 2 banded (homogeneous = False)")
    # CSV strings, and delta_v where there is no homogeneous column
    csv = t.drop(columns="homogeneous").assign(steady=t["steady"].map({True: "True", False: "false"}),
                                                delta_v=np.where(t.index == 5, 0.4, 0.05))
    kept, dropped = select_rows(csv)
    assert list(dropped["reason"]) == ["unsteady (steady = False)"] * 2 + ["banded (delta_v > 0.15)"]
    assert len(select_rows(table)[0]) == len(table)  # no such columns: nothing to drop
    assert len(select_rows(t, steady=False, homogeneous=False)[0]) == len(t)



def test_select_rows_fits_on_steady_mu_where_the_table_has_it(table):
    """A row whose phi still creeps (steady = False) but whose mu is steady is fitted; a row whose mu is
    not steady is dropped with that reason, whatever its steady column says."""
    t = table.assign(steady=False, steady_mu=True, homogeneous=True)
    t.loc[[0, 1], "steady_mu"] = False
    t.loc[1, "steady"] = True  # inconsistent on purpose: steady_mu decides
    kept, dropped = select_rows(t)
    assert len(kept) == len(t) - 2 and list(dropped["reason"]) == ["mu unsteady (steady_mu = False)"] * 2

def test_fit_command_drops_rows_by_default_and_all_rows_keeps_them(table, tmp_path, capsys):
    t = table.assign(steady=np.arange(len(table)) % 10 != 0)
    path = tmp_path / "t.csv"
    t.to_csv(path, index=False)
    n_bad = int((~t["steady"]).sum())
    assert main(["fit", str(path), "--law", "macaulay", "--bootstrap", "0", "--json"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["ndata"] == len(t) - n_bad
    assert f"dropped {n_bad} unsteady (steady = False); --all-rows keeps them" in out.err
    assert main(["fit", str(path), "--law", "macaulay", "--bootstrap", "0", "--json", "--all-rows"]) == 0
    assert json.loads(capsys.readouterr().out)["ndata"] == len(t)


def test_series_keys_use_the_imposed_numbers_or_round_the_measured_ones():
    t = pd.DataFrame({"I": [0.1, 0.2, 0.1], "C": [10.004, 9.9996, 5.0], "K": [1.0004e-3, 0.9996e-3, 1e-3],
                      "mu": [0.5, 0.6, 0.4]})
    assert list(series_keys(t)) == ["C=10, K=0.001", "C=10, K=0.001", "C=5, K=0.001"]
    assert list(series_keys(t.assign(C_imposed=[10, 20, 5], K_imposed=1e-3))) == \
        ["C=10, K=0.001", "C=20, K=0.001", "C=5, K=0.001"]


@pytest.mark.parametrize("folds,seed", [(None, 0), (2, 0), (3, 1), (4, 7)])
def test_grouped_folds_never_put_a_series_on_both_sides(table, folds, seed):
    keys = series_keys(table)
    plan = group_folds(keys, folds, seed)
    held = np.concatenate([idx for _, idx in plan])
    assert sorted(held) == list(range(len(table)))  # every row held out exactly once
    for _, idx in plan:
        inside = set(keys[idx])
        outside = set(np.delete(keys, idx))
        assert not inside & outside
    assert len(plan) == (len(set(keys)) if folds is None else folds)
    with pytest.raises(ValueError, match="needs >= 2 series"):
        group_folds(["a"] * 5)


def test_cross_validation_refits_without_the_held_out_series(table):
    cv = cross_validate(table, ["macaulay", "rognon"], folds=3)
    assert list(cv.scores["law"]) == ["macaulay", "rognon"] and (cv.scores["n_held_out"] == len(table)).all()
    label, held = cv.folds[0]
    assert cv.fits[label]["macaulay"].ndata == len(table) - len(held)
    # Macaulay's law generated the data: it predicts held-out series better than Rognon's straight lines
    m, r = cv.scores.set_index("law").loc[["macaulay", "rognon"], "cv_nll"]
    assert m < r


def test_bootstrap_is_seeded_counts_failures_and_can_draw_whole_series(table):
    a = resample_indices(table, 5, seed=3)
    assert all((x == y).all() for x, y in zip(a, resample_indices(table, 5, seed=3)))
    assert not all((x == y).all() for x, y in zip(a, resample_indices(table, 5, seed=4)))
    keys = series_keys(table)
    for idx in resample_indices(table, 5, seed=0, unit="series"):  # whole series, each complete
        for key in set(keys[idx]):
            assert np.sum(keys[idx] == key) % np.sum(keys == key) == 0

    def sometimes(sample):
        if sample["I"].iloc[0] > 0.1:
            raise ValueError("no")
        return 1.0

    runs = bootstrap(table, sometimes, B=30, seed=1)
    assert runs.failed == sum(v is None for v in runs.values) > 0 and len(runs.ok) == 30 - runs.failed
    assert win_shares([{"a": 1.0, "b": 2.0}, {"a": 3.0, "b": 2.0}, None, {"a": 0.0, "b": None}]) == {"a": 0.5, "b": 0.5}
    assert percentile_interval(np.arange(101.0), 0.9) == pytest.approx((5.0, 95.0))
    assert percentile_interval(np.arange(101.0), 0.9, estimate=50.0) == pytest.approx((5.0, 95.0))


def test_report_warns_of_a_parameter_on_its_bound_and_of_parameters_that_kept_their_start(table):
    # Roy's law on data with no softness effect: K_0 runs to its upper bound
    roy = fit_law(synthetic_table("roy", dict(K_0=100.0), I=np.geomspace(0.01, 0.3, 5),
                                  C=[0, 5, 10], K=[1e-4, 1e-3], noise=0.01, seed=0), "roy")
    assert any("K_0 = 100 is on its upper bound 100" in w for w in roy.warnings)
    assert "WARNING: K_0 = 100 is on its upper bound" in roy.report()
    dry = fit_law(table[table["C"] == 0], "macaulay")  # no cohesion: b and I_1 keep their start
    for name in ("b", "I_1"):
        assert any(w.startswith(f"WARNING: {name} = ") and "the data do not constrain it" in w
                   for w in dry.warnings), dry.warnings
    assert set(dry.insensitive) == {"b", "I_1"}
    good = fit_law(table, "macaulay")
    assert not any("bound" in w or "constrain" in w for w in good.warnings) and good.insensitive == ()
    text = good.report()
    for part in ("[[Fit Statistics]]", "[[Error floor]]", "[[Variables]]", "[[Correlations]]", "AICc", "C(b, I_1)"):
        assert part in text


def test_from_dict_reloads_what_to_dict_wrote(table):
    fit = fit_law(table, "macaulay", fixed={"mu_s": 0.28})
    fit.intervals = {"b": (0.3, 0.4)}
    d = fit.to_dict()
    json.dumps(d, allow_nan=False)
    again = FitResult.from_dict(json.loads(json.dumps(d)))
    assert again.to_dict() == d
    np.testing.assert_allclose(again.predict(table), fit.predict(table), rtol=1e-12)
    assert again.fixed == ("mu_s",) and again.floor_fitted and again.intervals["b"] == (0.3, 0.4)
    assert again.minimizer is None and fit.minimizer.covar is not None  # lmfit's result stays in memory
