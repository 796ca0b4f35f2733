"""The verification harness on synthetic tables: claims, banding predictions, confusion table, report."""
import numpy as np
import pandas as pd
import pytest

from cohesive.claims import evaluate_claims
from cohesive.verify import verify
from rheology.compare import compare
from rheology.fit import fit_law
from rheology.laws import LAWS
from rheology.synthetic import synthetic_table

WEAKENING = dict(mu_s=0.27, mu_2=0.75, I_0=0.4, b=0.05, I_1=0.03)


@pytest.fixture(scope="module")
def macaulay_table():
    return synthetic_table("macaulay", WEAKENING, I=np.geomspace(0.005, 0.3, 7), C=[0, 5, 10, 20, 40],
                           K=[1e-3], noise=0.005, seed=4)


def test_claims_on_macaulay_data(macaulay_table):
    fits = {}
    comparison = compare(macaulay_table, folds=3, fits=fits)
    claims = {c.statement: c for c in evaluate_claims(comparison, macaulay_table, fits)}
    assert claims["macaulay captures both regimes"].holds
    weakening = [c for s, c in claims.items() if s.startswith("at high C")][0]
    assert weakening.holds and "dmu/dI" in weakening.evidence
    # on data made by Macaulay's law no other law captures both regimes
    for law in ("rognon", "roy", "berger", "mandal", "gu"):
        own = [c for s, c in claims.items() if s.startswith(law + " ")][0]
        assert law in own.evidence


def test_verify_writes_the_report(macaulay_table, tmp_path):
    table = macaulay_table.assign(delta_v=np.where((macaulay_table["C"] >= 20) & (macaulay_table["I"] < 0.02), 0.5, 0.05),
                                  N=2000, steady=True, H=100.0)
    table.loc[0, "steady"] = False  # a run without a steady window (homogeneous row): reported, not fitted
    report = verify(table, tmp_path, folds=3, progress=False)
    text = (tmp_path / "report.md").read_text()
    assert report.comparison["law"].iloc[0] == "macaulay"
    for name in ("comparison.csv", "fits.json", "flow_curves.png", "residuals.png", "enhancement.png",
                 "banding.csv", "banding.png"):
        assert (tmp_path / name).exists(), name
    assert "## Laws ranked by AIC" in text and "figure 1" in text and "agree on banding" in text
    assert 0.0 <= report.agreement <= 1.0
    banded = int((table["delta_v"] > 0.15).sum())
    assert len(report.left_out) == 1 and len(report.banded) == banded > 0
    assert report.fits["macaulay"].ndata == len(table) - 1 - banded  # fitted: steady and homogeneous rows
    assert len(report.banding) == len(table) - 1  # every steady row is compared for banding
    assert "1 left out because their run found no steady window" in text
    assert f"{banded} banded rows" in text
