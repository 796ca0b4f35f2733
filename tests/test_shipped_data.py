"""The shipped DEM dataset (data/dem): provenance, the physics it shows, and the form of its verdicts.

These tests assert only what is decisive on these data: physics facts far from any threshold, and the
structure and statistics of the verdicts (every "holds" has a bootstrap fraction >= 0.95 and survives
every robustness variant, every "fails" <= 0.05 likewise).  They never pin which claims hold, nor which law
ranks first: on 37 homogeneous rows of one seed those move with the noise, and the report says so.
"""
import json
from pathlib import Path

import numpy as np
import pytest

from cohesive.campaign import load_campaign
from cohesive.claims import CLAIMS
from cohesive.decide import decide_claims
from rheology.error_model import ErrorModel
from rheology.fit import fit_law
from rheology.laws import LAWS
from rheology.selection import select_rows, series_keys
from rheology.table import load_table

DATA = Path(__file__).resolve().parents[1] / "data" / "dem"


@pytest.fixture(scope="module")
def table():
    return load_table(DATA / "table.parquet")


B = 40  # enough for the structure; `cohesive verify` uses 200


@pytest.fixture(scope="module")
def decided(table):
    rows, _ = select_rows(table)
    return rows, decide_claims(rows, list(LAWS), B=B, seed=0)


def test_every_row_comes_from_a_run_of_the_campaign_with_its_provenance(table):
    campaign = load_campaign(DATA / "campaign.toml")
    folders = {p.folder: p for p in campaign.points}
    assert set(table["run"]) <= set(folders)
    for row in table.itertuples():
        record = json.loads((DATA / row.run / "result.json").read_text())
        point = folders[row.run]
        assert record["inputs"]["seed"] == point.seed and record["inputs"]["N"] == point.N >= 2000
        assert record["provenance"]["version"] and record["provenance"]["git_commit"]
        assert record["run"]["lost_contacts"] == 0
        assert record["I_imposed"] == pytest.approx(row.I_imposed)
    assert "cohesive sweep" in (DATA / "PROVENANCE.md").read_text()


def test_the_grid_covers_the_seeds_figure_one_and_three_softnesses(table):
    main = table[table["K"] == 1e-3]
    assert main["I_imposed"].min() <= 0.005 and main["I_imposed"].max() >= 0.3
    assert main["C"].min() == 0 and main["C"].max() >= 50
    assert {1e-4, 1e-3, 1e-2} <= set(table["K"])


def test_cohesionless_flow_curve_is_the_2d_one(table):
    dry = table[(table["C"] == 0) & (table["K"] == 1e-3)].sort_values("I")
    # literature.md section 8: mu -> 0.25-0.30 as I -> 0, phi_max ~ 0.80-0.82, dphi/dI ~ -0.3
    assert dry["mu"].is_monotonic_increasing and dry["phi"].is_monotonic_decreasing
    assert 0.25 < dry["mu"].iloc[0] < 0.30 and 0.45 < dry["mu"].iloc[-1] < 0.6
    assert 0.80 < dry["phi"].iloc[0] < 0.82
    slope = np.polyfit(dry["I"], dry["phi"], 1)[0]
    assert -0.4 < slope < -0.25
    assert (dry["delta_v"] <= 0.15).all()  # homogeneous without cohesion


def test_cohesion_raises_friction_and_softer_grains_feel_it_more(table):
    main = table[table["K"] == 1e-3]
    mu = main.pivot_table(index="I_imposed", columns="C", values="mu")
    for C_low, C_high in ((0, 2), (2, 5), (5, 10)):
        assert (mu[C_high] > mu[C_low]).all(), (C_low, C_high)
    # at fixed I and C, friction grows with the softness K: the cohesion enters through C K^(1/2) (W),
    # not through C alone (what tells C and W apart)
    def mu_at(I, C, K):
        return float(table[np.isclose(table["I_imposed"], I) & (table["C"] == C) & (table["K"] == K)]["mu"].iloc[0])
    # (only the decisive pairs: more than 10 combined standard errors apart; at I = 0.01, C = 5 the two
    # softnesses differ by 1.8 errors, which decides nothing)
    assert mu_at(0.2, 10, 1e-4) < mu_at(0.2, 10, 1e-3)
    assert mu_at(0.2, 5, 1e-3) < mu_at(0.2, 5, 1e-2)


def test_cohesive_flows_band_at_low_inertial_number(table):
    steady = table[table["steady"]]
    banded = steady[steady["delta_v"] > 0.15]
    assert banded["C"].min() > 0  # no band without cohesion
    low_I_high_C = steady[(steady["I_imposed"] <= 0.02) & (steady["C"] >= 20) & (steady["K"] == 1e-3)]
    assert (low_I_high_C["delta_v"] > 0.15).mean() >= 0.5
    assert (steady[steady["C"] == 0]["delta_v"] <= 0.15).all()


def test_figure_one_slope_falls_with_inertial_number(decided):
    _, d = decided
    slopes = d.data.slope_fit.slopes.sort_values("I")
    low, high = slopes.iloc[0], slopes.iloc[-1]
    # the seed's figure 1 inset: a(I) falls with I; here by more than 3 combined errors (mu_d's included)
    assert low["a"] - high["a"] > 3 * np.hypot(low["a_err"], high["a_err"])


def test_the_stat_errors_alone_do_not_explain_the_scatter(decided):
    rows, d = decided
    # decisive: with mu_err alone Macaulay's law has a reduced chi-square far above 1, and the fitted floor's
    # bootstrap interval is far from 0
    assert fit_law(rows, "macaulay", error_model=ErrorModel("none")).redchi > 10
    assert d.data.fits["macaulay"].intervals["floor"][0] > 0.02


def test_every_verdict_is_decided_by_its_bootstrap_fraction_and_survives_every_variant(decided):
    rows, d = decided
    assert [v.name for v in d.verdicts] == [c.name for c in CLAIMS]  # every claim of the seed is reported
    for v in d.verdicts:
        assert v.B == B and 0 <= v.evaluated <= B
        if v.decision == "holds":
            assert v.p >= 0.95 and all(x is not False for x in v.robustness.values()), v
        elif v.decision == "fails":
            assert v.p <= 0.05 and all(x is not True for x in v.robustness.values()), v
        else:
            assert v.decision == "undecided"
            assert v.flipped_by or v.p is None or 0.05 < v.p < 0.95 or v.evaluated < B / 2
    n_series = len(set(series_keys(rows)))
    assert len(d.robustness.ranking) == 1 + 3 + n_series


def test_the_headline_names_a_law_only_when_every_variant_agrees(decided):
    _, d = decided
    bests = set(d.robustness.ranking["best"])
    if d.best is None:
        assert d.headline.startswith("best law: **undecided** between")
    else:
        assert bests == {d.best} and d.win_shares[d.best] >= 0.95
