"""The verification loop: DEM table -> the registered laws, ranked by how well they predict held-out
rows (rheology.holdout), with the in-sample AICc beside -> the seed's claims, each a quoted sentence, a
statistic with its 95 % interval and a verdict, with a sensitivity table -> continuum predictions ->
Delta v against the DEM.

    report = verify(load_table("data/dem/table.parquet"), "out/verify")

Writes into the output folder: prediction.csv (held-out errors per law and split), comparison.csv (the
in-sample ranking), per_softness.csv (each law fitted to each K alone), ranking_robustness.csv,
claims.csv (each claim's statistic, interval, verdict and every variant's verdict), fits.json,
fit_reports.txt, flow_curves.png, residuals.png, enhancement.png (the seed's figure 1), banding.csv
(every law's and the DEM flow curve's continuum prediction per DEM row), banding_widths.csv,
banding_confusion.csv, banding_height.csv (when the height runs are given), banding.png
(cohesive.verification.banding_study), and report.md (cohesive.verification.report), which leads with
the prediction ranking, the softness exponent beta and the claims.

The table is validated and split once (:class:`VerifyRows`); each stage is given those rows, and the
report is built from the named parts of :class:`VerifyReport`.
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from rheology.compare import compare
from rheology.enhancement import Reconciliation, SlopeFit, reconcile
from rheology.error_model import DEFAULT_ERROR_MODEL, ErrorModel
from rheology.holdout import PredictionRanking, fits_per_softness, rank_by_prediction
from rheology.laws import LAWS
from rheology.plots import plot_enhancement, plot_flow_curves, plot_residuals
from rheology.provenance import atomic_write_csv, atomic_write_json, atomic_write_text, provenance, save_figure
from rheology.selection import UNSTEADY, UNSTEADY_MU, select_rows, series_keys
from rheology.table import validate_table

from .banding import scores
from .banding_study import BandingStudy, banding_study
from .claims import Claim, Verdict
from .decide import Decision, decide_claims
from .report import plot_banding_study, render_report
from .robustness import FLOORS

logger = logging.getLogger(__name__)

DEFAULT_BOOTSTRAP = 200


def split_rows(table: pd.DataFrame, *, homogeneous_only=True, steady_only=True):
    """(fitted, banded, unsteady): the rows a local law is fitted to, and the two kinds left out of the fit
    (:func:`rheology.selection.select_rows`; `steady_only` / `homogeneous_only` False keep the unsteady /
    banded rows in the fit).  Banded rows still enter the banding comparison."""
    kept, dropped = select_rows(table, steady=steady_only, homogeneous=homogeneous_only)
    is_unsteady = dropped["reason"].isin((UNSTEADY, UNSTEADY_MU)).to_numpy()
    unsteady = dropped[is_unsteady].drop(columns="reason").reset_index(drop=True)
    banded = dropped[~is_unsteady].drop(columns="reason").reset_index(drop=True)
    return kept, banded, unsteady


@dataclass(frozen=True)
class VerifyRows:
    """The table of one verification, validated once and split once: what every stage of `verify` is given
    (each trusts that the rows are validated and passes them on as they are)."""

    source: str  # how messages and the report name the table
    table: pd.DataFrame  # every row, validated (rheology.table.validate_table): the banding comparison's
    fitted: pd.DataFrame  # the rows the laws are fitted to (split_rows)
    banded: pd.DataFrame  # steady banded rows, left out of the fits
    unsteady: pd.DataFrame  # rows whose run found no steady window, left out of the fits
    series: np.ndarray  # rheology.selection.series_keys of the fitted rows, one label per row

    @classmethod
    def of(cls, table: pd.DataFrame, *, source="table", steady_only=True, homogeneous_only=True) -> "VerifyRows":
        """Validate `table` and split it (:func:`split_rows`); no row to fit is a ValueError."""
        table = validate_table(table, source=source)
        fitted, banded, unsteady = split_rows(table, homogeneous_only=homogeneous_only, steady_only=steady_only)
        if fitted.empty:
            raise ValueError(f"{source}: no steady{' homogeneous' if homogeneous_only else ''} row to fit")
        return cls(source, table, fitted, banded, unsteady, series_keys(fitted))

    @property
    def not_fitted(self) -> pd.DataFrame:
        """The banded and the unsteady rows (the flow-curve figure's open symbols)."""
        return pd.concat([self.banded, self.unsteady], ignore_index=True)


@dataclass
class Ranking:
    """The laws fitted to the rows and ranked: in sample by AICc, and by held-out prediction."""

    comparison: pd.DataFrame  # rheology.compare.compare, with each law's bootstrap win share
    fits: dict  # law -> FitResult on the fitted rows (Macaulay's included), with bootstrap intervals
    prediction: PredictionRanking | None  # the headline ranking; None when nothing can be held out
    per_softness: pd.DataFrame  # each law fitted to each K alone
    error_model: ErrorModel


@dataclass
class FigureOne:
    """The seed's figure 1 on the fitted rows and its reconciliation with the full Macaulay fit."""

    slope_fit: SlopeFit | None
    error: str  # why there is no slope fit, when there is none
    reconciliation: Reconciliation | None


@dataclass
class Banding:
    """The banding comparison (cohesive.verification.banding_study), or why it was not done."""

    study: BandingStudy | None = None
    note: str = ""  # why the comparison was not done, when it was not
    confusion: pd.DataFrame | None = None  # the first source's matrix on the non-calibration rows
    agreement: float | None = None  # its agreement, when decided


@dataclass
class VerifyReport:
    """What `verify` found, in its named parts; the attributes below read them (report.md's sections use
    them)."""

    rows: VerifyRows
    ranking: Ranking
    decision: Decision  # cohesive.verification.decide: the analyses, bootstrap, robustness and claims
    figure_one: FigureOne
    banding_comparison: Banding
    folder: Path
    seconds: dict = field(default_factory=dict)  # wall time of each stage

    # the rows
    left_out = property(lambda self: self.rows.unsteady, doc="rows without a steady window, not fitted")
    banded = property(lambda self: self.rows.banded, doc="steady banded rows (not homogeneous), not fitted")
    # the ranking
    comparison = property(lambda self: self.ranking.comparison)
    fits = property(lambda self: self.ranking.fits)
    prediction = property(lambda self: self.ranking.prediction, doc="the headline ranking, by held-out prediction")
    per_softness = property(lambda self: self.ranking.per_softness)
    error_model = property(lambda self: self.ranking.error_model)
    # the decision
    analysis = property(lambda self: self.decision.data, doc="the analysis of the fitted rows")
    bootstrap = property(lambda self: self.decision.runs)
    robustness = property(lambda self: self.decision.robustness)
    claims = property(lambda self: self.decision.verdicts, doc="one Verdict per claim")
    context = property(lambda self: self.decision.context, doc="the regime split")
    win_shares = property(lambda self: self.decision.win_shares)
    aicc_headline = property(lambda self: self.decision.headline,
                             doc="the in-sample ranking's sentence (AICc, robustness variants, win shares)")
    # figure 1
    slope_fit = property(lambda self: self.figure_one.slope_fit)
    slope_error = property(lambda self: self.figure_one.error)
    reconciliation = property(lambda self: self.figure_one.reconciliation)
    # the banding comparison
    banding_study = property(lambda self: self.banding_comparison.study)
    banding_note = property(lambda self: self.banding_comparison.note)
    confusion = property(lambda self: self.banding_comparison.confusion)
    agreement = property(lambda self: self.banding_comparison.agreement)
    banding = property(lambda self: None if self.banding_study is None else self.banding_study.predictions,
                       doc="every source's continuum prediction per DEM row (banding.csv)")
    length = property(lambda self: None if self.banding_study is None else self.banding_study.length,
                      doc="the continuum's regularisation length and its source")

    @property
    def best(self) -> str | None:
        """The best law by prediction, only when that ranking is decided."""
        return None if self.prediction is None else self.prediction.best

    @property
    def headline(self) -> str:
        """The report's headline: the prediction ranking's verdict (the AICc sentence without one)."""
        return self.aicc_headline if self.prediction is None else self.prediction.verdict


def _laws_for(table, laws):
    """The laws to compare: `laws`, or every law whose extra inputs (phi, alpha) the table has."""
    if laws is not None:
        return list(laws)
    return [name for name, law in LAWS.items() if all(k in table.columns for k in law.extra_inputs)]


def _stage(progress, stage):
    if not callable(progress):
        return None
    return lambda done, total: progress(stage, done, total)


DEFAULT_BANDING_LAWS = ("macaulay",)  # besides the best-predicting law and the DEM's own flow curve


def banding_sources(fits: dict, ranking: Sequence[str], banding_laws: Sequence[str] | None = None) -> list[str]:
    """The fitted laws whose continuum the banding comparison runs, in report order.

    Each law costs a continuum solve per DEM row (most of `verify`'s time), so by default the comparison
    runs the law that predicts best (first of `ranking`) and Macaulay's (the seed's model) beside the DEM's
    own flow curve, which banding_study always adds; ``banding_laws=["all"]`` runs every fitted law, and a
    list of names runs those.  A name that was not fitted is a ValueError naming the fitted ones.
    """
    if banding_laws is not None and list(banding_laws) == ["all"]:
        wanted = list(ranking) + [law for law in fits if law not in ranking]
    elif banding_laws is not None:
        unknown = [law for law in banding_laws if law not in fits]
        if unknown:
            raise ValueError(f"banding_laws: {', '.join(unknown)} not fitted; allowed: all, {', '.join(fits)}")
        wanted = list(banding_laws)
    else:
        wanted = list(ranking[:1]) + list(DEFAULT_BANDING_LAWS)
    chosen = []
    for law in wanted:
        if law in fits and fits[law] is not None and law not in chosen:
            chosen.append(law)
    return chosen


def verify(table: pd.DataFrame, out, *, source="table", laws=None, folds=None, seed=0, length=None,
           homogeneous_only=True, steady_only=True, progress=True, bootstrap=DEFAULT_BOOTSTRAP, error_model=None,
           floors=FLOORS, formats: Sequence[str] = ("png",), banded_table: pd.DataFrame | None = None,
           height_table: pd.DataFrame | None = None, banding_laws: Sequence[str] | None = None) -> VerifyReport:
    """Run the whole verification on `table` and write its outputs and report.md into `out`.

    The laws (default: every law the table has inputs for; Macaulay's law is always fitted, for I_1) are
    fitted to the steady homogeneous rows (:func:`split_rows`; `steady_only` / `homogeneous_only` False
    keep the others) under `error_model` (default: mu_err plus a fitted relative floor), ranked by AICc
    with grouped cross-validation (`folds` of whole series; None: leave one series out), refitted on
    `bootstrap` resamples of the runs (seeded by `seed`) for intervals, win shares and the claims, and
    again under the robustness variants (fixed relative `floors`, and leave-one-series-out).  The banding
    comparison takes every steady row.  `progress`: a callable(stage, done, total) for the stages
    cross-validation, bootstrap, robustness and continuum (anything else reports nothing; the command
    line draws bars from it).  `formats`: the figure formats written (png, pdf, svg)."""
    clock = {"start": time.perf_counter()}
    rows = VerifyRows.of(table, source=source, steady_only=steady_only, homogeneous_only=homogeneous_only)
    model = DEFAULT_ERROR_MODEL if error_model is None else error_model
    laws = _laws_for(rows.fitted, laws)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)

    details = {}
    comparison = compare(rows.fitted, laws, folds=folds, seed=seed, error_model=model, details=details,
                         progress=_stage(progress, "cross-validation"))
    cv = details["cross_validation"]
    cv_fits = cv.fits if folds is None and cv is not None else None  # leave one series out: reused below
    clock["ranking"] = time.perf_counter()
    starts = {law: fit.starting_point() for law, fit in details["fits"].items()}
    try:
        prediction = rank_by_prediction(rows.fitted, laws, error_model=model, initial=starts, seed=seed,
                                        fold_fits=None if cv_fits is None else {"series": cv_fits},
                                        progress=_stage(progress, "prediction"))
    except ValueError as exc:  # one softness, one I and one series: nothing to hold out
        prediction = None
        logger.warning("verify: no ranking by prediction: %s", exc)
    per_softness = fits_per_softness(rows.fitted, laws, error_model=model, initial=starts)
    clock["prediction"] = time.perf_counter()
    decision = decide_claims(rows.fitted, laws, error_model=model, B=bootstrap, seed=seed, floors=floors,
                             fits=details["fits"], cv_fits=cv_fits, series=rows.series,
                             progress=progress if callable(progress) else None)
    fits = {law: fit for law, fit in decision.data.fits.items() if fit is not None}  # Macaulay's included
    ranking = Ranking(comparison=comparison.assign(win_share=[decision.win_shares.get(law, np.nan)
                                                              for law in comparison["law"]]),
                      fits=fits, prediction=prediction, per_softness=per_softness, error_model=model)
    clock["verdicts"] = time.perf_counter()
    slope_fit = decision.data.slope_fit
    figure_one = FigureOne(slope_fit=slope_fit, error=decision.data.errors.get("figure 1", ""),
                           reconciliation=None if slope_fit is None or fits.get("macaulay") is None
                           else reconcile(slope_fit, fits["macaulay"], rows.fitted, error_model=model))

    _write_fits(out, rows, ranking, decision, seed=seed)
    _draw_fits(out, rows, ranking, figure_one, formats)
    order = prediction.ranking() if prediction is not None else list(comparison["law"])
    banding = _banding(out, rows, {law: fits[law] for law in banding_sources(fits, order, banding_laws)},
                       banded_table=banded_table, height_table=height_table, length=length, seed=seed,
                       progress=_stage(progress, "continuum"), formats=formats)
    clock["end"] = time.perf_counter()
    seconds = {"ranking": clock["ranking"] - clock["start"], "prediction": clock["prediction"] - clock["ranking"],
               "verdicts": clock["verdicts"] - clock["prediction"],
               "figures and banding": clock["end"] - clock["verdicts"], "total": clock["end"] - clock["start"]}
    report = VerifyReport(rows=rows, ranking=ranking, decision=decision, figure_one=figure_one,
                          banding_comparison=banding, folder=out, seconds=seconds)
    atomic_write_text(out / "report.md", render_report(report, source=source))
    return report


