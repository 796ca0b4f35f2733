"""The verification loop: DEM table -> six fitted laws -> continuum predictions -> Delta v against the DEM.

    report = verify(load_table("data/dem_campaign.parquet"), "out/verify")

Writes into the output folder: comparison.csv, fits.json, flow_curves.png, residuals.png, enhancement.png
(the seed's figure 1), banding.csv, banding.png (continuum against DEM Delta v), and report.md, which puts
them together with the claims of the seed's section 3 checked on the data.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from rheology.compare import compare  # noqa: E402
from rheology.enhancement import SlopeFit, fit_cohesion_slopes  # noqa: E402
from rheology.homogeneity import HOMOGENEOUS_DELTA_V  # noqa: E402
from rheology.plots import plot_enhancement, plot_flow_curves, plot_residuals  # noqa: E402
from rheology.provenance import (atomic_write_csv, atomic_write_figure, atomic_write_json,  # noqa: E402
                                 atomic_write_text, provenance)
from rheology.table import validate_table  # noqa: E402

from .banding import (LengthCalibration, agreement, banded_comparison, calibrate_length,  # noqa: E402
                      confusion_table, predict_banding, summary_numbers)
from .claims import Claim, evaluate_claims  # noqa: E402


@dataclass
class VerifyReport:
    comparison: pd.DataFrame
    fits: dict
    slope_fit: SlopeFit | None
    slope_error: str
    claims: list
    banding: pd.DataFrame | None
    confusion: pd.DataFrame | None
    agreement: float | None
    folder: Path
    left_out: pd.DataFrame  # rows without a steady window, not fitted
    banded: pd.DataFrame  # steady banded rows (Delta v > 0.15), left out of the fits
    length: LengthCalibration | None = None  # the continuum's regularisation length and its source


def plot_banding(predictions: pd.DataFrame, path) -> Path:
    """Continuum Delta v against the DEM's (its typical block value over time where measured, else the window
    value), one point per DEM run, marked by the DEM's class, with the 0.15 threshold on both axes."""
    p = predictions.dropna(subset=["delta_v_continuum"])
    dem = p["block_delta_v_dem"].where(p["block_delta_v_dem"].notna(), p["delta_v_dem"]) if len(p) else p["delta_v_dem"]
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    markers = {"homogeneous": "o", "banded": "s", "intermittent": "^", "unresolved": "x"}
    for label, marker in markers.items():
        mask = (p["class_dem"] == label).to_numpy()
        if mask.any():
            ax.scatter(dem[mask], p["delta_v_continuum"][mask], marker=marker, s=28, label=f"DEM {label} ({mask.sum()})")
    top = max(1.0, float(np.nanmax(np.r_[dem.to_numpy(float), p["delta_v_continuum"].to_numpy(float)])) if len(p) else 1.0)
    ax.plot([0, top], [0, top], "k:", lw=0.8)
    ax.axvline(HOMOGENEOUS_DELTA_V, color="r", lw=0.8)
    ax.axhline(HOMOGENEOUS_DELTA_V, color="r", lw=0.8)
    ax.set_xlabel(r"DEM $\Delta v$ (typical short block, noise-corrected)")
    ax.set_ylabel(r"continuum $\Delta v$")
    ax.set_title("Shear banding: continuum against DEM")
    ax.legend(fontsize=8, loc="upper left")
    return atomic_write_figure(path, fig, tight=True)


