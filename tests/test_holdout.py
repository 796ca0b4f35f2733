"""Laws ranked by held-out prediction: the law that made a table predicts it best, and the splits hold out
whole groups."""
import numpy as np
import pytest

from rheology.fit import fit_law
from rheology.holdout import SCHEMES, fits_per_softness, holdout_groups, rank_by_prediction
from rheology.synthetic import synthetic_table
from rheology.table import validate_table

GRID = dict(I=np.geomspace(0.01, 0.3, 5), C=[0.0, 2.0, 8.0])
LAWS = ["macaulay", "rognon", "roy", "berger"]
PARAMS = {  # each law's cohesion strong enough to tell the laws apart on this grid
    "macaulay": dict(mu_s=0.27, mu_2=0.75, I_0=0.4, b=0.3, I_1=0.05),
    "roy": dict(mu_s=0.27, mu_2=0.75, I_0=0.4, a=0.08, K_0=0.9),
    "berger": dict(mu_s=0.27, mu_2=0.75, I_0=0.4, a0=0.05, a1=2.0, a2=0.5),
}


def made_by(law, seed=0):
    table = synthetic_table(law, PARAMS[law], **GRID, K=[1e-4, 1e-3, 1e-2], noise=0.005, floor=0.005, seed=seed)
    return validate_table(table)


def ranked(table):
    starts = {law: fit_law(table, law).starting_point() for law in LAWS}
    return rank_by_prediction(table, LAWS, initial=starts, B=100, seed=1)


def test_the_generating_law_predicts_best():
    r = ranked(made_by("macaulay"))
    assert r.ranking()[0] == "macaulay"
    assert r.best == "macaulay" and r.verdict.startswith("macaulay predicts best: its held-out error is")
    lead = r.overall.iloc[0]
    assert lead.error_pct < 1.5  # the 0.5 % noise and 0.5 % floor, not a misfit
    assert (r.overall["minus_best_low"].iloc[1:] > 0).all()  # every other law worse beyond its interval
    assert set(r.scores["scheme"]) == set(SCHEMES) and (r.scores["n"] == 45).all()
    at = r.scores[r.scores["law"] == "macaulay"]
    assert (at["error_pct_low"] <= at["error_pct"]).all() and (at["error_pct"] <= at["error_pct_high"]).all()
    assert (at["error_stat"] < 3).all()  # in units of the stat error: the noise itself


@pytest.mark.parametrize("law", ["roy", pytest.param("berger", marks=pytest.mark.slow)])
def test_other_generating_laws_predict_best_too(law):
    assert ranked(made_by(law, seed=2)).ranking()[0] == law


def test_each_split_holds_out_whole_groups_and_says_which():
    table = made_by("macaulay")
    assert sorted(set(holdout_groups(table, "softness"))) == ["K = 0.0001", "K = 0.001", "K = 0.01"]
    assert len(set(holdout_groups(table, "inertial number"))) == 5
    assert len(set(holdout_groups(table, "series"))) == 9
    with pytest.raises(ValueError, match="hold-out scheme 'K' is unknown"):
        holdout_groups(table, "K")
    one_K = table[np.isclose(table["K"], 1e-3)].reset_index(drop=True)
    r = rank_by_prediction(one_K, ["macaulay"], B=10)  # one softness: that split is skipped, not faked
    assert set(r.scores["scheme"]) == {"inertial number", "series"}


def test_a_law_that_ignores_softness_predicts_a_left_out_K_worse_than_it_fits_any_K_alone():
    table = made_by("macaulay")
    alone = fits_per_softness(table, ["roy"])
    r = rank_by_prediction(table, ["macaulay", "roy"], schemes=("softness",), B=20)
    roy = r.scores.set_index("law").loc["roy"]
    assert roy.error_pct > 2 * alone["rms_pct"].max()  # far worse across K than at any K alone
