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
(cohesive.verification.banding_report), and report.md, which leads with the prediction ranking, the
softness exponent beta and the claims.
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from rheology.bootstrap import BootstrapRuns
from rheology.compare import compare
from rheology.enhancement import Reconciliation, SlopeFit, reconcile
from rheology.error_model import DEFAULT_ERROR_MODEL, ErrorModel
from rheology.holdout import PredictionRanking, fits_per_softness, rank_by_prediction
from rheology.laws import LAWS
from rheology.plots import plot_enhancement, plot_flow_curves, plot_residuals
from rheology.provenance import atomic_write_csv, atomic_write_json, atomic_write_text, provenance, save_figure
from rheology.selection import UNSTEADY, UNSTEADY_MU, select_rows
from rheology.table import validate_table

from .analysis import Analysis
from .banding import LengthCalibration, scores
from .banding_study import BandingStudy, banding_section, banding_study, plot_banding_study
from .claims import Claim, Context, Verdict
from .decide import decide_claims
from .robustness import FLOORS, Robustness
from .report import (claims_detail_section, claims_section, figure1_section, per_softness_section,
                             prediction_section, ranking_section, softness_line, warnings_section)

logger = logging.getLogger(__name__)

DEFAULT_BOOTSTRAP = 200


@dataclass
class VerifyReport:
    comparison: pd.DataFrame
    fits: dict
    slope_fit: SlopeFit | None
    slope_error: str
    claims: list  # Verdicts
    banding: pd.DataFrame | None
    confusion: pd.DataFrame | None
    agreement: float | None
    folder: Path
    left_out: pd.DataFrame  # rows without a steady window, not fitted
    banded: pd.DataFrame  # steady banded rows (not homogeneous), left out of the fits
    analysis: Analysis | None = None  # of the fitted rows
    bootstrap: BootstrapRuns | None = None
    robustness: Robustness | None = None
    reconciliation: Reconciliation | None = None
    win_shares: dict = field(default_factory=dict)
    best: str | None = None  # the best law, only when the ranking is decided
    headline: str = ""
    error_model: ErrorModel = DEFAULT_ERROR_MODEL
    seconds: dict = field(default_factory=dict)  # wall time of each stage
    length: LengthCalibration | None = None  # the continuum's regularisation length and its source
    banding_note: str = ""  # why the banding comparison was not done, when it was not
    prediction: PredictionRanking | None = None  # the headline ranking, by held-out prediction
    per_softness: pd.DataFrame | None = None  # each law fitted to each K alone
    context: Context | None = None  # the regime split
    aicc_headline: str = ""  # the in-sample ranking's sentence (AICc, robustness variants, win shares)
    banding_study: BandingStudy | None = None  # the whole banding comparison (cohesive.verification.banding_report)