def _claims_table(verdicts) -> pd.DataFrame:
    """claims.csv: each claim's verdict, statistic, interval, reason, quote and every variant's verdict."""
    return pd.DataFrame([
        {"claim": v.name, "verdict": v.verdict, "before sensitivity": v.decided, "statistic": v.statistic_text(),
         **{f"{k}": x for k, x in v.estimates.items()},
         **{f"{k} low": iv[0] for k, iv in v.intervals.items()}, **{f"{k} high": iv[1] for k, iv in v.intervals.items()},
         "reason": v.reason, "evaluated": v.evaluated, "B": v.B, "fragile by": "; ".join(v.fragile_by),
         "where": v.where, "quote": v.quote, "statement": v.statement,
         **{f"variant: {k}": x for k, x in v.sensitivity.items()}} for v in verdicts])


def _write_fits(out: Path, rows: VerifyRows, ranking: Ranking, decision: Decision, *, seed) -> None:
    """The rankings, the claims and the fits: prediction.csv, comparison.csv, per_softness.csv,
    ranking_robustness.csv, claims.csv, fits.json and fit_reports.txt."""
    if ranking.prediction is not None:
        atomic_write_csv(out / "prediction.csv", ranking.prediction.scores)
    atomic_write_csv(out / "comparison.csv", ranking.comparison)
    atomic_write_csv(out / "per_softness.csv", ranking.per_softness)
    atomic_write_csv(out / "ranking_robustness.csv", decision.robustness.ranking)
    atomic_write_csv(out / "claims.csv", _claims_table(decision.verdicts))
    atomic_write_json(out / "fits.json", {"table": rows.source, "provenance": provenance(seed=seed),
                                          "error_model": ranking.error_model.label(),
                                          "bootstrap": decision.runs.describe(),
                                          "fits": {k: v.to_dict() for k, v in ranking.fits.items()}})
    atomic_write_text(out / "fit_reports.txt", "\n\n".join(fit.report() for fit in ranking.fits.values()) + "\n")


