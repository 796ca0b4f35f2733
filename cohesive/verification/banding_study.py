"""The banding section of `cohesive verify`: the continuum's banding prediction tested against the DEM.

:func:`banding_study` runs the comparison of :mod:`cohesive.verification.banding` on a table and the fitted laws (the
held-out l, the confusion matrices of every law and of the DEM's own flow curve, band widths against the
lever rule) and the cell-height test of :mod:`cohesive.verification.height_test`; :func:`plot_banding_study` draws its
figure and :func:`banding_section` writes its part of report.md.  Every count in the figure and the text
is computed from the study's prediction table (banding.csv).
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np
import pandas as pd

from rheology.homogeneity import HOMOGENEOUS_DELTA_V

from .banding import (DATA_SOURCE, DEM_CLASSES, INTERMITTENT_RULE, LengthCalibration, SolveCache, band_widths,
                      calibrate_length, combine_tables, comparison_rows, confusion_matrix, data_source,
                      dem_flow_curves, law_source, predict, scores, split_banded)
from .height_test import critical_periods, height_test, spec_points
from cohesive.markdown import markdown_table

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

logger = logging.getLogger(__name__)

MARKERS = {"homogeneous": "o", "banded": "s", "intermittent": "^"}
HEIGHT_POINTS = ((0.1, 10.0, 1e-3), (0.02, 5.0, 1e-3))  # the two points of issue 19's height test


@dataclass
class BandingStudy:
    """Everything the banding section shows (module docstring)."""

    rows: pd.DataFrame  # the DEM rows compared
    dropped: pd.DataFrame  # the others, with their reason
    mu_rule: str  # which column says mu is measured
    sources: list  # names: each law, then DATA_SOURCE
    length: LengthCalibration
    calibration_runs: list
    test_runs: list
    predictions: pd.DataFrame  # cohesive.verification.banding.predict, with a column `half` (calibration / test / other)
    widths: pd.DataFrame
    critical: pd.DataFrame  # L_c at the height points, per source
    height: pd.DataFrame | None  # the height test, None when the height runs are absent
    height_note: str
    height_spec: pd.DataFrame
    tables: list  # sentences: which tables entered
    solves: int = 0
    seconds: float = 0.0
    map_H: float = math.nan
    notes: list = field(default_factory=list)
    flow_sources: dict = field(default_factory=dict, repr=False)  # name -> cohesive.verification.banding.FlowSource
    solve_cpu_s: float = 0.0  # CPU time of the continuum solves

    def matrix(self, source: str, half: str = "test") -> pd.DataFrame:
        """The confusion matrix of one source over `half`: "test" (the rows of the test half's banded runs),
        "non-calibration" (every row not of a calibration run: the test half and all unbanded rows) or "all"."""
        p = self.predictions[self.predictions["source"] == source]
        return confusion_matrix(p[_half_mask(p, half)])


def _half_mask(p, half):
    if half == "all":
        return np.ones(len(p), dtype=bool)
    if half == "non-calibration":
        return (p["half"] != "calibration").to_numpy()
    if half == "test":
        return (p["half"] == "test").to_numpy()
    if half == "calibration":
        return (p["half"] == "calibration").to_numpy()
    raise ValueError(f"half = {half!r} is not allowed; allowed: test, non-calibration, all")


def banding_study(table: pd.DataFrame, fits: dict, *, banded_table: pd.DataFrame | None = None,
                  height_table: pd.DataFrame | None = None, height_spec: pd.DataFrame | None = None,
                  length: float | None = None, target: str = "delta_v", seed: int = 0,
                  progress: Callable | None = None) -> BandingStudy:
    """The banding comparison of `table` (with `banded_table`'s runs replacing their rows, when given) for
    every fit in `fits` and the DEM's own flow curve, with l calibrated on half of the banded runs (or set
    to `length`), and the height test on `height_table` (when given).

    The split of the banded runs is seeded by `seed`; each prediction's `half` is "calibration" (a row of a
    calibration run), "test" (a row of a test run) or "other" (every other row: homogeneous and
    intermittent runs); "non-calibration" is test and other together.
    """
    started = time.perf_counter()
    tables = ["the main table"]
    if banded_table is not None:
        tables.append(f"{len(banded_table)} rows of the banded runs to strain 40 (data/dem-banded), replacing the "
                      "main table's rows of the same runs")
    combined = combine_tables(table, banded_table)
    rows, dropped, rule = comparison_rows(combined)
    if rows.empty:
        raise ValueError("no DEM row has a measured mu and banding class to compare with the continuum")
    curves = dem_flow_curves(rows)
    sources = [law_source(fit) for fit in fits.values() if fit is not None] + [data_source(curves)]
    data = sources[-1]
    cache = SolveCache()
    notes = []
    try:
        calibration_runs, test_runs = split_banded(rows, seed)
    except ValueError as exc:
        calibration_runs, test_runs = [], sorted(set(rows.loc[rows["class_dem"] == "banded", "run_id"]))
        notes.append(f"No held-out calibration: {exc}.")
    if length is not None:
        calibration = LengthCalibration(float(length), f"set: l = {length:g} d (not calibrated)", target)
    elif calibration_runs:
        cal_rows = rows[rows["run_id"].isin(calibration_runs) & (rows["class_dem"] == "banded")]
        calibration = calibrate_length(cal_rows, data, target=target, cache=cache)
    else:
        from continuum.steady import DEFAULT_LENGTH

        calibration = LengthCalibration(DEFAULT_LENGTH, f"assumed: l = {DEFAULT_LENGTH:g} d (too few banded "
                                        "runs to calibrate)", target)
    calibration = LengthCalibration(calibration.l, calibration.source, calibration.target, tuple(calibration_runs),
                                    tuple(test_runs), calibration.objective, calibration.at_bound)
    predictions = predict(rows, sources, calibration.l, cache, progress)
    predictions["half"] = np.where(predictions["run_id"].isin(calibration_runs), "calibration",
                                   np.where(predictions["run_id"].isin(test_runs), "test", "other"))
    widths = band_widths(predictions)
    points = _height_rows(rows)
    critical = critical_periods(sources, points, calibration.l) if len(points) else pd.DataFrame()
    spec = height_spec if height_spec is not None else spec_points()
    if height_table is None or height_table.empty:
        height, height_note = None, "height runs not yet available"
    else:
        height, height_note = height_test(height_table, sources, calibration.l, cache), ""
    H = float(np.median(rows["H"]))
    study = BandingStudy(rows, dropped, rule, [s.name for s in sources], calibration, calibration_runs, test_runs,
                        predictions, widths, critical, height, height_note, spec, tables, cache.solves,
                         time.perf_counter() - started, H, notes, {s.name: s for s in sources})
    study.solve_cpu_s = cache.cpu_s
    return study


def _height_rows(rows):
    """One compared row per height point (the first run of its series at its imposed I), where present."""
    picked = []
    for I, C, K in HEIGHT_POINTS:
        level = rows["I_imposed"] if "I_imposed" in rows else rows["I"].round(3)
        mask = (np.isclose(level, I, rtol=0.05) & np.array([np.isclose(s[0], C, rtol=1e-3) and
                                                            np.isclose(s[1], K, rtol=1e-3) for s in rows["series"]]))
        if mask.any():
            picked.append(rows[mask].sort_values("run_id").iloc[0])
    return pd.DataFrame(picked)


# --------------------------------------------------------------------------------------------------
# The figure
# --------------------------------------------------------------------------------------------------
def _draw_matrices(ax, study):
    """One small confusion matrix per source, side by side (test half), as a table of counts."""
    ax.set_axis_off()
    sources = study.sources
    cell_text, row_labels = [], []
    for source in sources:
        m = study.matrix(source, "non-calibration")
        s = scores(m)
        for dem in DEM_CLASSES:
            row_labels.append(f"{source}: DEM {dem}" if dem == "homogeneous" else f"    DEM {dem}")
            cell_text.append([str(int(v)) for v in m.loc[f"DEM {dem}"]])
        row_labels[-3] += f"  (agree {s['agree']}/{s['decided']})"
    table = ax.table(cellText=cell_text, rowLabels=row_labels, colLabels=["cont. banded", "cont. homog.", "none"],
                     cellLoc="center", bbox=[0.42, 0.0, 0.58, 0.93])
    table.auto_set_font_size(False)
    table.set_fontsize(6)
    ax.set_title(f"Confusion on the non-calibration rows (l = {study.length.l:.3g} d)", fontsize=8, pad=2)


def _draw_map(ax, study, K=1e-3):
    """DEM classes as markers in (I, C) at one K; each source's continuum boundary (L_c = H) as a line."""
    rows = study.rows[np.isclose([s[1] for s in study.rows["series"]], K, rtol=1e-3)]
    for colour, (label, marker) in enumerate(MARKERS.items()):
        r = rows[rows["class_dem"] == label]
        if len(r):
            ax.scatter(r["I"], r["C"], marker=marker, s=22, color=f"C{colour}", zorder=3,
                       label=f"DEM {label} ({len(r)})")
    I_grid = np.geomspace(max(rows["I"].min() * 0.7, 1e-4), rows["I"].max() * 1.3, 60) if len(rows) else None
    Cs = sorted({s[0] for s in rows["series"]})
    threshold = (2.0 * math.pi * study.length.l / study.map_H) ** 2
    styles = ["-", "--", "-.", ":", (0, (3, 1, 1, 1)), (0, (5, 2)), (0, (1, 1)), (0, (4, 1, 1, 1, 1, 1))]
    if I_grid is not None and len(Cs) >= 2:
        from continuum.stability import instability_drive

        C_grid = np.array(Cs)
        for j, name in enumerate(study.sources):
            drive = np.full((C_grid.size, I_grid.size), np.nan)
            source = _source_by_name(study, name)
            for i, C in enumerate(C_grid):
                sample = rows[[s[0] == C for s in rows["series"]]].iloc[0]
                try:
                    flow = source.flow(sample)
                    drive[i] = instability_drive(flow, I_grid)
                except ValueError:
                    continue
            if np.isfinite(drive).sum() < 4 or not (np.nanmax(drive) > threshold):
                continue
            colour = "k" if name == DATA_SOURCE else f"C{3 + j % 6}"
            ax.contour(I_grid, C_grid, np.nan_to_num(drive, nan=-1.0), levels=[threshold], colors=[colour],
                       linestyles=[styles[j % len(styles)]], linewidths=1.0)
            ax.plot([], [], color=colour, ls=styles[j % len(styles)], lw=1.0, label=f"{name}: L_c = H")
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel("I")
    ax.set_ylabel("C")
    ax.set_title(f"Banding map at K = {K:g} (H = {study.map_H:.0f} d)", fontsize=8)
    ax.legend(fontsize=5, loc="upper right", ncol=1)


