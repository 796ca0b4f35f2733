"""The Markdown sections of the verification report that state the verdicts: the ranking with its error
model and robustness, the fit warnings, figure 1 and its reconciliation, and the claims with their
bootstrap fractions and robustness.  `cohesive.verify.render_report` puts them together."""
from __future__ import annotations

import numpy as np
import pandas as pd

from .claims import CAPTURE_TOLERANCE, HOLDS
from .robustness import FLOORS, WIN_SHARE, floor_label


def markdown(frame: pd.DataFrame, floatfmt=".4g") -> str:
    cols = list(frame.columns)
    lines = ["| " + " | ".join(map(str, cols)) + " |", "|" + "---|" * len(cols)]
    for row in frame.itertuples(index=False):
        lines.append("| " + " | ".join(format(v, floatfmt) if isinstance(v, float) else str(v) for v in row) + " |")
    return "\n".join(lines)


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
        "## Laws ranked by AICc, with the fitted error floor\n",
        f"Error model: {r.error_model.describe(fitted=r.error_model.fitted)}, the floor fitted per law by maximum "
        "likelihood (k counts it). An error bar the DEM flags as not converged is a lower bound; the floor covers "
        "it. AIC = -2 ln L + 2k, AICc = AIC + 2k(k+1)/(n-k-1), Akaike weights from AICc. Cross-validation: "
        f"{c.attrs.get('folds', '')}, scored by held-out rmse and -2 ln L. Bootstrap: {r.bootstrap.describe()}; "
        "win share = how often the law has the lowest AICc.\n",
        markdown(table), f"\n{r.headline}.\n",
        "### The ranking under each robustness variant\n",
        markdown(r.robustness.ranking.rename(columns={"weight": "Akaike weight of best",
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


def figure1_section(r) -> str:
    parts = ["## The seed's figure 1: g = mu/mu_d against C, and a(I)\n"]
    s = r.slope_fit
    if s is None:
        parts.append(f"Not drawn: {r.slope_error}\n")
        return "\n".join(parts)
    iv = lambda name: (f" [95 % bootstrap: {s.intervals[name][0]:.3g}, {s.intervals[name][1]:.3g}]"  # noqa: E731
                       if name in s.intervals else "")
    parts.append(f"At K = {s.K:g}, mu_d(I) from the C = 0 rows, one weighted line g = 1 + a C per inertial number "
                 f"(weights from mu_err and the Macaulay fit's floor f = {s.floor:.3g}), and a(I) = b K^(1/2)/(I + I_1) "
                 f"fitted with the lines' errors: b = {s.b:.4g}{iv('b')}, I_1 = {s.I_1:.4g}{iv('I_1')} "
                 f"(reduced chi-square of the a(I) fit {s.redchi:.3g}, R^2 = {s.r_squared:.3f}).\n")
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


def claims_section(r) -> str:
    parts = ["## The seed's section-3 claims, tested\n",
             f"Each claim is a rule fixed in advance (`cohesive/claims.py`), applied to each of the {r.bootstrap.B} "
             f"bootstrap resamples of the runs; p is the share of the evaluable resamples where it holds: "
             f"**holds** if p >= {HOLDS}, **fails** if p <= {1 - HOLDS:.2f}, else undecided; a decision that any "
             f"robustness variant contradicts is reported undecided. A law captures a regime when its extra "
             f"relative scatter there beyond the stat errors, f_R, is <= {100 * CAPTURE_TOLERANCE:g} %; regimes "
             f"hold the cohesive rows below / above I_1. A p within 2 Monte Carlo standard errors of its threshold "
             f"decides nothing. For shear weakening each resample contributes P(slope < 0) from the slope's "
             f"standard error, since resampling 3 to 5 runs redraws the same points.\n"]
    table = pd.DataFrame({
        "claim": [v.name for v in r.claims], "decision": [v.decision for v in r.claims],
        "p": [np.nan if v.p is None else v.p for v in r.claims],
        "evaluable": [f"{v.evaluated}/{v.B}" for v in r.claims],
        "on the data": [_mark(v.on_data) for v in r.claims],
        "bootstrap alone": [v.bootstrap_decision for v in r.claims],
        "flipped by": [", ".join(v.flipped_by) or "-" for v in r.claims],
    })
    parts.append(markdown(table, ".3f"))
    parts.append("")
    for v in r.claims:
        parts.append(f"- {v.report_line()} (Seed: {v.seed}.)")
    parts.append("\n### The claims under each robustness variant\n")
    floors = [floor_label(f) for f in FLOORS]
    rows = []
    for v in r.claims:
        row = {"claim": v.name, "the data": _mark(v.on_data)}
        for label in floors:
            row[label] = _mark(v.robustness.get(label))
        loso = [x for k, x in v.robustness.items() if k.startswith("without ")]
        row["leave one series out (yes/no/n.a.)"] = (f"{sum(x is True for x in loso)}/{sum(x is False for x in loso)}/"
                                                     f"{sum(x is None for x in loso)}")
        rows.append(row)
    parts.append(markdown(pd.DataFrame(rows)))
    parts.append(f"\nThe headline names a best law only when it is best under the fitted floor, under every variant, "
                 f"and in >= {100 * WIN_SHARE:g} % of the resamples.\n")
    return "\n".join(parts)


__all__ = ["ranking_section", "warnings_section", "figure1_section", "claims_section", "markdown"]
