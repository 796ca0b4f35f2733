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
banding_confusion.csv, banding_height.csv and banding_height_outcome.csv (when the height runs are given),
banding.png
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
    """The rows a local law is fitted to, and the two kinds left out of the fit
    (:func:`rheology.selection.select_rows`).  Banded rows still enter the banding comparison.

    Parameters
    ----------
    table : pandas.DataFrame
        The validated table.
    homogeneous_only : bool
        False keeps the banded rows in the fit.
    steady_only : bool
        False keeps the unsteady rows in the fit.

    Returns
    -------
    fitted : pandas.DataFrame
        The rows to fit.
    banded : pandas.DataFrame
        The rows left out as not homogeneous.
    unsteady : pandas.DataFrame
        The rows left out because their run found no steady window.
    """
    kept, dropped = select_rows(table, steady=steady_only, homogeneous=homogeneous_only)
    is_unsteady = dropped["reason"].isin((UNSTEADY, UNSTEADY_MU)).to_numpy()
    unsteady = dropped[is_unsteady].drop(columns="reason").reset_index(drop=True)
    banded = dropped[~is_unsteady].drop(columns="reason").reset_index(drop=True)
    return kept, banded, unsteady


@dataclass(frozen=True)
class VerifyRows:
    """The table of one verification, validated once and split once: what every stage of `verify` is given
    (each trusts that the rows are validated and passes them on as they are).

    Attributes
    ----------
    source : str
        How messages and the report name the table.
    table : pandas.DataFrame
        Every row, validated (:func:`rheology.table.validate_table`): the banding comparison's.
    fitted : pandas.DataFrame
        The rows the laws are fitted to (:func:`split_rows`).
    banded : pandas.DataFrame
        The steady banded rows, left out of the fits.
    unsteady : pandas.DataFrame
        The rows whose run found no steady window, left out of the fits.
    series : numpy.ndarray
        ``rheology.selection.series_keys`` of the fitted rows, one label per row.
    """

    source: str
    table: pd.DataFrame
    fitted: pd.DataFrame
    banded: pd.DataFrame
    unsteady: pd.DataFrame
    series: np.ndarray

    @classmethod
    def of(cls, table: pd.DataFrame, *, source="table", steady_only=True, homogeneous_only=True) -> "VerifyRows":
        """Validate `table` and split it (:func:`split_rows`).

        Parameters
        ----------
        table : pandas.DataFrame
            The table of DEM rows.
        source : str
            How messages and the report name the table.
        steady_only, homogeneous_only : bool
            False keeps the unsteady / banded rows in the fit.

        Returns
        -------
        VerifyRows
            The validated rows, split.

        Raises
        ------
        ValueError
            If the table is not valid, or no row is left to fit.
        """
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
    """The laws fitted to the rows and ranked: in sample by AICc, and by held-out prediction.

    Attributes
    ----------
    comparison : pandas.DataFrame
        :func:`rheology.compare.compare`'s table, with each law's bootstrap win share.
    fits : dict
        Law name -> FitResult on the fitted rows (Macaulay's included), with bootstrap intervals.
    prediction : rheology.holdout.PredictionRanking or None
        The headline ranking; None when nothing can be held out.
    per_softness : pandas.DataFrame
        Each law fitted to each K alone.
    error_model : rheology.error_model.ErrorModel
        The error model of the fits.
    """

    comparison: pd.DataFrame
    fits: dict
    prediction: PredictionRanking | None
    per_softness: pd.DataFrame
    error_model: ErrorModel


@dataclass
class FigureOne:
    """The seed's figure 1 on the fitted rows and its reconciliation with the full Macaulay fit.

    Attributes
    ----------
    slope_fit : rheology.enhancement.SlopeFit or None
        Figure 1's fit.
    error : str
        Why there is no slope fit, when there is none.
    reconciliation : rheology.enhancement.Reconciliation or None
        The comparison of figure 1 with the full Macaulay fit (None without either).
    """

    slope_fit: SlopeFit | None
    error: str
    reconciliation: Reconciliation | None


