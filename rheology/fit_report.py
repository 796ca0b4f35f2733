"""The text report of a fit, in the manner of lmfit's `fit_report`, and the warnings it carries.

A warning is one line starting "WARNING:" for: a parameter at or within 0.1 % of a bound (relative to
the parameter's size, max(abs(value), abs(start), abs(bound)): a small I_1 far from its lower bound 1e-5 is not
flagged, Gu's mu_s = 4e-5 on its bound 0 is), a parameter the fitted model does not depend on (stepping
it changes no residual: e.g. the cohesive parameters on a table with C = 0 only), a free parameter
without a standard error or with one larger than its value, a floor on its upper bound, a floor on its
lower bound (the statistical errors explain the scatter: the floor's Gauss-Newton error is then
meaningless and is not shown), a floor whose error exceeds itself, the law's singularities inside or
near the data (:func:`rheology.fit_domain.singularity_notes`), and a minimiser that did not converge.

A parameter that merely ends where it started is not a warning: the starts are often the defaults fitted
to the same table (rheology/fitted_defaults.json), or the end of an earlier solve of the multi-start
(``result.starts``), and the data do constrain such a parameter when its standard error is small.
"""
from __future__ import annotations

import math

BOUND_TOLERANCE = 1e-3  # share of a parameter's size that counts as "on a bound"
FLOOR_TOLERANCE = 1e-6  # share of the floor's upper bound (100 %) that counts as "on its lower bound"


def _on_bound(value, start, low, high) -> str | None:
    """'lower' or 'upper' when value is within BOUND_TOLERANCE x max(abs(value), abs(start), abs(bound)) of that
    bound, else None (so a = 0.06 far from its bound 0 when it started at 1.47 is not flagged, and
    mu_s = 4e-5 with bound 0 and start 0.27 is)."""
    start = abs(start or 0.0)
    if math.isfinite(low) and value - low <= BOUND_TOLERANCE * max(abs(value), start, abs(low), 1e-300):
        return "lower"
    if math.isfinite(high) and high - value <= BOUND_TOLERANCE * max(abs(value), start, abs(high), 1e-300):
        return "upper"
    return None


def fit_warnings(result) -> list[str]:
    """The WARNING lines of a FitResult (see the module docstring)."""
    out = []
    if not result.success:
        out.append(f"WARNING: the minimiser did not converge: {result.message}")
    free = [p for p in result.params if p not in result.fixed]
    for p in free:
        value = result.params[p]
        low, high = result.bounds.get(p, (-math.inf, math.inf))
        start = result.start.get(p)
        side = _on_bound(value, start, low, high)
        if side:
            bound = low if side == "lower" else high
            out.append(f"WARNING: {p} = {value:.4g} is on its {side} bound {bound:g}: the data do not determine "
                       f"it within the bounds (fix it, or widen the bounds)")
        if p in getattr(result, "insensitive", ()):
            out.append(f"WARNING: {p} = {value:.4g}: the fitted model does not depend on it (stepping it changes "
                       f"no residual), the data do not constrain it")
        err = result.stderr.get(p)
        if err is None:
            out.append(f"WARNING: {p} has no standard error (singular covariance: a parameter the data do not "
                       f"determine, or one on a bound)")
        elif err > abs(value):
            out.append(f"WARNING: {p} = {value:.4g} +/- {err:.3g}: the standard error exceeds |value|")
    if result.floor_fitted:
        low, high = result.bounds.get("floor", (0.0, math.inf))
        side = floor_on_bound(result)
        err = result.floor_stderr
        if side == "upper":
            out.append(f"WARNING: the error floor = {result.floor:.4g} is on its upper bound {high:g}")
        elif side == "lower":
            out.append(f"WARNING: the error floor = {result.floor:.3g} is on its lower bound {low:g}: the statistical "
                       f"errors explain the scatter, and its standard error"
                       + (f" ({err:.3g})" if err is not None else "") + " is meaningless at the bound")
        elif err is not None and err > abs(result.floor):
            out.append(f"WARNING: the error floor = {result.floor:.4g} +/- {err:.3g}: the standard error exceeds "
                       f"the floor (not determined by the data)")
    return out


def floor_on_bound(result) -> str | None:
    """'lower' or 'upper' when the fitted floor is on that bound (within FLOOR_TOLERANCE of the upper
    bound's size), else None."""
    if not result.floor_fitted:
        return None
    low, high = result.bounds.get("floor", (0.0, math.inf))
    scale = high if math.isfinite(high) else 1.0
    if result.floor - low <= FLOOR_TOLERANCE * scale:
        return "lower"
    return "upper" if _on_bound(result.floor, None, low, high) == "upper" else None