def split_rows(table: pd.DataFrame, *, homogeneous_only=True):
    """(fitted, banded, unsteady): the rows a local law is fitted to, and the two kinds left out of the fit.

    A row whose DEM run found no steady window (steady = False) measures nothing.  A banded row
    (Delta v > 0.15) is a steady flow, but not a local measurement of mu(I): the seed's laws are fitted to
    homogeneous flows (ESI section 1: "most results ... correspond to flow with Delta v <= 0.15"), so with
    `homogeneous_only` banded rows are left out of the fits; they still enter the banding comparison.
    """
    unsteady = table.iloc[:0]
    if "steady" in table.columns:
        steady = table["steady"].astype(str).str.lower().isin(("true", "1"))
        unsteady, table = table[~steady], table[steady].reset_index(drop=True)
    banded = table.iloc[:0]
    if homogeneous_only and "banding_class" in table.columns:
        is_banded = table["banding_class"] != "homogeneous"
        banded = table[is_banded].reset_index(drop=True)
        table = table[~is_banded].reset_index(drop=True)
    elif homogeneous_only and "delta_v" in table.columns:
        is_banded = table["delta_v"] > HOMOGENEOUS_DELTA_V
        banded = table[is_banded].reset_index(drop=True)
        table = table[~is_banded].reset_index(drop=True)
    return table, banded, unsteady


def verify(table: pd.DataFrame, out, *, source="table", laws=None, folds=5, seed=0, length=None,
           homogeneous_only=True, progress=True) -> VerifyReport:
    """Run the whole verification on `table` and write its outputs and report.md into `out`.

    `laws` restricts the comparison (default: all six; Macaulay's law is always fitted, for I_1).  The laws
    are fitted to the rows of :func:`split_rows`; the banding comparison takes every steady row."""
    table = validate_table(table, source=source)
    fitted, banded, left_out = split_rows(table, homogeneous_only=homogeneous_only)
    if fitted.empty:
        raise ValueError(f"{source}: no steady{' homogeneous' if homogeneous_only else ''} row to fit")
    steady_rows = pd.concat([fitted, banded], ignore_index=True)
    table = fitted
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fits = {}
    comparison = compare(table, laws, folds=folds, seed=seed, fits=fits)
    atomic_write_csv(out / "comparison.csv", comparison)
    atomic_write_json(out / "fits.json", {"table": source, "provenance": provenance(seed=seed),
                                          "fits": {k: v.to_dict() for k, v in fits.items()}})
    plot_flow_curves(table, fits, out / "flow_curves.png")
    plot_residuals(table, fits, out / "residuals.png")
    try:
        slope_fit, slope_error = fit_cohesion_slopes(table), ""
        plot_enhancement(table, slope_fit, out / "enhancement.png")
    except ValueError as exc:
        slope_fit, slope_error = None, str(exc)
    claims = evaluate_claims(comparison, table, fits)
    banding = confusion = share = calibration = None
    if "delta_v" in table.columns:
        best = fits[comparison["law"].iloc[0]]
        calibration = (calibrate_length(steady_rows, best) if length is None else
                       LengthCalibration(float(length), f"set: l = {length:g} d", pd.DataFrame()))
        banding = predict_banding(steady_rows, best, l=calibration.l)
        atomic_write_csv(out / "banding.csv", banding)
        plot_banding(banding, out / "banding.png")
        confusion = confusion_table(banding)
        decided = int(confusion.loc[["DEM homogeneous", "DEM banded"]].to_numpy().sum())
        share = agreement(banding) if decided else None
    report = VerifyReport(comparison, fits, slope_fit, slope_error, claims, banding, confusion, share, out,
                          left_out, banded, calibration)
    atomic_write_text(out / "report.md", render_report(report, source=source))
    return report


def _markdown(frame: pd.DataFrame, floatfmt=".4g") -> str:
    cols = list(frame.columns)
    lines = ["| " + " | ".join(map(str, cols)) + " |", "|" + "---|" * len(cols)]
    for row in frame.itertuples(index=False):
        lines.append("| " + " | ".join(format(v, floatfmt) if isinstance(v, float) else str(v) for v in row) + " |")
    return "\n".join(lines)


def _points(rows) -> str:
    return ", ".join(f"(I={row.I:.3g}, C={row.C:g}, K={row.K:g})" for row in rows.itertuples())


