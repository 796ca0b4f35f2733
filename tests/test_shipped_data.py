"""The shipped DEM dataset (data/dem): provenance, the physics it shows, and the form of its verdicts.

These tests assert only what is decisive on these data: physics facts far from any threshold, and the
structure and statistics of the verdicts (every verdict follows from its statistic's interval; a holds or
fails that a robustness variant changes is fragile).  They never pin which claims hold, nor which law
ranks first: with one seed per point and a partly finished campaign those move with the noise, and the report says so.
"""
import json
from pathlib import Path

import numpy as np
import pytest

from cohesive.campaign.spec import load_campaign
from cohesive.verification.claims import claims_for
from cohesive.verification.decide import decide_claims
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


def test_every_row_comes_from_a_run_of_the_campaign_with_clean_provenance(table):
    campaign = load_campaign(DATA / "campaign.toml")
    folders = {p.folder: p for p in campaign.points}
    assert set(table["run"]) <= set(folders)
    for row in table.itertuples():
        record = json.loads((DATA / row.run / "result.json").read_text())
        point = folders[row.run]
        assert record["inputs"]["seed"] == point.seed and record["inputs"]["N"] == point.N >= 10000
        assert record["provenance"]["version"] and record["provenance"]["git_commit"]
        sessions = record["run"]["sessions"]
        assert sessions and all(s["commit"] for s in sessions)  # every commit the run ran on
        for s in sessions:  # a clean tree, or the diff of a dirty one beside the results
            assert not s["dirty"] or (DATA / row.run / s["diff"]).is_file()
        assert record["run"]["lost_contacts"] == 0 and record["run"]["stop_reason"]
        assert record["I_imposed"] == pytest.approx(row.I_imposed)
    assert "cohesive sweep" in (DATA / "PROVENANCE.md").read_text()


def test_rows_say_what_was_measured(table):
    # the numbers at the measured pressure: C <P> and K/<P> are the imposed ones, I <P>^(1/2) too
    np.testing.assert_allclose(table["C"] * table["P"], table["C_imposed"], rtol=1e-9)
    np.testing.assert_allclose(table["K"] / table["P"], table["K_imposed"], rtol=1e-9)
    np.testing.assert_allclose(table["I"] * np.sqrt(table["P"]), table["I_imposed"], rtol=1e-9)
    assert (table["H"] > 90).all()  # the cell of 10^4 grains is about 100 d tall
    steady = table[table["steady_mu"]]
    assert (steady["window_strain"] >= 5.0 - 1e-9).all()
    assert set(table["banding_class"]) <= {"homogeneous", "banded", "intermittent", "unresolved"}
    assert (table["homogeneous"] <= table["steady_mu"]).all()
    # steady = every quantity steady; an understated block error was raised to the short blocks' scatter
    assert (table["steady"] == (table["steady_mu"] & table["steady_phi"] & table["steady_H"])).all()
    raised = table[table["mu_err_understated"]]
    np.testing.assert_allclose(raised["mu_err"], raised["mu_err_blocks"], rtol=1e-12)


def test_the_creeping_cohesive_runs_are_steady_in_mu_while_phi_and_H_creep(table):
    """Issue 19: the homogeneous runs at K = 1e-3, C >= 20, I >= 0.07 creep in phi and H (the cohesive
    packing still dilates after 40-80 strain), not in mu: their rows serve the friction laws."""
    creeping = table[np.isclose(table["K_imposed"], 1e-3) & (table["C_imposed"] >= 20)
                     & (table["I_imposed"] >= 0.07) & (table["banding_class"] == "homogeneous")]
    assert len(creeping) >= 8
    assert creeping["steady_mu"].all()
    still = creeping[~creeping["steady_phi"]]
    assert len(still) >= len(creeping) - 2 and not still["steady_H"].any()  # phi = grain area/(L_x H)
    assert still["steady_decided_by"].str.contains("phi: ").all()
    assert not creeping["steady_decided_by"].str.contains("mu: ").any()


def test_runs_that_lost_their_pressure_are_failures_not_rows(table):
    failures = json.loads((DATA / "failures.json").read_text())
    lost = {run for run, why in failures.items() if "lost its pressure" in why}
    assert {"I0.3_C63.2_K0.0001_N10000_seed1", "I0.1_C63.2_K0.0001_N10000_seed1"} <= lost
    assert not lost & set(table["run"])
    for run in lost:
        record = json.loads((DATA / run / "result.json").read_text())
        assert record["status"] == "failed" and not (DATA / run / "table_row.csv").exists()


def test_banded_rows_carry_their_band_with_errors(table):
    banded = table[table["banding_class"] == "banded"]
    assert len(banded) >= 10
    assert ((banded["banded_fraction"] >= 0.75) & (banded["banded_fraction_err"] > 0)).all()
    assert ((banded["band_width"] > 0) & (banded["band_width"] < banded["H"])).all()
    assert (banded["band_width_err"] < banded["band_width"]).all()
    assert (banded["band_wander"] > 0).all()
    # a band's short blocks have Delta v above the homogeneity threshold, their mean well resolved
    assert ((banded["delta_v_block"] > 0.15) & (banded["delta_v_block_err"] < 0.5 * banded["delta_v_block"])).all()


