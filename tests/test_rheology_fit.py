"""Fitting recovers known parameters; comparison ranks the generating law first; table validation."""
import numpy as np
import pandas as pd
import pytest

from rheology.compare import akaike_weights, compare
from rheology.enhancement import fit_cohesion_slopes
from rheology.fit import fit_law
from rheology.laws import LAWS, SEED_LAWS
from rheology.synthetic import synthetic_table
from rheology.table import load_table, validate_table

GRID = dict(I=np.geomspace(0.005, 0.3, 9), C=[0.0, 2.0, 5.0, 10.0, 20.0, 40.0], K=[1e-4, 1e-3, 1e-2])

# generating parameters: away from the defaults, so that recovery is not just "stayed at the start"
TRUE = {
    "macaulay": dict(mu_s=0.28, mu_2=0.75, I_0=0.35, b=0.35, I_1=0.04),
    "rognon": dict(mu_min0=0.27, mu_minC=0.015, b0=1.2, bC=0.03),
    "roy": dict(mu_s=0.3, mu_2=0.8, I_0=0.3, a=1.2, K_0=0.5),
    "berger": dict(mu_s=0.3, mu_2=0.7, I_0=0.3, a0=0.04, a1=2.0, a2=3.0),
    "mandal": dict(mu_s=0.3, mu_2=0.7, I_0=0.3, a0=0.3, a1=2.0, a2=2.0),
    "gu": dict(mu_s=0.3, mu_2=0.7, I_0=0.3, a0=0.04, a1=0.02, a2=0.3, a3=0.4, a4=1.5),
}


@pytest.mark.parametrize("name", sorted(TRUE))
def test_fit_recovers_generating_parameters_within_three_standard_errors(name):
    table = synthetic_table(name, TRUE[name], **GRID, noise=0.01, seed=11)
    result = fit_law(table, name)
    assert result.success
    # the law's parameters plus the fitted error floor, which comes out ~0: mu_err is the whole noise
    assert result.ndata == len(table) and result.nvarys == len(LAWS[name].parameters) + 1
    assert result.floor_fitted and result.floor < 0.003
    for p, true in TRUE[name].items():
        assert result.stderr[p] is not None and result.stderr[p] > 0
        assert abs(result.params[p] - true) < 3 * result.stderr[p], (p, result.params[p], true, result.stderr[p])
    # weighted by mu_err = noise |mu|: the reduced chi-square is about 1
    assert 0.7 < result.redchi < 1.4
    np.testing.assert_allclose(result.predict(table) - table["mu"], result.residuals * result.sigma, atol=1e-12)
    expected = np.sqrt(table["mu_err"] ** 2 + (result.floor * result.predict(table)) ** 2)
    np.testing.assert_allclose(result.sigma, expected)


def test_fixed_and_initial_parameters():
    table = synthetic_table("roy", TRUE["roy"], **GRID, noise=0.01, seed=3)
    result = fit_law(table, "roy", fixed={"a": 1.47}, initial={"K_0": 0.6})
    assert result.params["a"] == 1.47 and result.stderr["a"] is None and result.fixed == ("a",)
    assert result.nvarys == 4 + 1 and result.n_law_varys == 4  # + the fitted floor
    d = result.to_dict()
    assert d["law"] == "roy" and d["params"]["a"] == 1.47 and d["fixed"] == ["a"]
    import json
    json.dumps(d, allow_nan=False)  # JSON-safe
    with pytest.raises(ValueError, match=r"fixed: unknown parameter\(s\) \['A'\] for law 'roy'"):
        fit_law(table, "roy", fixed={"A": 1.0})
    with pytest.raises(ValueError, match=r"unknown law 'nope'"):
        fit_law(table, "nope")


@pytest.mark.parametrize("generator", ["macaulay", "berger"])
def test_compare_ranks_the_generating_law_first(generator):
    table = synthetic_table(generator, TRUE[generator], **GRID, noise=0.01, seed=5)
    frame = compare(table, [law.name for law in SEED_LAWS], folds=4)  # the six: the extensions nest Macaulay's
    assert frame["law"].iloc[0] == generator
    assert frame["cv_rmse"].idxmin() == 0
    assert frame["akaike_weight"].iloc[0] > 0.99
    assert frame["akaike_weight"].sum() == pytest.approx(1.0)
    assert list(frame["aicc"]) == sorted(frame["aicc"])
    # the regimes hold the cohesive rows, split at I_1
    assert frame["n_strength"].iloc[0] + frame["n_energy"].iloc[0] == int((table["C"] > 0).sum())
    assert frame.attrs["folds"] == "4 folds of whole (C, K) series"


def test_akaike_weights():
    w = akaike_weights([10.0, 12.0, 20.0])
    assert w == pytest.approx(np.exp(-0.5 * np.array([0, 2, 10])) / np.exp(-0.5 * np.array([0, 2, 10])).sum())


def test_figure_one_slope_analysis_recovers_b_and_I1():
    table = synthetic_table("macaulay", TRUE["macaulay"], I=np.geomspace(0.005, 0.3, 8),
                            C=[0, 2, 5, 10, 20, 40], K=[1e-3], noise=0.003, seed=2)
    fit = fit_cohesion_slopes(table)
    assert fit.b == pytest.approx(0.35, rel=0.05) and fit.I_1 == pytest.approx(0.04, rel=0.1)
    assert fit.r_squared > 0.99 and len(fit.slopes) == 8
    # a(I) decreases with I, as in the seed's figure 1 inset
    assert np.all(np.diff(fit.slopes.sort_values("I")["a"]) < 0)


