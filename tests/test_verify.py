"""The verification harness on synthetic tables: banding predictions, confusion table, the report and its verdicts."""
import numpy as np
import pandas as pd
import pytest

from cohesive.verification.verify import verify
from rheology.synthetic import synthetic_table

WEAKENING = dict(mu_s=0.27, mu_2=0.75, I_0=0.4, b=0.05, I_1=0.03)


@pytest.fixture(scope="module")
def macaulay_table():
    return synthetic_table("macaulay", WEAKENING, I=np.geomspace(0.005, 0.3, 7), C=[0, 5, 10, 20, 40],
                           K=[1e-3], noise=0.005, seed=4)


def test_verify_writes_the_report(macaulay_table, tmp_path):
    banded = (macaulay_table["C"] >= 20) & (macaulay_table["I"] < 0.02)
    table = macaulay_table.assign(delta_v=np.where(banded, 0.5, 0.05),
                                  N=2000, steady=True, H=100.0)
    table.loc[0, "steady"] = False  # a run without a steady window (homogeneous row): reported, not fitted
    report = verify(table, tmp_path, folds=None, progress=False, bootstrap=20, laws=["macaulay", "rognon", "berger"],
                    banding_laws=["all"])
    text = (tmp_path / "report.md").read_text()
    assert report.comparison["law"].iloc[0] == "macaulay"
    for name in ("prediction.csv", "comparison.csv", "per_softness.csv", "ranking_robustness.csv", "claims.csv",
                 "fits.json", "fit_reports.txt", "flow_curves.png", "residuals.png", "enhancement.png", "banding.csv",
                 "banding.png"):
        assert (tmp_path / name).exists(), name
    headings = ["## Laws ranked by prediction (the headline)", "**Softness exponent beta**",
                "## The seed's section-3 claims", "## In sample: the laws ranked by AICc",
                "### The ranking under each robustness variant", "## Fit warnings", "## The seed's figure 1",
                "### Sensitivity: each claim's verdict under each robustness variant",
                "## Banding: continuum prediction against the DEM"]
    at = [text.index(h) if h in text else -1 for h in headings]
    assert -1 not in at and at == sorted(at), dict(zip(headings, at))  # the report leads with the prediction
    assert report.prediction.ranking()[0] == "macaulay" and report.headline == report.prediction.verdict
    assert report.headline in text.replace("**", "") or report.headline[1:] in text
    for heading in ("## Banding: continuum prediction against the DEM", "**Regularisation length, held out.**",
                    "height runs not yet available"):
        assert heading in text, heading
    assert 0.0 <= report.agreement <= 1.0
    banded = int((table["delta_v"] > 0.15).sum())
    assert len(report.left_out) == 1 and len(report.banded) == banded > 0
    assert report.fits["macaulay"].ndata == len(table) - 1 - banded  # fitted: steady and homogeneous rows
    # every row whose mu and class are measured is compared for banding (the unsteady one too), by every law
    # fitted (banding_laws all) and by the DEM's own flow curve; the banded runs are split in two halves for l
    study = report.banding_study
    assert len(study.rows) == len(table) and len(report.banding) == len(table) * len(study.sources)
    assert study.sources[-1] == "DEM flow curve" and set(report.fits) <= set(study.sources)
    assert len(study.calibration_runs) == banded // 2 and len(study.test_runs) == banded - banded // 2
    assert "1 left out because their run found no steady window" in text
    assert (tmp_path / "banding_widths.csv").exists() and (tmp_path / "banding_confusion.csv").exists()
    assert f"{banded} banded rows" in text
    # the claims: each with its quoted sentence, its statistic and interval, and a verdict in the report
    names = {v.name for v in report.claims}
    assert {"macaulay (fixed K)", "rognon (all K)", "berger (fixed K)", "weakening", "strength plateau",
            "energy scaling", "K-collapse"} <= names
    assert next(v for v in report.claims if v.name == "K-collapse").verdict == "undecided"  # one softness: no beta
    for v in report.claims:
        assert v.B == 20 and f"| {v.name} | {v.verdict} |" in text and v.quote in text
        assert v.verdict in ("holds", "fails", "undecided", "fragile")
        assert (v.verdict == "fragile") == bool(v.fragile_by)
    assert report.fits["macaulay"].intervals and report.fits["macaulay"].bootstrap["B"] == 20
    variants = set(report.robustness.ranking["variant"])
    assert {"fitted floor (the data)", "floor 0 %", "floor 2 %", "floor 5 %"} <= variants
    assert len(variants) == 4 + table[table["steady"]]["C"].nunique()  # one per series left out (one K)


