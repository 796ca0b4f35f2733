"""The shipped DEM dataset (data/dem): provenance, the physics it shows, and the seed's section-3 claims.

These tests state what this project's own DEM data show.  Where the data contradict the paper, the test
asserts what the data show and says so; the verification report (`cohesive verify`) says it too.
"""
import json
from pathlib import Path

import numpy as np
import pytest

from cohesive.campaign import load_campaign
from cohesive.claims import evaluate_claims
from cohesive.verify import split_rows
from rheology.compare import compare
from rheology.enhancement import fit_cohesion_slopes
from rheology.table import load_table

DATA = Path(__file__).resolve().parents[1] / "data" / "dem"


@pytest.fixture(scope="module")
def table():
    return load_table(DATA / "table.parquet")


@pytest.fixture(scope="module")
def fitted(table):
    rows, _, _ = split_rows(table)
    fits = {}
    comparison = compare(rows, folds=5, fits=fits)
    return rows, comparison, fits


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
    assert mu_at(0.2, 10, 1e-4) < mu_at(0.2, 10, 1e-3)
    assert mu_at(0.2, 5, 1e-3) < mu_at(0.2, 5, 1e-2)
    assert mu_at(0.01, 5, 1e-3) < mu_at(0.01, 5, 1e-2)


def test_cohesive_flows_band_at_low_inertial_number(table):
    steady = table[table["steady"]]
    banded = steady[steady["delta_v"] > 0.15]
    assert banded["C"].min() > 0  # no band without cohesion
    low_I_high_C = steady[(steady["I_imposed"] <= 0.02) & (steady["C"] >= 20) & (steady["K"] == 1e-3)]
    assert (low_I_high_C["delta_v"] > 0.15).mean() >= 0.5
    assert (steady[steady["C"] == 0]["delta_v"] <= 0.15).all()


def test_figure_one_slope_falls_with_inertial_number(fitted):
    rows, _, _ = fitted
    fit = fit_cohesion_slopes(rows, K=1e-3)
    # the seed's figure 1 inset: a(I) = b K^(1/2)/(I + I_1) decreasing with I
    assert fit.b > 0 and 0 < fit.I_1 < 0.3 and fit.r_squared > 0.8
    slopes = fit.slopes.sort_values("I")
    assert slopes["a"].iloc[0] > slopes["a"].iloc[-1]


def test_macaulay_ranks_first_by_aic(fitted):
    _, comparison, _ = fitted
    assert comparison["law"].iloc[0] == "macaulay" and comparison["akaike_weight"].iloc[0] > 0.9


def test_the_seeds_section_three_claims_on_our_data(fitted):
    rows, comparison, fits = fitted
    claims = {c.statement.split(" ")[0] if not c.statement.startswith("at high C") else "weakening": c
              for c in evaluate_claims(comparison, rows, fits)}
    # The seed: Rognon's and Roy's laws capture the cohesive-strength regime only, Berger's, Mandal's and
    # Gu's the cohesive-energy regime only, Macaulay's both.  Our data (N = 2000, 37 homogeneous rows):
    assert claims["mandal"].holds  # agrees with the seed: energy regime only
    assert claims["rognon"].holds  # agrees, but only just (rmse 0.1130 against a tolerance of 0.1132)
    # Contradicted by our data, with the capture criterion of cohesive.claims (within 1.5 x the best RMSE):
    assert not claims["roy"].holds  # with the published a = 1.47 it captures neither
    assert not claims["berger"].holds  # the reverse of the seed: good in the strength regime, not the energy one
    assert not claims["gu"].holds
    assert not claims["macaulay"].holds  # first by AIC, yet within 1.5 x of the best RMSE in neither regime
    # weak shear-induced weakening at C = 10, K = 1e-3, low I, in the data and in the fitted law
    assert claims["weakening"].holds