def _interval(result, name) -> str:
    if name not in result.intervals:
        return ""
    low, high = result.intervals[name]
    return f" [{100 * result.interval_level:g} % bootstrap: {low:.4g}, {high:.4g}]"


def _plus_minus(value, err) -> str:
    if err is None:
        return f"{value:.6g} +/- (not estimated)"
    share = f" ({100 * abs(err / value):.2f}%)" if value else ""
    return f"{value:.6g} +/- {err:.3g}{share}"


def fit_report(result, *, min_correl=0.1) -> str:
    """lmfit-like text: statistics, error floor, parameters (stderr, bootstrap interval, start, bounds),
    correlations with abs(r) > min_correl, warnings."""
    law = result._law()
    n_law = result.n_law_varys
    lines = ["[[Fit Statistics]]",
             f"    law                = {result.law}: {law.equation}  ({law.citation})",
             f"    error model        = {result.model.describe(result.floor, fitted=result.floor_fitted)}"
             + ("" if result.weighted else "  (the table has no mu_err)"),
             f"    # data points      = {result.ndata}",
             f"    # variables        = {result.nvarys} ({n_law} of the law"
             + (" + the floor)" if result.floor_fitted else ")"),
             f"    chi-square         = {result.chisqr:.6g}",
             f"    reduced chi-square = {result.redchi:.6g}",
             f"    log-likelihood     = {result.loglike:.6g}",
             f"    AIC / AICc / BIC   = {result.aic:.6g} / {result.aicc:.6g} / {result.bic:.6g}"]
    if result.bootstrap:
        b = result.bootstrap
        lines.append(f"    bootstrap          = {b.get('B')} resamples of {b.get('unit', 'run')}s, "
                     f"{b.get('failed', 0)} failed refits")
    if result.error_model != "none":
        symbol = "f" if result.error_model == "relative" else "s"
        lines.append("[[Error floor]]")
        if result.floor_fitted and floor_on_bound(result) == "lower":
            lines.append(f"    {symbol} = {result.floor:.3g} (maximum likelihood, on its lower bound: the statistical "
                         f"errors explain the scatter){_interval(result, 'floor')}")
        elif result.floor_fitted:
            lines.append(f"    {symbol} = {_plus_minus(result.floor, result.floor_stderr)}{_interval(result, 'floor')}"
                         "  (maximum likelihood; the Gauss-Newton stderr is approximate)")
        else:
            lines.append(f"    {symbol} = {result.floor:.6g} (fixed)")
    lines.append("[[Variables]]")
    width = max(len(p) for p in result.params)
    for p, value in result.params.items():
        if p in result.fixed:
            lines.append(f"    {p + ':':<{width + 1}} {value:.6g} (fixed)")
            continue
        low, high = result.bounds.get(p, (-math.inf, math.inf))
        lines.append(f"    {p + ':':<{width + 1}} {_plus_minus(value, result.stderr.get(p))}{_interval(result, p)}"
                     f" (init = {result.start.get(p, float('nan')):.4g}, bounds [{low:g}, {high:g}])")
    pairs = {}
    order = [*result.params, "floor"]
    for p, row in result.correl.items():
        for q, r in row.items():
            key = tuple(sorted((p, q), key=lambda name: order.index(name) if name in order else len(order)))
            if abs(r) > min_correl:
                pairs[key] = r
    if pairs:
        lines.append(f"[[Correlations]] (unreported correlations are < {min_correl:.3f})")
        for (p, q), r in sorted(pairs.items(), key=lambda kv: -abs(kv[1])):
            lines.append(f"    C({p}, {q}) = {r:+.4f}")
    if len(result.starts) > 1:
        lines.append("[[Multi-start]] (the fit is the free-floor solve of largest ln L)")
        for run in result.starts:
            mark = "  <- the fit" if run["floor_free"] and run["loglike"] == result.loglike else ""
            lines.append(f"    {run['from']:<40} floor {run['floor']:<10.4g} ln L = {run['loglike']:.6g}{mark}")
    notes = [n for n in result.domain_notes if not n.startswith("WARNING")]
    if notes:
        lines.append("[[Domain]]")
        lines.extend(f"    {n}" for n in notes)
    if result.data_range:
        ranges = ", ".join(f"{k} {lo:.3g}-{hi:.3g}" for k, (lo, hi) in result.data_range.items())
        lines.append("[[Data range]] " + ranges)
    if result.warnings:
        lines.append("[[Warnings]]")
        lines.extend(f"    {w}" for w in result.warnings)
    return "\n".join(lines)


__all__ = ["fit_report", "fit_warnings", "floor_on_bound"]