def split_rows(table: pd.DataFrame, *, homogeneous_only=True):
    """(fitted, banded, unsteady): the rows a local law is fitted to, and the two kinds left out of the fit
    (:func:`rheology.selection.select_rows`).  Banded rows still enter the banding comparison."""
    kept, dropped = select_rows(table, steady=True, homogeneous=homogeneous_only)
    is_unsteady = dropped["reason"].isin((UNSTEADY, UNSTEADY_MU)).to_numpy()
    unsteady = dropped[is_unsteady].drop(columns="reason").reset_index(drop=True)
    banded = dropped[~is_unsteady].drop(columns="reason").reset_index(drop=True)
    return kept, banded, unsteady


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
    table = validate_table(table, source=source)
    model = DEFAULT_ERROR_MODEL if error_model is None else error_model
    kept, dropped = select_rows(table, steady=steady_only, homogeneous=homogeneous_only)
    is_unsteady = dropped["reason"].isin((UNSTEADY, UNSTEADY_MU)).to_numpy()
    left_out = dropped[is_unsteady].reset_index(drop=True)
    banded = dropped[~is_unsteady].reset_index(drop=True)
    if kept.empty:
        raise ValueError(f"{source}: no steady{' homogeneous' if homogeneous_only else ''} row to fit")
    steady_rows = pd.concat([kept, banded.drop(columns="reason")], ignore_index=True)
    fitted = kept
    laws = _laws_for(fitted, laws)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)

    details = {}
    comparison = compare(fitted, laws, folds=folds, seed=seed, error_model=model, details=details,
                         progress=_stage(progress, "cross-validation"))
    fits, cv = details["fits"], details["cross_validation"]
    clock["ranking"] = time.perf_counter()
    loso = folds is None and cv is not None
    starts = {law: fit.starting_point() for law, fit in fits.items()}
    try:
        prediction = rank_by_prediction(fitted, laws, error_model=model, initial=starts, seed=seed,
                                        fold_fits={"series": cv.fits} if loso else None,
                                        progress=_stage(progress, "prediction"))
    except ValueError as exc:  # one softness, one I and one series: nothing to hold out
        prediction = None
        logger.warning("verify: no ranking by prediction: %s", exc)
    per_softness = fits_per_softness(fitted, laws, error_model=model, initial=starts)
    clock["prediction"] = time.perf_counter()
    decision = decide_claims(fitted, laws, error_model=model, B=bootstrap, seed=seed, floors=floors, fits=fits,
                             cv_fits=cv.fits if loso else None, progress=progress if callable(progress) else None)
    data, runs, robust, verdicts = decision.data, decision.runs, decision.robustness, decision.verdicts
    shares, head = decision.win_shares, decision.headline
    fits = {law: fit for law, fit in data.fits.items() if fit is not None}  # Macaulay's included
    slope_fit = data.slope_fit
    clock["verdicts"] = time.perf_counter()
    reconciliation = None
    if slope_fit is not None and fits.get("macaulay") is not None:
        reconciliation = reconcile(slope_fit, fits["macaulay"], fitted, error_model=model)

    comparison = comparison.assign(win_share=[shares.get(law, np.nan) for law in comparison["law"]])
    if prediction is not None:
        atomic_write_csv(out / "prediction.csv", prediction.scores)
    atomic_write_csv(out / "comparison.csv", comparison)
    atomic_write_csv(out / "per_softness.csv", per_softness)
    atomic_write_csv(out / "ranking_robustness.csv", robust.ranking)
    atomic_write_csv(out / "claims.csv", pd.DataFrame([
        {"claim": v.name, "verdict": v.verdict, "before sensitivity": v.decided, "statistic": v.statistic_text(),
         **{f"{k}": x for k, x in v.estimates.items()},
         **{f"{k} low": iv[0] for k, iv in v.intervals.items()}, **{f"{k} high": iv[1] for k, iv in v.intervals.items()},
         "reason": v.reason, "evaluated": v.evaluated, "B": v.B, "fragile by": "; ".join(v.fragile_by),
         "where": v.where, "quote": v.quote, "statement": v.statement,
         **{f"variant: {k}": x for k, x in v.sensitivity.items()}} for v in verdicts]))
    atomic_write_json(out / "fits.json", {"table": source, "provenance": provenance(seed=seed),
                                          "error_model": model.label(), "bootstrap": runs.describe(),
                                          "fits": {k: v.to_dict() for k, v in fits.items()}})
    atomic_write_text(out / "fit_reports.txt", "\n\n".join(fit.report() for fit in fits.values()) + "\n")
    save_figure(plot_flow_curves(fitted, fits, left_out=dropped.drop(columns="reason")), out / "flow_curves.png",
                formats)
    save_figure(plot_residuals(fitted, fits), out / "residuals.png", formats)
    slope_error = data.errors.get("figure 1", "")
    if slope_fit is not None:
        save_figure(plot_enhancement(fitted, slope_fit), out / "enhancement.png", formats)
    banding = confusion = share = calibration = study = None
    banding_note = ""
    has_class = "banding_class" in table.columns or "delta_v" in table.columns
    if has_class and not ("H" in table and np.isfinite(table["H"].to_numpy(float)).any()):
        banding_note = ("The table has no cell height `H` for every row (the continuum's period), so the banding "
                        "comparison is not done; re-analyse the campaign (`cohesive reanalyse`) to add it.")
        logger.warning("verify: %s", banding_note.replace("`", ""))
    elif has_class:
        chosen = banding_sources(fits, prediction.ranking() if prediction is not None else list(comparison["law"]),
                                 banding_laws)
        study = banding_study(table, {law: fits[law] for law in chosen},
                              banded_table=banded_table, height_table=height_table, length=length, seed=seed,
                              progress=_stage(progress, "continuum"))
        calibration, banding = study.length, study.predictions
        atomic_write_csv(out / "banding.csv", banding)
        atomic_write_csv(out / "banding_widths.csv", study.widths)
        atomic_write_csv(out / "banding_confusion.csv", pd.concat(
            [study.matrix(name, half).reset_index().rename(columns={"index": "DEM"}).assign(source=name, rows=half)
             for name in study.sources for half in ("test", "non-calibration")], ignore_index=True))
        if study.height is not None:
            atomic_write_csv(out / "banding_height.csv", study.height)
        save_figure(plot_banding_study(study), out / "banding.png", formats)
        confusion = study.matrix(study.sources[0], "non-calibration")
        sc = scores(confusion)
        share = sc["agreement"] if sc["decided"] else None
    clock["end"] = time.perf_counter()
    seconds = {"ranking": clock["ranking"] - clock["start"], "prediction": clock["prediction"] - clock["ranking"],
               "verdicts": clock["verdicts"] - clock["prediction"],
               "figures and banding": clock["end"] - clock["verdicts"], "total": clock["end"] - clock["start"]}
    report = VerifyReport(comparison, fits, slope_fit, slope_error, verdicts, banding, confusion, share, out,
                          left_out, banded, data, runs, robust, reconciliation, shares,
                          None if prediction is None else prediction.best,
                          head if prediction is None else prediction.verdict, model, seconds,
                          calibration, banding_note, prediction, per_softness, decision.context, head, study)
    atomic_write_text(out / "report.md", render_report(report, source=source))
    return report