def _source_by_name(study, name):
    return study.flow_sources[name]


def _draw_widths(ax, study):
    """The banded DEM rows: band width / H of the continuum (each source) and the lever rule against the DEM's."""
    w = study.widths
    for j, name in enumerate(study.sources):
        s = w[w["source"] == name]
        marker = "D" if name == DATA_SOURCE else "o"
        colour = "k" if name == DATA_SOURCE else f"C{3 + j % 6}"
        ok = s["width_continuum"].notna()
        if ok.any():
            ax.scatter(s.loc[ok, "width_dem"], s.loc[ok, "width_continuum"], s=14, marker=marker, color=colour,
                       label=f"{name}", zorder=3)
        if name == DATA_SOURCE:
            ax.scatter(s["width_dem"], s["lever_fraction"], s=18, marker="x", color="0.4", zorder=2,
                       label="lever rule f (DEM flow curve)")
    ax.plot([0, 1], [0, 1], ":", color="0.5", lw=0.8)
    measured = w["width_dem"].to_numpy(float)
    measured = measured[np.isfinite(measured)]
    ax.set_xlim(0, max(0.4, float(measured.max()) * 1.2) if measured.size else 1.0)
    ax.set_ylim(-0.02, 1.0)
    ax.set_xlabel("DEM band width / H")
    ax.set_ylabel("continuum band width / H")
    ax.set_title(f"Band widths ({w['run_id'].nunique()} banded DEM runs)", fontsize=8)
    ax.legend(fontsize=5)


