"""The verification report, every section and its figures: report.md of `cohesive verify`.

:func:`render_report` puts the report together from a VerifyReport: the prediction ranking (the headline),
the softness exponent, the claims (quoted sentence, statistic with its interval, verdict) and their
sensitivity table, the in-sample ranking with its error model and robustness, each softness fitted alone,
the fit warnings, figure 1 and its reconciliation, and the banding study of
:mod:`cohesive.verification.banding_study` (:func:`banding_section`, with the figure of
:func:`plot_banding_study`).  Every count of the banding figure and text is computed from the study's
prediction table (banding.csv).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from cohesive.markdown import markdown_table
from rheology.homogeneity import HOMOGENEOUS_DELTA_V

from .banding import DATA_SOURCE, DEM_CLASSES, INTERMITTENT_RULE, scores
from .banding_study import BandingStudy
from .claims import CAPTURE_TOLERANCE
from .robustness import FLOORS, floor_label

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

MARKERS = {"homogeneous": "o", "banded": "s", "intermittent": "^"}  # the DEM classes in the banding figure


def _interval(fit, name, digits=3):
    if name not in fit.intervals:
        return ""
    low, high = fit.intervals[name]
    return f" [{low:.{digits}g}, {high:.{digits}g}]"


def ranking_section(r) -> str:
    """The in-sample ranking by AICc with the fitted error floor, and the ranking under each robustness variant.

    Parameters
    ----------
    r : cohesive.verification.verify.VerifyReport
        What `verify` found.

    Returns
    -------
    str
        The section's Markdown.
    """
    c = r.comparison
    best_aicc = float(c["aicc"].min())
    table = pd.DataFrame({
        "law": c["law"], "k": c["nvarys"],
        "floor f [95 % bootstrap]": [f"{f:.3g}{_interval(r.fits[law], 'floor')}"
                                     for law, f in zip(c["law"], c["floor"])],
        "redchi": c["redchi"], "ln L": c["loglike"], "AICc": c["aicc"], "Delta AICc": c["aicc"] - best_aicc,
        "Akaike weight": c["akaike_weight"], "bootstrap win share": [r.win_shares.get(law, np.nan) for law in c["law"]],
        "CV rmse": c["cv_rmse"], "CV -2 ln L": c["cv_nll"], "warnings": c["warnings"],
    })
    parts = [
        "## In sample: the laws ranked by AICc, with the fitted error floor (secondary)\n",
        f"Error model: {r.error_model.describe(fitted=r.error_model.fitted)}, the floor fitted per law by maximum "
        "likelihood (k counts it). An error bar the DEM flags as not converged is a lower bound; the floor covers "
        "it. AIC = -2 ln L + 2k, AICc = AIC + 2k(k+1)/(n-k-1), Akaike weights from AICc. Cross-validation: "
        f"{c.attrs.get('folds', '')}, scored by held-out rmse and -2 ln L. Bootstrap: {r.bootstrap.describe()}; "
        "win share = how often the law has the lowest AICc.\n",
        markdown_table(table), f"\n{r.aicc_headline}.\n",
        "### The ranking under each robustness variant\n",
        markdown_table(r.robustness.ranking.rename(columns={"weight": "Akaike weight of best",
                                                        "delta_aicc": "AICc gap to second"})),
    ]
    if r.robustness.errors:
        parts.append("\nVariants not done: " + "; ".join(f"{k}: {v}" for k, v in r.robustness.errors.items()))
    parts.append("")
    return "\n".join(parts)


def warnings_section(r) -> str:
    """The warnings of each fit (a parameter that did not move from its start, or ended on a bound).

    Parameters
    ----------
    r : cohesive.verification.verify.VerifyReport
        What `verify` found.

    Returns
    -------
    str
        The section's Markdown.
    """
    lines = ["## Fit warnings\n"]
    any_warning = False
    for law, fit in r.fits.items():
        if fit.warnings:
            any_warning = True
            lines.append(f"- **{law}**: " + " ".join(w.removeprefix("WARNING: ") + "." for w in fit.warnings))
    if not any_warning:
        lines.append("None: every parameter moved from its start, none ended on a bound.")
    lines.append("\nThe full lmfit-style report of each fit (statistics, parameters with bootstrap intervals, "
                 "correlations) is in `fit_reports.txt`.\n")
    return "\n".join(lines)


def figure1_text(s, iv=lambda name: "") -> str:
    """Figure 1's numbers, as both reports (`cohesive dataset`, `cohesive verify`) give them: the method,
    b and I_1, the replica check behind the weights, and the curvature of g(C) per inertial number.

    Parameters
    ----------
    s : rheology.enhancement.SlopeFit
        Figure 1's fit.
    iv : callable
        ``iv(name)`` -> the text written after the value of b or I_1 (e.g. its bootstrap interval; default
        nothing).

    Returns
    -------
    str
        A Markdown paragraph, with a table of the curvature of g(C) where it is measured.
    """
    replicas = "" if s.replicas is None else f" ({s.replicas.describe()})"
    head = (f"At K = {s.K:g}, mu_d(I) from the C = 0 rows, one line g = 1 + a C per inertial number weighted by the "
            f"block errors alone (times {s.error_scale:.3g}{replicas}; no law-misfit floor), and a(I) = b K^(1/2)/"
            f"(I + I_1) fitted with the lines' errors: b = {s.b:.4g} +- {_err(s.b_err)}{iv('b')}, I_1 = {s.I_1:.4g} +- "
            f"{_err(s.I_1_err)}{iv('I_1')} (reduced chi-square of the a(I) fit {s.redchi:.3g}, R^2 = "
            f"{s.r_squared:.3f}).")
    curved = s.slopes.dropna(subset=["n_C"])
    if len(curved):
        head += (" g(C) at fixed I is not a line where its reduced chi-square is far above 1; g - 1 = A C^n per "
                 "inertial number gives the curvature (n = 1: a line):\n\n" + markdown_table(
                     s.slopes[["I", "a", "a_err", "n", "line_redchi", "n_C", "n_C_err"]].rename(
                         columns={"n": "cohesive rows", "line_redchi": "line reduced chi2", "n_C": "n",
                                  "n_C_err": "n err"})))
    return head + "\n"


def _err(value) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{value:.2g}"


def figure1_section(r) -> str:
    """The seed's figure 1: its numbers, its reconciliation with the full Macaulay fit, and the figure.

    The numbers carry their bootstrap intervals; without a slope fit the section says why it is not drawn.

    Parameters
    ----------
    r : cohesive.verification.verify.VerifyReport
        What `verify` found.

    Returns
    -------
    str
        The section's Markdown.
    """
    parts = ["## The seed's figure 1: g = mu/mu_d against C, and a(I)\n"]
    s = r.slope_fit
    if s is None:
        parts.append(f"Not drawn: {r.slope_error}\n")
        return "\n".join(parts)
    iv = lambda name: (f" [95 % bootstrap: {s.intervals[name][0]:.3g}, {s.intervals[name][1]:.3g}]"  # noqa: E731
                       if name in s.intervals else "")
    parts.append(figure1_text(s, iv))
    rec = r.reconciliation
    if rec is not None:
        m = r.fits["macaulay"]
        parts.append(f"The full Macaulay fit (all rows, all softnesses): b = {m.params['b']:.4g}{_interval(m, 'b')}, "
                     f"I_1 = {m.params['I_1']:.4g}{_interval(m, 'I_1')}. Figure 1 and the full fit "
                     f"**{'agree' if rec.agree else 'disagree'}**: {rec.reason}. (Macaulay's law on figure 1's rows: "
                     f"b = {rec.same_rows['b']:.3g}, I_1 = {rec.same_rows['I_1']:.3g}; with figure 1's mu_d held: "
                     f"b = {rec.same_base['b']:.3g}, I_1 = {rec.same_base['I_1']:.3g}.) The regimes of the claims are "
                     f"split at the full fit's I_1, that of each resample in the bootstrap.\n")
    parts.append("![figure 1](enhancement.png)\n")
    parts.append("*(a) g = mu/mu_d(I) against C, one colour per inertial number, with the weighted lines "
                 "g = 1 + a C; (b) their slopes a(I) with errors and the fit a = b K^(1/2)/(I + I_1).*\n")
    return "\n".join(parts)


def _mark(value) -> str:
    return "n/a" if value is None else ("yes" if value else "no")


def _pct(value, low, high) -> str:
    return f"{value:.3g} [{low:.3g}, {high:.3g}]"


def prediction_section(r) -> str:
    """The headline: the laws ranked by held-out prediction error, with intervals, and the verdict.

    Parameters
    ----------
    r : cohesive.verification.verify.VerifyReport
        What `verify` found.

    Returns
    -------
    str
        The section's Markdown; a sentence saying why there is no ranking when nothing can be held out.
    """
    p = r.prediction
    if p is None:
        return ("## Laws ranked by prediction (the headline)\n\nNot done: the rows have one softness, one inertial "
                "number and one series, so nothing can be held out; the in-sample ranking below stands alone.\n")
    parts = ["## Laws ranked by prediction (the headline)\n",
             f"**{p.verdict[0].upper() + p.verdict[1:]}.**\n",
             "Each law is fitted without one group of rows and predicts them (rheology.holdout): leave one softness "
             "out (fit two K, predict the third), leave one inertial number out, leave one (C, K) series out. The "
             "error is the rms of (mu_pred - mu)/mu in % and the rms of (mu_pred - mu)/mu_err in units of the stat "
             f"error, on the rows every law predicted; 95 % intervals from {p.B} bootstrap resamples of whole (C, K) "
             "series, the same for every law, so that the difference to the best has its own (paired) interval. "
             "The score is the mean of the three splits' errors in %.\n"]
    overall = pd.DataFrame({
        "law": p.overall["law"],
        "held-out error % [95 %]": [_pct(*v) for v in p.overall[["error_pct", "error_pct_low", "error_pct_high"]]
                                    .itertuples(index=False)],
        "minus the best, points [95 %]": [_pct(*v) for v in p.overall[["minus_best", "minus_best_low",
                                                                        "minus_best_high"]].itertuples(index=False)],
    })
    for scheme in p.scores["scheme"].unique():
        at = p.scores[p.scores["scheme"] == scheme].set_index("law").loc[p.overall["law"]]
        overall[f"{scheme} out: % [95 %]"] = [_pct(a, b, c) for a, b, c in
                                              zip(at["error_pct"], at["error_pct_low"], at["error_pct_high"])]
        overall[f"{scheme} out: stat units"] = [_pct(a, b, c) for a, b, c in
                                                zip(at["error_stat"], at["error_stat_low"], at["error_stat_high"])]
    parts.append(markdown_table(overall))
    failed = p.scores[p.scores["failed_groups"] != ""]
    if len(failed):
        parts.append("\nFits that failed on a training set (their rows are left out for every law): "
                     + "; ".join(f"{row.law} without {row.failed_groups} ({row.scheme})"
                                 for row in failed.itertuples()))
    parts.append("\nIn-sample AICc, Akaike weights and each softness fitted alone are secondary tables below; "
                 "with residuals correlated along I within a series, an Akaike weight is not a probability.\n")
    return "\n".join(parts)


def softness_line(r) -> str:
    """The softness exponent beta with its interval, against 1/2 (Macaulay's W) and 1/3 (Hertz/DMT).

    Parameters
    ----------
    r : cohesive.verification.verify.VerifyReport
        What `verify` found.

    Returns
    -------
    str
        One Markdown line ("not measured" where the cohesive rows have one softness).
    """
    a = r.analysis
    if a is None or a.softness is None:
        return "**Softness exponent beta**: not measured (the cohesive rows have one softness).\n"
    lo, hi = a.softness.intervals.get("beta", (float("nan"), float("nan")))
    where = lambda x: "inside" if lo <= x <= hi else "outside"  # noqa: E731
    err = a.softness.stderr.get("beta")
    return (f"**Softness exponent beta** (g - 1 ~ C K^beta, Macaulay's law with K^(1/2) -> K^beta, weighted by the "
            f"stat errors): beta = {a.beta:.3g} [95 % bootstrap {lo:.3g}, {hi:.3g}]"
            + ("" if err is None else f" (fit stderr {err:.2g})")
            + f"; 1/2 (W = C K^(1/2)/I) is {where(0.5)} the interval, 1/3 (Hertz/DMT, the seed's eq. 2) is "
              f"{where(1 / 3)}.\n")


def claims_section(r) -> str:
    """The claims, leading the report: verdict, statistic with its interval, and the sentence tested.

    Parameters
    ----------
    r : cohesive.verification.verify.VerifyReport
        What `verify` found.

    Returns
    -------
    str
        The section's Markdown: the rules, the regime split and a table of the claims.
    """
    ctx = r.context
    parts = ["## The seed's section-3 claims\n",
             "Each claim quotes the sentence it tests and is decided by a statistic's 95 % interval under a rule "
             "fixed in advance (`cohesive/verification/claims.py`): **holds**, **fails**, **undecided** "
             "(the interval does not "
             "decide), or **fragile** (a holds or fails that some robustness variant changes; the variants are in "
             "the sensitivity table below). Regime claims are judged at the main softness alone and across "
             f"softness separately; a law captures a regime when f_R, its extra relative scatter there beyond the "
             f"stat errors, is <= {100 * CAPTURE_TOLERANCE:g} % at the top of its interval, misses it when > "
             f"{100 * CAPTURE_TOLERANCE:g} % at the bottom."]
    if ctx is not None and np.isfinite(ctx.I_1):
        parts.append(f"Regimes split at the Macaulay fit's I_1 = {ctx.I_1:.3g} (95 % interval {ctx.split[0]:.3g} to "
                     f"{ctx.split[1]:.3g}); each resample splits at its own I_1, so {ctx.switching} cohesive rows "
                     "change regime between resamples and that uncertainty is in the intervals.")
    parts.append("")
    table = pd.DataFrame({
        "claim": [v.name for v in r.claims], "verdict": [v.verdict for v in r.claims],
        "statistic [95 %]": [v.statistic_text() for v in r.claims],
        "why": [v.reason + (f" (fragile: {', '.join(v.fragile_by)})" if v.fragile_by else "") for v in r.claims],
        "the seed (quoted)": [f"{v.where}: \"{v.quote}\"" for v in r.claims],
    })
    parts.append(markdown_table(table))
    parts.append("")
    return "\n".join(parts)


def per_softness_section(r) -> str:
    """Secondary: each law fitted to each softness alone.

    Parameters
    ----------
    r : cohesive.verification.verify.VerifyReport
        What `verify` found.

    Returns
    -------
    str
        The section's Markdown ("" when there is no per-softness table).
    """
    f = r.per_softness
    if f is None or f.empty:
        return ""
    table = f.pivot(index="law", columns="K", values="rms_pct")
    table.columns = [f"K = {k:g}: rms %" for k in table.columns]
    floors = f.pivot(index="law", columns="K", values="floor")
    for k in floors.columns:
        table[f"K = {k:g}: floor"] = floors[k]
    parts = ["### Each softness fitted alone (in sample)\n",
             "A law that fits each K alone but predicts a left-out K badly describes the softnesses one by one, "
             "not how friction depends on softness.\n", markdown_table(table.reset_index())]
    notes = f[f["note"] != ""]
    if len(notes):
        parts.append("\n" + "; ".join(f"{row.law} at K = {row.K:g}: {row.note}" for row in notes.itertuples()))
    parts.append("")
    return "\n".join(parts)


def claims_detail_section(r) -> str:
    """Each claim in full, and the sensitivity table: every robustness variant's verdict.

    Parameters
    ----------
    r : cohesive.verification.verify.VerifyReport
        What `verify` found.

    Returns
    -------
    str
        The section's Markdown.
    """
    parts = ["## The claims in detail, and their sensitivity\n"]
    for v in r.claims:
        parts.append(f"- **{v.name}** ({v.where}: \"{v.quote}\") {v.report_line()} ({v.evaluated} of {v.B} "
                     f"resamples evaluated it.)")
    parts.append("\n### Sensitivity: each claim's verdict under each robustness variant\n")
    parts.append("Each variant recomputes the statistic; its verdict is the rule applied to the data's interval "
                 "shifted by the variant's change (or to its own interval, for a statistic with its own error). "
                 "Fixed floors: the laws' error floor held at 0, 2, 5 %; leave one series out: the fixed-K and "
                 "published-a claims are not recomputed (n/a).\n")
    floors = [floor_label(f) for f in FLOORS]
    rows = []
    for v in r.claims:
        row = {"claim": v.name, "verdict": v.verdict, "before sensitivity": v.decided}
        for label in floors:
            row[label] = v.sensitivity.get(label, "n/a")
        loso = [x for k, x in v.sensitivity.items() if k.startswith("without ")]
        row["leave one series out: holds/fails/undecided/n.a."] = "/".join(
            str(sum(x == name for x in loso)) for name in ("holds", "fails", "undecided", "n/a"))
        rows.append(row)
    parts.append(markdown_table(pd.DataFrame(rows)))
    parts.append("")
    return "\n".join(parts)


# --------------------------------------------------------------------------------------------------
# The figure
# --------------------------------------------------------------------------------------------------
def _draw_matrices(ax, study):
    """One small confusion matrix per source, stacked (the non-calibration rows), as a table of counts."""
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
        for j, (name, s) in enumerate(g.groupby("source")):  # noqa: B007
            ax.plot(s["H"], s["delta_v"], ls="-" if name == DATA_SOURCE else ":", color=f"C{k}", lw=0.8,
                    alpha=1.0 if name == DATA_SOURCE else 0.5)
        L_c = g.loc[g["source"] == DATA_SOURCE, "L_c"].dropna()
        if len(L_c):  # the DEM flow curve's critical period at the point
            ax.axvline(float(L_c.median()), color=f"C{k}", ls="-.", lw=0.6)
    ax.axhline(HOMOGENEOUS_DELTA_V, color="0.3", ls="--", lw=0.8)
    lines = []
    for o in study.height_outcome().itertuples():
        verdict = "one l explains all" if o.consistent else "no l explains all"
        if o.banded_without_weakening:
            lines.append(f"{o.source}: DEM bands where it does not weaken: {verdict}")
        else:
            lines.append(f"{o.source}: l >= {o.l_min:.2g} and l < {o.l_max:.2g} d: {verdict}")
    ax.text(0.02, 0.98, "bounds on l from the runs:\n" + "\n".join(lines), transform=ax.transAxes, va="top",
            fontsize=5, bbox=dict(facecolor="white", alpha=0.8, lw=0.3))
    ax.set_xscale("log")
    ax.set_xlabel("cell height H / d")
    ax.set_ylabel(r"$\Delta v$")
    ax.set_title("Cell-height test (solid: DEM flow curve; dotted: laws; dash-dot: its L_c)", fontsize=8)
    ax.legend(fontsize=5, loc="center right")


def plot_banding_study(study: BandingStudy) -> "Figure":
    """Four panels: the confusion matrices on the non-calibration rows, the (I, C) banding map at K = 1e-3
    (DEM classes as markers, each source's continuum boundary L_c(I, C) = H as a line), band widths DEM
    against the continuum and the lever rule, and the cell-height test (or the spec, while its runs are
    absent).

    Parameters
    ----------
    study : BandingStudy
        The banding study.

    Returns
    -------
    matplotlib.figure.Figure
        A new figure of 2 x 2 panels; saving it is the caller's.
    """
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
    """The Markdown of the banding section (module docstring).

    Parameters
    ----------
    study : BandingStudy or None
        The banding study; None where it was not done.
    note : str
        Why the study was not done, shown when `study` is None.

    Returns
    -------
    str
        The section's Markdown.
    """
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
        f"{INTERMITTENT_RULE[1:]}. {study.solves} continuum solves ({study.solve_cpu_s:.0f} s of CPU; "
        f"the whole study {study.seconds:.0f} s).\n")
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
                            "intermittent (apart)": s["intermittent"], "no prediction": s["no_prediction"],
                            "agreement %": 100 * s["agreement"], "'no band anywhere' %": 100 * s["no_band_agreement"],
                            "balanced accuracy": s["balanced_accuracy"]})
    parts.append("\n**Confusion, per source.** Test half: the rows of the test half's banded runs (bands found "
                 "or missed); non-calibration: every row not of a calibration run (the test half and every "
                 "homogeneous and intermittent row: false bands too). Beside each source's agreement (agree / "
                 "decided), the agreement of predicting no band anywhere on the same rows, and the balanced "
                 "accuracy (the mean of the share of DEM bands found and the share of homogeneous rows predicted "
                 "homogeneous; 0.5 for 'no band anywhere', NaN where a class has no row). Full matrices (DEM "
                 "class x continuum class) are in banding_confusion.csv.\n")
    parts.append(markdown_table(pd.DataFrame(summary), ".3g"))
    for source in (study.sources[0], DATA_SOURCE) if len(study.sources) > 1 else (DATA_SOURCE,):
        m = study.matrix(source, "non-calibration")
        parts.append(f"\n{source}, non-calibration rows:\n")
        parts.append(markdown_table(m.reset_index().rename(columns={"index": ""}), ".0f"))
        where = study.disagreements(source, "non-calibration")
        if where:
            parts.append(f"\nWhere they disagree: {where}.")
        parts.append(f"\n{study.best_length(source)['sentence']}.")
    missing = p[p["class_continuum"] == "no prediction"]
    if len(missing):
        kinds = missing.assign(kind=missing["reason"].map(_reason_kind))
        grouped = kinds.groupby(["source", "kind"]).agg(rows=("reason", "size"), example=("reason", "first"))
        parts.append("\n**No prediction**, by kind of reason (every row's own in banding.csv, column reason): a law "
                     "outside its domain at the row, or left by the continuum's band (the flowing plateau where "
                     "the law is not defined), a DEM series too short for a flow curve, or a solve that did not "
                     "converge:\n")
        parts.append(markdown_table(grouped.reset_index().assign(example=lambda f: f["example"].str.slice(0, 150)),
                                    ".0f"))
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
        outcome = study.height_outcome()
        parts.append("\n**Outcome of the height test.** L_c is proportional to l, so each decided run bounds l "
                     "whatever l the study used: a banded run at H needs L_c < H, a homogeneous run at a weakening "
                     "point L_c >= H (intermittent runs apart); the cell height explains the DEM only where one l "
                     "meets every bound (banding_height_outcome.csv):\n")
        parts.extend(f"- {sentence}" for sentence in outcome["outcome"])
    parts.append("\n![banding](banding.png)\n")
    parts.append(f"*Top left: confusion counts on the non-calibration rows per source. "
                 f"Top right: DEM classes in (I, C) at "
                 f"K = 1e-3 (markers, counts in the legend) and each source's continuum boundary, where L_c = H "
                 f"(median H = {study.map_H:.0f} d, l = {study.length.l:.3g} d): the continuum bands to the side "
                 f"where -I mu' is larger. Bottom left: band widths. Bottom right: the cell-height test.*\n")
    return "\n".join(parts)


# --------------------------------------------------------------------------------------------------
# The whole report
# --------------------------------------------------------------------------------------------------
def _points(rows) -> str:
    return ", ".join(f"(I={row.I:.3g}, C={row.C:g}, K={row.K:g})" for row in rows.itertuples())


def render_report(r, *, source) -> str:
    """report.md of a VerifyReport `r` of the table `source`: every section in order, with its figures.

    Parameters
    ----------
    r : cohesive.verification.verify.VerifyReport
        What `verify` found.
    source : str
        How the report names the table.

    Returns
    -------
    str
        The Markdown of report.md.
    """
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


__all__ = ["render_report", "figure1_text", "prediction_section", "softness_line", "claims_section",
           "per_softness_section", "claims_detail_section", "ranking_section", "warnings_section", "figure1_section",
           "banding_section", "plot_banding_study"]
