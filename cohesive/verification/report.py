"""The Markdown sections of the verification report that state the verdicts: the prediction ranking (the
headline), the softness exponent, the claims (quoted sentence, statistic with its interval, verdict) and
their sensitivity table, the in-sample ranking with its error model and robustness, each softness fitted
alone, the fit warnings, figure 1 and its reconciliation.  `cohesive.verification.verify.render_report` puts them
together."""
from __future__ import annotations

import numpy as np
import pandas as pd

from cohesive.markdown import markdown_table

from .claims import CAPTURE_TOLERANCE
from .robustness import FLOORS, floor_label


def _interval(fit, name, digits=3):
    if name not in fit.intervals:
        return ""
    low, high = fit.intervals[name]
    return f" [{low:.{digits}g}, {high:.{digits}g}]"


def ranking_section(r) -> str:
    c = r.comparison
    best_aicc = float(c["aicc"].min())
    table = pd.DataFrame({
        "law": c["law"], "k": c["nvarys"],
        "floor f [95 % bootstrap]": [f"{f:.3g}{_interval(r.fits[law], 'floor')}" for law, f in zip(c["law"], c["floor"])],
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
    b and I_1, the replica check behind the weights, and the curvature of g(C) per inertial number."""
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
    """The headline: the laws ranked by held-out prediction error, with intervals, and the verdict."""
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
                     + "; ".join(f"{row.law} without {row.failed_groups} ({row.scheme})" for row in failed.itertuples()))
    parts.append("\nIn-sample AICc, Akaike weights and each softness fitted alone are secondary tables below; "
                 "with residuals correlated along I within a series, an Akaike weight is not a probability.\n")
    return "\n".join(parts)


def softness_line(r) -> str:
    """The softness exponent beta with its interval, against 1/2 (Macaulay's W) and 1/3 (Hertz/DMT)."""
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
    """The claims, leading the report: verdict, statistic with its interval, and the sentence tested."""
    ctx = r.context
    parts = ["## The seed's section-3 claims\n",
             "Each claim quotes the sentence it tests and is decided by a statistic's 95 % interval under a rule "
             "fixed in advance (`cohesive/verification/claims.py`): **holds**, **fails**, **undecided** (the interval does not "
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
    """Secondary: each law fitted to each softness alone."""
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
    """Each claim in full, and the sensitivity table: every robustness variant's verdict."""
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


__all__ = ["figure1_text", "prediction_section", "softness_line", "claims_section", "per_softness_section", "claims_detail_section",
           "ranking_section", "warnings_section", "figure1_section", "markdown"]