def test_verify_without_cell_heights_says_why_there_is_no_banding_comparison(macaulay_table, tmp_path):
    """The shipped table predates the H column: verify still reports, and says what to do (and can write
    vector figures)."""
    table = macaulay_table.assign(delta_v=0.05, steady=True)
    report = verify(table, tmp_path, progress=False, bootstrap=4, laws=["macaulay", "rognon"], floors=(),
                    formats=("png", "pdf"))
    assert report.banding is None and "no cell height `H`" in report.banding_note
    assert "cohesive reanalyse" in (tmp_path / "report.md").read_text()
    assert (tmp_path / "flow_curves.pdf").read_bytes().startswith(b"%PDF")


def test_banding_runs_the_best_law_and_macaulay_by_default_and_every_fit_on_request():
    from cohesive.verification.verify import banding_sources

    fits = {"macaulay": object(), "mandal": object(), "gu": object(), "berger": None}
    ranking = ["mandal", "berger", "macaulay", "gu"]
    assert banding_sources(fits, ranking) == ["mandal", "macaulay"]
    assert banding_sources(fits, ranking, ["all"]) == ["mandal", "macaulay", "gu"]  # a failed fit is skipped
    assert banding_sources(fits, ranking, ["gu"]) == ["gu"]
    with pytest.raises(ValueError, match="roy not fitted; allowed: all, macaulay"):
        banding_sources(fits, ranking, ["roy"])


def test_verify_with_height_runs_states_the_outcome_of_the_height_test(macaulay_table, tmp_path):
    """Stand-in height runs at a weakening point of the generating law (I = 0.0194, C = 40): homogeneous in
    the short cell, banded in the tall one.  The report and banding_height_outcome.csv bound l by each run
    and say whether one l explains both; the same runs the other way round are explained by none."""
    table = macaulay_table.assign(delta_v=0.05, N=2000, steady=True, H=100.0)
    point = table[(table["C"] == 40) & np.isclose(table["I"], 0.0194, rtol=0.01)]
    assert len(point) == 1
    height = point.loc[point.index.repeat(2)].reset_index(drop=True).assign(
        H=[30.0, 400.0], N=[180, 32000], delta_v=[0.05, 0.6], run=["short", "tall"])
    report = verify(table, tmp_path, folds=None, progress=False, bootstrap=10, laws=["macaulay"],
                    height_table=height, length=1.0)
    outcome = pd.read_csv(tmp_path / "banding_height_outcome.csv")
    assert (tmp_path / "banding_height.csv").exists()
    study = report.banding_study
    assert set(outcome["source"]) == set(study.sources)
    law = outcome.set_index("source").loc["macaulay"]
    h = study.height[study.height["source"] == "macaulay"].set_index("run_id")
    assert law["runs"] == 2 and law["l_min"] == pytest.approx(30.0 / h.loc["short", "L_c"])
    assert law["l_max"] == pytest.approx(400.0 / h.loc["tall", "L_c"]) and bool(law["consistent"])
    text = (tmp_path / "report.md").read_text()
    assert "**Outcome of the height test.**" in text and law["outcome"] in text
    # banded when short, homogeneous when tall: no l explains it, for any source
    study.height = study.height.assign(class_dem=study.height["run_id"].map({"short": "banded", "tall": "homogeneous"}))
    assert not study.height_outcome()["consistent"].any()
