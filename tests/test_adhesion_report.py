"""The adhesion report (cohesive.reports.energy_collapse) on synthetic tables with a known answer, built on the
points of the shipped experiment (data/adhesion/campaign.toml), so that the test also says the design can tell the
numbers apart."""
import numpy as np
import pandas as pd
import pytest

from cohesive.campaign.spec import load_campaign
from cohesive.cli import main
from cohesive.reports.energy_collapse import analyse, enhancement_rows, matched_sets
from rheology.numbers import capillary_energy_number, cohesion_energy_number, dmt_energy_number

NUMBER = {"W": lambda p: cohesion_energy_number(p.I, p.C, p.K), "W_dmt": lambda p: dmt_energy_number(p.I, p.C, p.K),
          "W_cap": lambda p: capillary_energy_number(p.I, p.C, p.rupture)}


def synthetic(truth, noise=0.01, seed=0):
    """A table of the experiment's points with g = 1 + b(I) X, X = truth[adhesion], 1 % errors and noise."""
    rng = np.random.default_rng(seed)
    rows = []
    for p in load_campaign("data/adhesion/campaign.toml").points:
        mu_d = 0.3 + 0.5 * p.I + 0.02 * np.log10(p.K / 1e-3)
        X = NUMBER[truth[p.adhesion]](p) if p.C > 0 else 0.0
        mu = mu_d * (1.0 + 0.4 / (1.0 + 0.02 / p.I) * X)
        rows.append({"I": p.I, "C": p.C, "K": p.K, "contact": p.contact, "adhesion": p.adhesion,
                     "rupture": p.rupture, "mu": mu * (1 + noise * rng.normal()), "mu_err": noise * mu,
                     "steady": True, "homogeneous": True})
    return pd.DataFrame(rows)


def verdict(report, adhesion, I):
    v = report.verdicts
    return v[(v["adhesion"] == adhesion) & np.isclose(v["I"], I)].iloc[0]


@pytest.mark.parametrize("truth", [{"constant": "W_dmt", "capillary": "W_cap"},
                                   {"constant": "W", "capillary": "W"},
                                   {"constant": "W", "capillary": "W_dmt"}])
def test_the_report_finds_the_number_the_data_were_made_with(truth):
    """The DMT design tells W from W^DMT; the capillary design tells W^cap from the others (same C at three
    K), not W from W^DMT (it was not built to: its verdict may then be undecided, never wrong)."""
    report = analyse(synthetic(truth))
    scores = report.scores.set_index(["adhesion", "I", "number"])
    for I in (0.02, 0.1):
        v = verdict(report, "constant", I)
        assert v["collapses_on"] == truth["constant"], v["why"]
        assert v["seed_right"] == (truth["constant"] == "W_dmt")
        v = verdict(report, "capillary", I)
        if truth["capillary"] == "W_cap":
            assert v["collapses_on"] == "W_cap" and v["seed_right"], v["why"]
        else:
            assert v["collapses_on"] in (truth["capillary"], ""), v["why"]
    right = scores.loc[("capillary", 0.1, truth["capillary"]), "chi2_n"]
    wrong = scores.loc[("capillary", 0.1, "W_cap"), "chi2_n"] / right
    assert truth["capillary"] == "W_cap" or wrong > 2.0             # the same C at three K rejects W^cap
    right = scores.loc[("constant", 0.1, truth["constant"])]
    assert right["chi2_n"] < 5.0 and right["compared"] >= 8 and right["matched_sets"] >= 2


def test_no_number_collapses_data_with_a_k_dependence_of_their_own():
    table = synthetic({"constant": "W_dmt", "capillary": "W_cap"})
    cohesive = table["C"] > 0
    table.loc[cohesive, "mu"] *= 1.0 + 0.5 * np.log10(table.loc[cohesive, "K"] / 1e-4)
    report = analyse(table)
    for adhesion in ("constant", "capillary"):
        assert verdict(report, adhesion, 0.1)["collapses_on"] == ""


def test_matched_sets_hold_the_designed_pairs():
    rows = enhancement_rows(synthetic({"constant": "W_dmt", "capillary": "W_cap"}))
    dmt = rows[(rows["adhesion"] == "constant") & (rows["I"] == 0.1)]
    for number in ("W", "W_dmt"):
        sets = matched_sets(dmt, number)
        assert len(sets) == 2 and all(len(s) == 3 for s in sets)      # two levels, three K each
    cap = rows[(rows["adhesion"] == "capillary") & (rows["I"] == 0.02)]
    assert max(len(s) for s in matched_sets(cap, "W_cap")) == 4      # three K and the short-rupture point


def test_the_command_writes_the_report(tmp_path, capsys):
    path = tmp_path / "table.csv"
    synthetic({"constant": "W_dmt", "capillary": "W_cap"}).to_csv(path, index=False)
    assert main(["adhesion", str(path), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "collapses on W_dmt (the seed's prediction)" in out and "collapses on W_cap" in out
    text = (tmp_path / "out" / "report.md").read_text()
    assert "## Matched sets" in text and (tmp_path / "out" / "collapse_hertz_capillary.png").is_file()


def test_a_table_without_dry_rows_is_refused(tmp_path):
    table = synthetic({"constant": "W_dmt", "capillary": "W_cap"})
    with pytest.raises(ValueError, match="C = 0 row"):
        analyse(table[table["C"] > 0])


def test_rows_enter_when_mu_is_steady_whatever_phi_does():
    """g = mu/mu_d needs mu's steady window only: rows whose phi and H creep are kept, rows unsteady in mu
    are not."""
    table = synthetic({"constant": "W_dmt", "capillary": "W_cap"})
    all_rows = enhancement_rows(table)
    creeping = table.assign(steady=False, steady_mu=True, steady_phi=False, steady_H=False)
    assert len(enhancement_rows(creeping)) == len(all_rows) > 0
    no_mu = creeping.assign(steady_mu=(table["C"] == 0) | (table["I"] > 0.05))
    assert set(enhancement_rows(no_mu)["I"]) == {0.1}