def _points(rows) -> str:
    return ", ".join(f"(I={row.I:.3g}, C={row.C:g}, K={row.K:g})" for row in rows.itertuples())


def render_report(r: VerifyReport, *, source) -> str:
    best = r.prediction.ranking()[0] if r.prediction is not None else (r.best or r.comparison["law"].iloc[0])
    n_fitted = r.fits[r.comparison["law"].iloc[0]].ndata
    parts = [f"# Verification report\n\nTable: `{source}`. Generated by `cohesive verify` in "
             f"{r.seconds.get('total', float('nan')):.0f} s ("
             + ", ".join(f"{k} {v:.0f} s" for k, v in r.seconds.items() if k != "total")
             + "); provenance in `fits.json`.\n",
             prediction_section(r), softness_line(r), claims_section(r),
             f"{n_fitted} rows fitted (steady, homogeneous)"
             + (f"; {len(r.banded)} banded rows left out of the fits: " + _points(r.banded) if len(r.banded) else "")
             + (f"; {len(r.left_out)} left out because their run found no steady window: " + _points(r.left_out)
                if len(r.left_out) else "") + ".\n",
             ranking_section(r), per_softness_section(r),
             "![flow curves](flow_curves.png)\n",
             "*Each law fitted to the steady homogeneous rows (filled symbols, one colour per C), drawn at every C "
             "over the whole range of I; the banded and unsteady rows left out of the fits are the open faint "
             "symbols.*\n",
             "![residuals](residuals.png)\n",
             "*Weighted residuals (mu_law - mu)/sigma with the fit's own sigma (the DEM error bar and the fitted "
             "floor), coloured by C; the grey band is |z| < 2.*\n",
             warnings_section(r), figure1_section(r), claims_detail_section(r)]
    parts.append(banding_section(r.banding_study, r.banding_note))
    return "\n".join(parts) + "\n"


__all__ = ["verify", "VerifyReport", "Claim", "Verdict", "render_report", "split_rows"]