def dry_series(table, K=1e-3):
    """The steady C = 0 rows at softness K, one per imposed I (the first seed where a point has two)."""
    dry = table[(table["C_imposed"] == 0) & np.isclose(table["K_imposed"], K) & table["steady_mu"]]
    return dry.sort_values(["I_imposed", "seed"]).drop_duplicates("I_imposed").sort_values("I")


def test_cohesionless_flow_curve_is_the_2d_one(table):
    dry = dry_series(table)
    assert len(dry) >= 3
    # mu rises and phi falls with I: each step between neighbours is many combined errors
    for a, b in zip(dry.iloc[:-1].itertuples(), dry.iloc[1:].itertuples()):
        assert b.mu - a.mu > 5 * np.hypot(a.mu_err, b.mu_err) and a.phi > b.phi
    # literature.md section 8 (2D disks, mu_p ~ 0.5): dphi/dI ~ -0.3, mu ~ 0.25 + b I with b ~ 0.8-1.2
    slope = np.polyfit(dry["I"], dry["phi"], 1)[0]
    assert -0.4 < slope < -0.25
    mu_slope, mu_0 = np.polyfit(dry["I"], dry["mu"], 1)
    assert 0.25 < mu_0 < 0.33 and 0.6 < mu_slope < 1.3
    if dry["I"].min() <= 0.02:
        assert 0.80 < dry["phi"].iloc[0] < 0.82 and 0.25 < dry["mu"].iloc[0] < 0.30
    # without cohesion every steady flow is homogeneous: the baseline of the banding classes
    assert (table[(table["C_imposed"] == 0) & table["steady_mu"]]["banding_class"] == "homogeneous").all()


def test_cohesion_raises_friction_and_softer_grains_feel_it_more(table):
    steady = table[table["steady_mu"]]
    decisive = 0
    for (I, K), series in steady.groupby(["I_imposed", "K_imposed"]):
        series = series.sort_values("C_imposed")
        for a, b in zip(series.iloc[:-1].itertuples(), series.iloc[1:].itertuples()):
            if abs(b.mu - a.mu) > 5 * np.hypot(a.mu_err, b.mu_err):  # only pairs that decide
                decisive += 1
                assert b.mu > a.mu, (I, K, a.C_imposed, b.C_imposed)
    assert decisive >= 5
    # at the same I and C K^(1/2), softer grains are not weaker: W, not C, carries the cohesion
    main = steady[np.isclose(steady["K_imposed"], 1e-3)]
    soft = steady[np.isclose(steady["K_imposed"], 1e-2)]
    pairs = main.merge(soft, on="I_imposed", suffixes=("", "_soft"))
    same_C = pairs[np.isclose(pairs["C_imposed"], pairs["C_imposed_soft"]) & (pairs["C_imposed"] > 0)]
    for row in same_C.itertuples():  # same C, ten times softer: more friction
        if abs(row.mu_soft - row.mu) > 5 * np.hypot(row.mu_err, row.mu_err_soft):
            assert row.mu_soft > row.mu


def test_figure_one_slopes_are_positive_and_never_decisively_rise_with_inertial_number(decided):
    _, d = decided
    slopes = d.data.slope_fit.slopes.sort_values("I")
    assert (slopes["a"] > 3 * slopes["a_err"]).all()  # cohesion raises g = mu/mu_d at every I
    # the seed's figure 1 inset: a(I) falls with I; the data may not decide it, but never say the reverse
    low, high = slopes.iloc[0], slopes.iloc[-1]
    assert low["a"] - high["a"] > -3 * np.hypot(low["a_err"], high["a_err"])


def test_the_stat_errors_alone_do_not_explain_the_scatter(decided):
    rows, d = decided
    # decisive: with mu_err alone Macaulay's law has a reduced chi-square far above 1, and the fitted floor's
    # bootstrap interval is far from 0
    assert fit_law(rows, "macaulay", error_model=ErrorModel("none")).redchi > 10
    assert d.data.fits["macaulay"].intervals["floor"][0] > 0.02


def test_every_verdict_follows_from_its_interval_and_a_variant_that_changes_it_makes_it_fragile(decided):
    rows, d = decided
    assert [v.name for v in d.verdicts] == [c.name for c in claims_for(set(LAWS))]  # every claim is reported
    for v in d.verdicts:
        assert v.B == B and 0 <= v.evaluated <= B and v.quote and v.statement
        assert v.verdict in ("holds", "fails", "undecided", "fragile")
        if v.verdict == "fragile":
            assert v.decided in ("holds", "fails") and v.fragile_by
            assert all(v.sensitivity[label] != v.decided for label in v.fragile_by)
        elif v.verdict in ("holds", "fails"):
            assert all(x in (v.verdict, "n/a") for x in v.sensitivity.values()), v.sensitivity
        for name, value in v.estimates.items():
            low, high = v.intervals[name]
            assert value is None or not np.isfinite(low) or low <= high
    n_series = len(set(series_keys(rows)))
    assert len(d.robustness.ranking) == 1 + 3 + n_series


def test_the_softness_exponent_is_measured_with_an_interval(decided):
    _, d = decided
    low, high = d.data.softness.intervals["beta"]
    assert low < d.data.beta < high and high - low < 0.3


def test_the_headline_names_a_law_only_when_every_variant_agrees(decided):
    _, d = decided
    bests = set(d.robustness.ranking["best"])
    if d.best is None:
        assert d.headline.startswith("best law: **undecided** between")
    else:
        assert bests == {d.best} and d.win_shares[d.best] >= 0.95