def _draw_height(ax, study):
    if study.height is None:
        ax.set_axis_off()
        listed = "\n".join(f"I = {p.I:g}, C = {p.C:g}, K = {p.K:g}, N = {int(p.N)}"
                           for p in study.height_spec.itertuples()) or "(no spec found)"
        ax.text(0.5, 0.5, f"Cell-height test:\n{study.height_note}\n\nspec points:\n{listed}", ha="center",
                va="center", fontsize=6, transform=ax.transAxes)
        return
    h = study.height
    for k, ((I, C), g) in enumerate(h.groupby(["I_point", "C_point"])):
        dem = g.drop_duplicates("run_id")
        ax.scatter(dem["H"], dem["delta_v_dem"], marker="s", color=f"C{k}", zorder=3,
                   label=f"DEM I = {I:g}, C = {C:g}")
        for j, (name, s) in enumerate(g.groupby("source")):
            ax.plot(s["H"], s["delta_v"], ls="-" if name == DATA_SOURCE else ":", color=f"C{k}", lw=0.8,
                    alpha=1.0 if name == DATA_SOURCE else 0.5)
    ax.axhline(HOMOGENEOUS_DELTA_V, color="0.3", ls="--", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel("cell height H / d")
    ax.set_ylabel(r"$\Delta v$")
    ax.set_title("Cell-height test (solid: DEM flow curve; dotted: laws)", fontsize=8)
    ax.legend(fontsize=5)


def plot_banding_study(study: BandingStudy) -> "Figure":
    """Four panels: the test half's confusion matrices, the (I, C) banding map at K = 1e-3 (DEM classes as
    markers, each source's continuum boundary L_c(I, C) = H as a line), band widths DEM against the
    continuum and the lever rule, and the cell-height test (or the spec, while its runs are absent)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 8.5), layout="constrained")
    _draw_matrices(axes[0, 0], study)
    _draw_map(axes[0, 1], study)
    _draw_widths(axes[1, 0], study)
    _draw_height(axes[1, 1], study)
    return fig


# --------------------------------------------------------------------------------------------------
# The report section
# --------------------------------------------------------------------------------------------------
def _runs(ids):
    return ", ".join(ids) if ids else "none"


def _reason_kind(reason: str) -> str:
    """The kind of a no-prediction reason, without its numbers."""
    for text, kind in (("the continuum left the law's domain", "the continuum's band leaves the law's domain"),
                       ("outside its domain at the row", "the law is undefined at the row"),
                       ("did not converge", "the solve did not converge"),
                       ("no DEM flow curve", "no DEM flow curve (one I in the series)")):
        if text in reason:
            return kind
    return reason.split(":")[0]


def banding_section(study: BandingStudy | None, note: str = "") -> str:
    """The Markdown of the banding section (module docstring)."""
    parts = ["## Banding: continuum prediction against the DEM\n"]
    if study is None:
        parts.append((note or "The table has no banding class or Delta v to compare the continuum with.") + "\n")
        return "\n".join(parts)
    r, p = study.rows, study.predictions
    counts = r["class_dem"].value_counts()
    parts.append(
        f"Rows compared: every DEM row whose mu and banding class are measured ({len(r)} rows: "
        + ", ".join(f"{int(counts.get(c, 0))} {c}" for c in DEM_CLASSES)
        + f"; mu measured by {study.mu_rule}; tables: {'; '.join(study.tables)}). "
        f"{len(study.dropped)} rows left out: "
        + (", ".join(f"{n} {why}" for why, n in study.dropped["reason"].value_counts().items()) or "none") + ".\n")
    parts.append(
        f"Each row is predicted by the fluidity model in a Lees-Edwards cell of the row's own height H, from "
        f"each fitted law and from the **{DATA_SOURCE}** (mu(I) of the row's (C, K) series, monotone PCHIP in "
        f"ln I through the series' rows, flat outside them: no law), so that law error and continuum error are "
        f"told apart. A row is predicted banded when the continuum's steady Delta v > {HOMOGENEOUS_DELTA_V}; "
        f"linearly stable flow (H <= L_c) is homogeneous without a solve. {INTERMITTENT_RULE[0].upper()}"
        f"{INTERMITTENT_RULE[1:]}. {study.solves} continuum solves ({study.solve_cpu_s:.0f} s of CPU; the whole study {study.seconds:.0f} s).\n")
    parts.append(
        f"**Regularisation length, held out.** The {len(study.calibration_runs) + len(study.test_runs)} banded "
        f"runs were split by run (numpy default_rng seed) into a calibration half "
        f"({_runs(study.calibration_runs)}) and a test half ({_runs(study.test_runs)}). "
        f"{study.length.source}.\n")
    if len(study.length.objective):
        parts.append(markdown_table(study.length.objective.rename(columns={
            "l": "l (d)", "objective": "sum of squared mismatches", "continuum_banded": "calibration rows banded"})))
    for note in study.notes:
        parts.append(f"\n{note}")
    summary = []
    for source in study.sources:
        for half in ("test", "non-calibration"):
            s = scores(study.matrix(source, half))
            summary.append({"source": source, "rows": half, "decided": s["decided"], "agree": s["agree"],
                            "DEM bands found": f"{s['found_bands']} of {s['dem_bands']}",
                            "false bands": s["false_bands"], "missed bands": s["missed_bands"],
                            "intermittent (apart)": s["intermittent"], "no prediction": s["no_prediction"]})
    parts.append("\n**Confusion, per source.** Test half: the rows of the test half's banded runs (bands found "
                 "or missed); non-calibration: every row not of a calibration run (the test half and every "
                 "homogeneous and intermittent row: false bands too). Full matrices (DEM class x continuum "
                 "class) are in banding_confusion.csv.\n")
    parts.append(markdown_table(pd.DataFrame(summary), ".3g"))
    for source in (study.sources[0], DATA_SOURCE) if len(study.sources) > 1 else (DATA_SOURCE,):
        m = study.matrix(source, "non-calibration")
        parts.append(f"\n{source}, non-calibration rows:\n")
        parts.append(markdown_table(m.reset_index().rename(columns={"index": ""}), ".0f"))
    missing = p[p["class_continuum"] == "no prediction"]
    if len(missing):
        kinds = missing.assign(kind=missing["reason"].map(_reason_kind))
        grouped = kinds.groupby(["source", "kind"]).agg(rows=("reason", "size"), example=("reason", "first"))
        parts.append("\n**No prediction**, by kind of reason (every row's own in banding.csv, column reason): a law "
                     "outside its domain at the row, or left by the continuum's band (the flowing plateau where "
                     "the law is not defined), a DEM series too short for a flow curve, or a solve that did not "
                     "converge:\n")
        parts.append(markdown_table(grouped.reset_index().assign(example=lambda f: f["example"].str.slice(0, 150)), ".0f"))
    notes = p[(p["note"] != "") & (p["class_continuum"] != "no prediction")].groupby("source").size()
    if len(notes):
        parts.append("\nRows predicted outside a fit's data range (FitResult.domain_problems): "
                     + ", ".join(f"{name} {n}" for name, n in notes.items()) + " (see banding.csv, column note).")
    w = study.widths[study.widths["source"] == DATA_SOURCE]
    if len(w):
        parts.append(f"\n**Band widths** of the banded DEM runs (fractions of H): the DEM's FWHM band width, the "
                     f"lever rule's flowing fraction f = (I - I_lo)/(I_hi - I_lo) of the {DATA_SOURCE}'s "
                     f"equal-area plateaus, and the continuum's band width, with the DEM's banded fraction (the "
                     f"share of its short blocks that band: a time fraction, not a width); every source's are in "
                     f"banding_widths.csv.\n")
        shown = w[["run_id", "I", "C", "K", "H", "width_dem", "width_err_dem", "lever_fraction", "width_continuum",
                   "banded_fraction_dem", "delta_v_dem", "delta_v_continuum", "class_continuum"]]
        parts.append(markdown_table(shown, ".3g"))
        med = {}
        for source in study.sources:
            s = study.widths[(study.widths["source"] == source) & (study.widths["width_continuum"] > 0)]
            med[source] = (float(np.median(s["width_continuum"] / s["width_dem"])) if len(s) else math.nan, len(s))
        parts.append("\nMedian continuum/DEM band-width ratio over the rows the continuum bands: "
                     + ", ".join(f"{k} {v[0]:.3g} ({v[1]} rows)" for k, v in med.items()) + ".")
    parts.append("\n**The cell height.** L_c = 2 pi l / (-I dmu/dI)^(1/2) at the fitted l:\n")
    if len(study.critical):
        c = study.critical.assign(L_c=lambda f: f["L_c"].map(lambda v: "" if not np.isfinite(v) else f"{v:.3g}"),
                                  reason=lambda f: f["reason"].str.slice(0, 90))
        parts.append(markdown_table(c, ".3g"))
    if study.height is None:
        spec = study.height_spec
        listed = "; ".join(f"I = {q.I:g}, C = {q.C:g}, K = {q.K:g}, N = {int(q.N)}" for q in spec.itertuples())
        parts.append(f"\nCell-height test: **{study.height_note}** (data/dem-height/table.parquet is absent). The "
                     f"spec's points: {listed or 'none found'}.")
    else:
        h = study.height
        parts.append("\nCell-height test: the DEM's class and Delta v at each H beside the continuum's at the same "
                     "H:\n")
        parts.append(markdown_table(h.assign(reason=h["reason"].str.slice(0, 80)), ".3g"))
    parts.append("\n![banding](banding.png)\n")
    parts.append(f"*Top left: confusion counts on the non-calibration rows per source. Top right: DEM classes in (I, C) at "
                 f"K = 1e-3 (markers, counts in the legend) and each source's continuum boundary, where L_c = H "
                 f"(median H = {study.map_H:.0f} d, l = {study.length.l:.3g} d): the continuum bands to the side "
                 f"where -I mu' is larger. Bottom left: band widths. Bottom right: the cell-height test.*\n")
    return "\n".join(parts)