@dataclass
class Banding:
    """The banding comparison (cohesive.verification.banding_study), or why it was not done.

    Attributes
    ----------
    study : BandingStudy or None
        The study; None when it was not done.
    note : str
        Why the comparison was not done, when it was not.
    confusion : pandas.DataFrame or None
        The first source's confusion matrix on the non-calibration rows.
    agreement : float or None
        Its agreement, when some row is decided.
    """

    study: BandingStudy | None = None
    note: str = ""
    confusion: pd.DataFrame | None = None
    agreement: float | None = None


@dataclass
class VerifyReport:
    """What `verify` found, in its named parts; the read-only properties (left_out, banded, comparison, fits,
    prediction, claims, banding, length, ...) read them for report.md's sections.

    Attributes
    ----------
    rows : VerifyRows
        The table, validated and split.
    ranking : Ranking
        The laws fitted and ranked.
    decision : Decision
        :func:`cohesive.verification.decide.decide_claims`'s analyses, bootstrap, robustness and claims.
    figure_one : FigureOne
        The seed's figure 1 and its reconciliation.
    banding_comparison : Banding
        The banding comparison, or why it was not done.
    folder : pathlib.Path
        The output folder.
    seconds : dict
        Stage -> its wall time (s), and the total.
    """

    rows: VerifyRows
    ranking: Ranking
    decision: Decision
    figure_one: FigureOne
    banding_comparison: Banding
    folder: Path
    seconds: dict = field(default_factory=dict)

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
    list of names runs those.

    Parameters
    ----------
    fits : dict
        Law name -> FitResult, or None (never chosen).
    ranking : sequence of str
        The laws, best first.
    banding_laws : sequence of str, optional
        ["all"], or the names of fitted laws (None: the best of `ranking` and DEFAULT_BANDING_LAWS).

    Returns
    -------
    list of str
        The chosen laws with a fit, without repeats.

    Raises
    ------
    ValueError
        If a name of `banding_laws` was not fitted (the message names the fitted ones).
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
    comparison takes every row of the table.

    Parameters
    ----------
    table : pandas.DataFrame
        The DEM table.
    out : str or pathlib.Path
        The output folder (created).
    source : str
        How messages and the report name the table.
    laws : sequence of str, optional
        The laws to compare (default: every law whose extra inputs the table has).
    folds : int, optional
        The number of cross-validation folds of whole series (None: leave one series out).
    seed : int
        The seed of the cross-validation, the prediction ranking, the bootstrap and the banding split.
    length : float, optional
        The continuum's regularisation length l (d), set instead of calibrated.
    homogeneous_only, steady_only : bool
        False keeps the banded / unsteady rows in the fit.
    progress : callable or bool
        ``progress(stage, done, total)`` for the stages cross-validation, prediction, bootstrap, robustness and
        continuum; anything not callable reports nothing (the command line draws bars from it).
    bootstrap : int
        The number of bootstrap resamples B.
    error_model : rheology.error_model.ErrorModel, optional
        The error model of the fits (default: mu_err plus a fitted relative floor).
    floors : tuple of float
        The fixed relative floors of the robustness variants.
    formats : sequence of str
        The figure formats written (png, pdf, svg).
    banded_table : pandas.DataFrame, optional
        Rows of the banded runs run further, replacing their rows in the banding comparison.
    height_table : pandas.DataFrame, optional
        The rows of the cell-height runs.
    banding_laws : sequence of str, optional
        The laws of the banding comparison (:func:`banding_sources`).

    Returns
    -------
    VerifyReport
        What the verification found; its files are written into `out`.

    Raises
    ------
    ValueError
        If the table is not valid, no row is left to fit, or a name of `banding_laws` was not fitted.
    """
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
         **{f"{k} low": iv[0] for k, iv in v.intervals.items()},
         **{f"{k} high": iv[1] for k, iv in v.intervals.items()},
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
        atomic_write_csv(out / "banding_height_outcome.csv", study.height_outcome())
    save_figure(plot_banding_study(study), out / "banding.png", formats)
    confusion = study.matrix(study.sources[0], "non-calibration")
    sc = scores(confusion)
    return Banding(study=study, confusion=confusion, agreement=sc["agreement"] if sc["decided"] else None)


__all__ = ["verify", "VerifyReport", "VerifyRows", "Ranking", "FigureOne", "Banding", "Claim", "Verdict",
           "render_report", "split_rows", "banding_sources"]