def _draw_fits(out: Path, rows: VerifyRows, ranking: Ranking, figure_one: FigureOne, formats) -> None:
    """flow_curves.png, residuals.png and, with a slope fit, enhancement.png (the seed's figure 1)."""
    save_figure(plot_flow_curves(rows.fitted, ranking.fits, left_out=rows.not_fitted), out / "flow_curves.png",
                formats)
    save_figure(plot_residuals(rows.fitted, ranking.fits), out / "residuals.png", formats)
    if figure_one.slope_fit is not None:
        save_figure(plot_enhancement(rows.fitted, figure_one.slope_fit), out / "enhancement.png", formats)


def _banding(out: Path, rows: VerifyRows, fits: dict, *, formats, **options) -> Banding:
    """The banding comparison of every row of the table with the laws of `fits` (banding_study's
    `options`), its tables (banding.csv, banding_widths.csv, banding_confusion.csv, banding_height.csv) and
    banding.png; or why it is not done (no banding class, or no cell height H)."""
    table = rows.table
    if "banding_class" not in table.columns and "delta_v" not in table.columns:
        return Banding()
    if not ("H" in table and np.isfinite(table["H"].to_numpy(float)).any()):
        note = ("The table has no cell height `H` for every row (the continuum's period), so the banding "
                "comparison is not done; re-analyse the campaign (`cohesive reanalyse`) to add it.")
        logger.warning("verify: %s", note.replace("`", ""))
        return Banding(note=note)
    study = banding_study(table, fits, **options)
    atomic_write_csv(out / "banding.csv", study.predictions)
    atomic_write_csv(out / "banding_widths.csv", study.widths)
    atomic_write_csv(out / "banding_confusion.csv", pd.concat(
        [study.matrix(name, half).reset_index().rename(columns={"index": "DEM"}).assign(source=name, rows=half)
         for name in study.sources for half in ("test", "non-calibration")], ignore_index=True))
    if study.height is not None:
        atomic_write_csv(out / "banding_height.csv", study.height)
    save_figure(plot_banding_study(study), out / "banding.png", formats)
    confusion = study.matrix(study.sources[0], "non-calibration")
    sc = scores(confusion)
    return Banding(study=study, confusion=confusion, agreement=sc["agreement"] if sc["decided"] else None)


__all__ = ["verify", "VerifyReport", "VerifyRows", "Ranking", "FigureOne", "Banding", "Claim", "Verdict",
           "render_report", "split_rows", "banding_sources"]