def test_table_validation_errors(tmp_path):
    good = pd.DataFrame({"I": [0.1, 0.2], "C": [0.0, 1.0], "K": [1e-3, 1e-3], "mu": [0.3, 0.4]})
    assert validate_table(good).equals(good)
    with pytest.raises(ValueError, match=r"missing required column\(s\) \['mu'\]"):
        validate_table(good.drop(columns="mu"))
    with pytest.raises(ValueError, match="the table is empty"):
        validate_table(good.iloc[:0])
    with pytest.raises(ValueError, match=r"column 'I' row 1: -0.2 is out of range; allowed: I > 0"):
        validate_table(good.assign(I=[0.1, -0.2]))
    # a forced row (the Kolmogorov flow, no mean shear) may have I = 0; a plane-shear row may not
    forced = good.assign(I=[0.0, 0.2], I_imposed=[0.0, 0.2], body_force=[0.05, 0.0])
    assert validate_table(forced)["I"].tolist() == [0.0, 0.2]
    plane_shear_zero = r"column 'I' row 1: 0.0 is out of range; allowed: I > 0 \(or I = 0 in a forced"
    with pytest.raises(ValueError, match=plane_shear_zero):
        validate_table(forced.assign(I=[0.0, 0.0]))
    with pytest.raises(ValueError, match=r"column 'I' row 0: -0.1 is out of range"):
        validate_table(forced.assign(I=[-0.1, 0.2]))
    with pytest.raises(ValueError, match=r"column 'mu' row 0 is NaN"):
        validate_table(good.assign(mu=[np.nan, 0.4]))
    with pytest.raises(ValueError, match=r"column 'C' row 1: 'abc' is not a number"):
        validate_table(good.assign(C=["0", "abc"]))
    with pytest.raises(ValueError, match=r"column 'mu_err' row 0: 0.0 is out of range"):
        validate_table(good.assign(mu_err=[0.0, 0.1]))
    assert validate_table(good.assign(e=0.5))["alpha"].iloc[0] == pytest.approx(0.2154537, rel=1e-6)
    good.to_parquet(tmp_path / "t.parquet")
    assert load_table(tmp_path / "t.parquet").equals(good)
    (tmp_path / "bad.csv").write_text("I,C,K\n0.1,0,1e-3\n")
    with pytest.raises(ValueError, match=r"bad.csv: missing required column"):
        load_table(tmp_path / "bad.csv")
    with pytest.raises(FileNotFoundError, match="table file not found"):
        load_table(tmp_path / "none.csv")
    with pytest.raises(ValueError, match="unknown table format"):
        load_table((tmp_path / "x.txt").write_text("") or tmp_path / "x.txt")
    with pytest.raises(ValueError, match=r"needs the input 'phi'|no column 'phi'"):
        fit_law(good.assign(mu=[0.3, 0.4]), "gu")


def test_a_table_is_validated_once_and_again_after_it_changes(tmp_path):
    """validate_table marks what it passed: selections and resamples of those rows are taken as they are
    (fits in a bootstrap loop check nothing twice), while an edited value, or a checked column added
    after validation, is checked again: a fit never runs on a row the schema refuses."""
    from rheology.provenance import atomic_write_parquet
    from rheology.table import VALIDATED, is_validated

    table = validate_table(synthetic_table("macaulay", {"b": 0.05, "I_1": 0.03}, I=[0.01, 0.03, 0.1, 0.3],
                                           C=[0.0, 5.0, 20.0], K=[1e-3], noise=0.01, seed=1))
    resample = table.iloc[np.random.default_rng(1).integers(0, len(table), len(table))]
    assert validate_table(table) is table and is_validated(resample)
    assert validate_table(resample)["mu"].tolist() == resample["mu"].tolist()
    assert validate_table(resample).index.equals(pd.RangeIndex(len(resample)))
    assert is_validated(table[table["C"] > 0].sort_values("I").reset_index(drop=True))
    edited = table.copy()
    edited.loc[3, "mu_err"] = 0.0  # a weight 1/mu_err = inf if the mark were trusted
    assert not is_validated(edited)
    with pytest.raises(ValueError, match=r"column 'mu_err' row 3: 0.0 is out of range"):
        fit_law(edited, "macaulay")
    with pytest.raises(ValueError, match=r"column 'I' row 0: 0.0 is out of range"):
        fit_law(table.assign(I=0.0), "macaulay")
    forced = table.assign(body_force=0.0)  # a new checked column: the mark no longer covers the rows
    assert not is_validated(forced) and is_validated(validate_table(forced))
    # the mark belongs to the frame in memory: a written table keeps its other attrs, not the mark
    table.attrs["note"] = "kept"
    atomic_write_parquet(tmp_path / "t.parquet", table)
    read = pd.read_parquet(tmp_path / "t.parquet")
    assert read.attrs == {"note": "kept"} and VALIDATED in table.attrs
    assert is_validated(load_table(tmp_path / "t.parquet"))