def render_banding(r: VerifyReport, best: str) -> str:
    """The banding section of the report: the continuum (best law) against the DEM's classes over time."""
    parts = ["## Banding: continuum prediction against the DEM\n"]
    if r.banding is None:
        parts.append("The table has no `delta_v` column (the DEM's homogeneity metric), so there is nothing to "
                     "compare the continuum predictions with.\n")
        return "\n".join(parts)
    n = summary_numbers(r.banding)
    parts.append(f"Best law ({best}) in the fluidity model, one Lees-Edwards period = the DEM cell's own mean "
                 f"height H; regularisation length {r.length.source}. The DEM side is each run's class over "
                 f"time (short blocks of its steady window, noise-corrected Delta v > {HOMOGENEOUS_DELTA_V} "
                 f"counts as banded); intermittent and unresolved runs are counted apart.\n")
    parts.append(_markdown(r.confusion.reset_index().rename(columns={"index": ""}), ".0f"))
    if r.agreement is not None:
        parts.append(f"\nThe continuum and the DEM agree on banding for {100 * r.agreement:.0f} % of the "
                     f"{n['decided']} decided points ({n['apart']} intermittent or unresolved apart).")
    parts.append(f"\nOf {n['predicted_banded']} bands the continuum predicts, {n['extrapolated']} lie on a weakening "
                 f"branch that no homogeneous row of their (C, K) series constrains (extrapolated). "
                 f"{n['homogeneous_weakening']} homogeneous DEM rows sit where the fitted law is shear-weakening.")
    comparison = banded_comparison(r.banding)
    if len(comparison):
        parts.append(f"\nBanded DEM runs: their mu against the equal-area stress mu* of the law (median relative "
                     f"difference {100 * n['mu_star_relative_error']:.0f} %), their typical block Delta v against "
                     f"the continuum's:\n")
        parts.append(_markdown(comparison))
    if n["failed"]:
        parts.append(f"\n{n['failed']} continuum solve(s) did not converge (see banding.csv).")
    parts.append("\n![banding](banding.png)\n")
    return "\n".join(parts)


def render_report(r: VerifyReport, *, source) -> str:
    best = r.comparison["law"].iloc[0]
    parts = [f"# Verification report\n\nTable: `{source}`. Generated by `cohesive verify`; "
             f"provenance in `fits.json`.\n",
             f"{r.fits[best].ndata} rows fitted (steady, homogeneous)"
             + (f"; {len(r.banded)} banded rows (Delta v > {HOMOGENEOUS_DELTA_V}) left out of the fits: "
                + _points(r.banded) if len(r.banded) else "")
             + (f"; {len(r.left_out)} left out because their run found no steady window: " + _points(r.left_out)
                if len(r.left_out) else "") + ".\n",
             "## Laws ranked by AIC\n", _markdown(r.comparison),
             f"\nRegimes split at I_1 = {r.comparison.attrs['I_1']:.4g} (Macaulay fit). Best law: **{best}**.\n",
             "![flow curves](flow_curves.png)\n\n![residuals](residuals.png)\n",
             "## The seed's figure 1: g = mu/mu_d against C, and a(I)\n"]
    if r.slope_fit is not None:
        s = r.slope_fit
        parts.append(f"At K = {s.K:g}: a(I) = b K^(1/2)/(I + I_1) with b = {s.b:.4g} +/- {s.b_err or float('nan'):.2g}, "
                     f"I_1 = {s.I_1:.4g} +/- {s.I_1_err or float('nan'):.2g}, R^2 = {s.r_squared:.4f}.\n\n"
                     "![figure 1](enhancement.png)\n")
    else:
        parts.append(f"Not drawn: {r.slope_error}\n")
    parts.append("## The seed's section-3 claims on these data\n")
    for claim in r.claims:
        parts.append(f"- **{'holds' if claim.holds else 'does NOT hold'}**: {claim.statement}. {claim.evidence}.")
    parts.append("")
    parts.append(render_banding(r, best))
    return "\n".join(parts) + "\n"


__all__ = ["verify", "VerifyReport", "Claim", "render_report", "plot_banding"]
