"""Fitting a friction law of :data:`rheology.laws.LAWS` to a table of steady flows, with lmfit.

The residual of row i is (mu_law,i - mu_i)/sigma_i with sigma_i from an :class:`~rheology.error_model.ErrorModel`
(default: the table's mu_err plus a relative floor f mu_law fitted by maximum likelihood).  When the floor
is fitted, or when sigma depends on the law (a relative floor), the residual vector lmfit minimises is
augmented with sqrt(ln sigma_i^2 + c), c > -min ln sigma_i^2, so that its sum of squares is -2 ln L up to a
constant: one bounded least-squares fit (lmfit's 'least_squares', scipy's trust-region reflective method,
which handles parameters on a bound far better than MINPACK) gives the joint ML estimate of the law's
parameters and the floor.  The covariance is lmfit's inverse of J^T J with scale_covar=False (the misfit is
in sigma already, so scaling by redchi would count it twice); for the floor this Gauss-Newton covariance is
approximate, and the bootstrap (:mod:`rheology.bootstrap`) gives the intervals to trust.

The joint likelihood of a law and its floor has local optima where the floor absorbs the law's misfit
(a 20 % floor with ln L 1,100 below the optimum on a synthetic table of Macaulay's law without floor,
issue 18, docs/equations.rst S1b).  So :func:`fit_law` is a multi-start: one solve from the start with
the floor free, one with the floor held at each of :data:`DEFAULT_FLOORS` (0 first), one freeing the
floor from the best of those, and the free-floor solve of largest ln L is the fit.  Every refit (the
bootstrap, the cross-validation, the verification's variants) goes through :func:`fit_law` and so
through the same multi-start; a refit warm-started from the full fit holds the floor at 0 only
(:data:`WARM_FLOORS`), from its start and from the law's guess, which is what escapes a trapped start.
``FitResult.starts`` lists the solves and the report prints them.

The statistics (chisqr = sum r^2/sigma^2, ln L, AIC, AICc, BIC) come from one code path,
:func:`rheology.error_model.information_criteria`.  lmfit's nan_policy is 'raise'.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import lmfit
import numpy as np
import pandas as pd

from .error_model import (
    DEFAULT_ERROR_MODEL,
    FLOOR_MAX,
    FLOOR_START,
    ErrorModel,
    information_criteria,
    neg2_log_likelihood,
    variance_floor,
)
from .fit_result import FLOOR, FitResult, get_law
from .law_registry import Law
from .laws import LAWS
from .table import law_inputs, validate_table

logger = logging.getLogger(__name__)

#: The relative floors held fixed, one solve each, before the floor is freed from the best of them.
DEFAULT_FLOORS = (0.0, 0.01, 0.03, 0.1)
#: A warm start (every free parameter given, as in a bootstrap or cross-validation refit from the full
#: fit) holds the floor at 0 only, from the start and from the law's guess, before freeing it.
WARM_FLOORS = (0.0,)
#: ... and frees the floor from the better of those only when its ln L is within WARM_MARGIN of the warm
#: solve's: a held floor far below the optimum the warm start reached rarely leads above it, and the full fit
#: (which the warm start comes from) has tried every floor of DEFAULT_FLOORS.
WARM_MARGIN = 2.0
FIXED_FLOOR_TOL = 1e-6  # solver tolerance of the fixed-floor solves: starting points, not results


def _finite_or_none(value):
    return None if value is None or not math.isfinite(value) else float(value)


def load_fit(path) -> FitResult:
    """The FitResult that :meth:`FitResult.save` (or ``cohesive fit --save`` / ``--json``) wrote to `path`.

    Raises
    ------
    DataError
        (a ValueError) A file that is not JSON or holds no fit (keys 'law' and 'params').
    """
    import json
    from pathlib import Path

    from .domain import DataError

    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise DataError(f"{path}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    if not isinstance(data, dict) or "law" not in data or "params" not in data:
        raise DataError(f"{path}: holds no fit result (keys 'law' and 'params', as FitResult.save writes)")
    return FitResult.from_dict(data)


def guess(table: pd.DataFrame, name: str | Law) -> dict[str, float]:
    """Starting values for law `name` (or a Law) on `table`: :meth:`Law.guess <rheology.law_registry.Law.guess>`,
    the law's defaults refined from its non-cohesive rows (lmfit's ``guess()`` habit)."""
    return get_law(name).guess(table)


def fit_law(table: pd.DataFrame, name: str | Law, *, fixed=None, initial: dict | None = None,
            error_model: ErrorModel | None = None, tol: float | None = None,
            floors=None) -> FitResult:
    """Fit law `name` (a name of LAWS, or a Law) to `table` (see :mod:`rheology.table` for the schema).

    Parameters
    ----------
    table : pandas.DataFrame
        Rows with at least I, C, K, mu (and mu_err, phi, alpha where used).
    name : str or Law
        The law.
    fixed : dict or sequence of str, optional
        name -> value, or names held at their starting value.
    initial : dict, optional
        name -> starting value (``floor`` included).  Unknown names raise ValueError.
    error_model : ErrorModel, optional
        How rows are weighted (default: mu_err plus a fitted relative floor).
    tol : float, optional
        The solver's relative tolerances ftol = xtol = gtol (default scipy's 1e-8); refits from a warm
        start in a bootstrap use 1e-6, which moves AICc by < 1e-3 and halves the time.
    floors : sequence of float, optional
        The floors held fixed before the floor is freed (module docstring; default :data:`DEFAULT_FLOORS`,
        or :data:`WARM_FLOORS` when `initial` gives every free parameter; relative, or times the median mu
        for an absolute floor); ``()`` solves from the start only.

    Returns
    -------
    FitResult
        Parameters, standard errors, the floor, the statistics; ``report()`` prints them.

    Raises
    ------
    ValueError
        A table that fails the schema, unknown parameter names, or too few rows for the free parameters.

    Examples
    --------
    >>> from rheology.synthetic import synthetic_table
    >>> table = synthetic_table("macaulay", {"b": 0.05, "I_1": 0.03}, I=[0.005, 0.02, 0.08, 0.3],
    ...                         C=[0.0, 5.0, 20.0], K=[1e-3], noise=0.01, seed=1)
    >>> fit = fit_law(table, "macaulay")
    >>> fit.success, round(fit.params["b"], 2)
    (True, 0.05)
    """
    from .fit_domain import singularity_notes
    from .fit_report import fit_warnings

    law = get_law(name)
    model = DEFAULT_ERROR_MODEL if error_model is None else error_model
    table = validate_table(table)
    fixed = dict(fixed) if isinstance(fixed, dict) else {k: None for k in (fixed or ())}
    initial = dict(initial or {})
    floor_start = initial.pop(FLOOR, None)
    for label, names in (("fixed", fixed), ("initial", initial)):
        unknown = sorted(set(names) - set(law.parameters))
        if unknown:
            raise ValueError(f"{label}: unknown parameter(s) {unknown} for law '{law.name}'; "
                             f"allowed: {list(law.parameters)}")
    free = [p for p in law.parameters if p not in fixed]
    start = law.defaults if set(free) <= set(initial) else guess(table, law)
    start.update(initial)
    start.update({k: v for k, v in fixed.items() if v is not None})
    problem = _Problem(law, table, model, fixed)
    params = problem.parameters(start, floor_start)
    if not any(params[p].vary for p in params):
        raise ValueError(f"fixed: every parameter of '{law.name}' is fixed and so is the error floor; nothing to fit")
    n_free = sum(params[p].vary for p in params)
    if len(table) <= n_free:
        raise ValueError(f"the table has {len(table)} rows; fitting '{law.name}' needs more than {n_free}")
    alternative = None
    if set(free) <= set(initial):  # a warm start may sit in a local optimum: try the guess too
        alternative = problem.parameters(guess(table, law) | {k: v for k, v in fixed.items() if v is not None},
                                         floor_start)
    if floors is None:
        floors = WARM_FLOORS if alternative is not None else DEFAULT_FLOORS
    runs = _multistart(problem, params, tuple(floors), tol, alternative)
    best = max((r for r in runs if r.floor_free or not model.fitted), key=lambda r: r.loglike)
    out, values, begin = best.out, best.values, best.start
    m, var = problem.pieces(dict(values))
    z = (m - problem.mu) / np.sqrt(var)
    n, k = len(problem.mu), int(out.nvarys)
    neg2lnl = neg2_log_likelihood(m - problem.mu, var)
    criteria = information_criteria(neg2lnl, k, n)
    chisqr = float(np.sum(z**2))
    correl = {p: {q: float(r) for q, r in (v.correl or {}).items() if np.isfinite(r)}
              for p, v in out.params.items() if v.vary and v.correl}
    floor_param = out.params.get(FLOOR)
    I, C, K = problem.I, problem.C, problem.K
    result = FitResult(
        law=law.name,
        params={p: values[p] for p in law.parameters},
        stderr={p: (_finite_or_none(out.params[p].stderr) if out.params[p].vary else None) for p in law.parameters},
        fixed=tuple(p for p in law.parameters if p in fixed),
        chisqr=chisqr, redchi=chisqr / (n - k) if n > k else float("nan"),
        aic=criteria["aic"], bic=criteria["bic"], aicc=criteria["aicc"], loglike=-0.5 * neg2lnl,
        ndata=n, nvarys=k, residuals=np.asarray(z, dtype=float), weighted=problem.weighted,
        success=bool(out.success), message=str(out.message), error_model=model.kind,
        floor=float(values.get(FLOOR, problem.fixed_floor)) if model.kind != "none" else 0.0,
        floor_stderr=None if floor_param is None else _finite_or_none(floor_param.stderr),
        floor_fitted=model.fitted,
        start=dict(begin),
        bounds={p: (float(params[p].min), float(params[p].max)) for p in params},
        correl=correl, sigma=np.sqrt(var), minimizer=out,
        law_object=None if law.name in LAWS and LAWS[law.name] is law else law,
        data_range={c: (float(v.min()), float(v.max())) for c, v in (("I", I), ("C", C), ("K", K))},
        starts=[r.record() for r in runs],
    )
    result.insensitive = _insensitive(problem.pieces, values, out.params, problem.mu, law.parameters)
    result.domain_notes = singularity_notes(law, result.params, table)
    result.warnings = fit_warnings(result) + [w for w in result.domain_notes if w.startswith("WARNING")]
    if not result.success:
        logger.warning("fit of %s did not converge: %s", law.name, result.message)
    return result


class _Problem:
    """The data, the law and the error model of one fit: lmfit Parameters and the residual vector."""

    def __init__(self, law, table, model, fixed):
        self.law, self.model, self.fixed = law, model, fixed
        self.I, self.C, self.K, self.mu = (table[c].to_numpy(float) for c in ("I", "C", "K", "mu"))
        self.extra = law_inputs(table, law.extra_inputs)
        self.weighted = "mu_err" in table.columns
        self.err = table["mu_err"].to_numpy(float) if self.weighted else None
        model.check(self.weighted)
        self.var_min = variance_floor(self.err, self.mu)
        self.fixed_floor = 0.0 if model.floor is None else model.floor
        self.offset = 1.0 - np.log(self.var_min)  # ln sigma^2 + offset >= 1 for every admissible sigma
        self.floor_low = 0.0 if self.weighted else np.sqrt(self.var_min) / max(float(np.median(np.abs(self.mu))),
                                                                             1e-300)

    def parameters(self, start, floor_start) -> lmfit.Parameters:
        params = lmfit.Parameters()
        for p in self.law.parameter_specs:
            lo, hi = p.bounds
            value = float(start[p.name]) if p.name in self.fixed else _inside(float(start[p.name]), lo, hi)
            if value != start[p.name]:
                logger.debug("fit of %s: start %s = %g clipped into its bounds to %g", self.law.name, p.name,
                             start[p.name], value)
            params.add(p.name, value=value, min=lo, max=hi, vary=p.name not in self.fixed)
        if self.model.fitted:
            high = FLOOR_MAX[self.model.kind]
            value = FLOOR_START[self.model.kind] if floor_start is None else float(floor_start)
            params.add(FLOOR, value=self.clip_floor(value), min=self.floor_low, max=high)
        return params

    def clip_floor(self, value) -> float:
        high = FLOOR_MAX[self.model.kind]
        return float(np.clip(value, self.floor_low + 1e-6 * high, 0.999 * high))

    def pieces(self, values):
        floor = values.pop(FLOOR, self.fixed_floor)
        m = self.law.function(self.I, self.C, self.K, **self.extra, **values)
        var = np.maximum(self.model.variance(self.err, m, floor), self.var_min)
        return m, var

    def solve(self, params, tol, label) -> "_Run":
        floor = params[FLOOR] if FLOOR in params else None
        augmented = (floor is not None and (floor.vary or floor.value > 0)) or \
            (self.model.kind == "relative" and self.fixed_floor > 0)

        def residual(q):
            m, var = self.pieces(q.valuesdict())
            z = (m - self.mu) / np.sqrt(var)
            return np.concatenate([z, np.sqrt(np.log(var) + self.offset)]) if augmented else z

        begin = {p: float(params[p].value) for p in params}
        options = {} if tol is None else {"ftol": tol, "xtol": tol, "gtol": tol}
        with np.errstate(invalid="ignore", divide="ignore"):  # lmfit: sqrt(negative), 0/0 for a singular J^T J
            out = lmfit.minimize(residual, params, method="least_squares", nan_policy="raise", scale_covar=False,
                                 **options)
        values = {k: float(v.value) for k, v in out.params.items()}
        m, var = self.pieces(dict(values))
        return _Run(label, out, values, begin, -0.5 * neg2_log_likelihood(m - self.mu, var),
                    floor is not None and floor.vary)


@dataclass
class _Run:
    """One solve of the multi-start: where it started, where it ended, its ln L."""

    label: str
    out: object
    values: dict
    start: dict
    loglike: float
    floor_free: bool

    def record(self) -> dict:
        return {"from": self.label, "floor": float(self.values.get(FLOOR, float("nan"))),
                "floor_free": bool(self.floor_free), "loglike": float(self.loglike), "success": bool(self.out.success)}


def _inside(value, low, high) -> float:
    """`value` moved off (or into) its bounds by 1e-3 of its own size or the bound's (1e-6 of the range
    when both are 0): a start on a bound stalls the minimiser, and a margin of 1e-3 of the whole range
    would move a start of 0.1 in bounds (1e-4, 1e6) to 1000."""
    def margin(bound):
        size = max(abs(bound), abs(value))
        return min(1e-3 * size if size > 0 else 1e-6 * (high - low), 0.25 * (high - low))

    return float(min(max(value, low + margin(low)), high - margin(high)))


def _multistart(problem, params, floors, tol, alternative=None) -> list:
    """The solves of one fit (module docstring): from the start with the floor free; then, when the floor
    is fitted, with it fixed at each of `floors` (scaled by the median mu for an absolute floor), at the
    first of them also from `alternative` (the law's guess, when the start was given), and freed again
    from the best of those.  A solve the law's domain stops (ValueError) is skipped unless all are."""
    runs, errors = [], []

    def attempt(trial, label, tolerance):
        try:
            runs.append(problem.solve(trial, tolerance, label))
        except ValueError as exc:
            errors.append(exc)
            logger.debug("fit of %s: the solve %s failed: %s", problem.law.name, label, exc)
        return runs[-1] if runs and runs[-1].label == label else None

    attempt(params.copy(), "the start", tol)
    if problem.model.fitted and floors:
        scale = 1.0 if problem.model.kind == "relative" else float(np.median(np.abs(problem.mu)))
        held = []
        for f in floors:
            value = f * scale
            if value < 10 * problem.floor_low:  # no bars: a floor near its lower bound means sigma -> 0
                continue
            trial = params.copy()
            trial[FLOOR].set(value=value, vary=False)
            tolerance = FIXED_FLOOR_TOL if tol is None else max(tol, FIXED_FLOOR_TOL)
            run = attempt(trial, f"floor fixed at {value:.3g}", tolerance)
            if run is not None:
                held.append(run)
            if alternative is not None and not any(r.label.endswith("from the guess") for r in held):
                trial = alternative.copy()
                trial[FLOOR].set(value=value, vary=False)
                run = attempt(trial, f"floor fixed at {value:.3g}, from the guess", tolerance)
                if run is not None:
                    held.append(run)
        best = max(held, key=lambda r: r.loglike) if held else None
        if best is not None and alternative is not None and runs[0].floor_free \
                and best.loglike < runs[0].loglike - WARM_MARGIN:
            best = None  # the warm start holds a better optimum than any held floor (WARM_MARGIN)
        if best is not None:
            trial = params.copy()
            for p in trial:
                if trial[p].vary:
                    trial[p].set(value=best.values[p])
            trial[FLOOR].set(value=problem.clip_floor(best.values[FLOOR]), vary=True)
            attempt(trial, f"freed from the floor fixed at {best.values[FLOOR]:.3g}", tol)
    free = [r for r in runs if r.floor_free or not problem.model.fitted]
    if not free:
        raise errors[0] if errors else ValueError(f"fit of '{problem.law.name}': no solve succeeded")
    return free + [r for r in runs if r not in free]


def _insensitive(pieces, values, params, mu, names) -> tuple:
    """The free law parameters that do not change the model at all when stepped by 1e-3 of their size
    (e.g. the cohesive parameters on a table with C = 0 only)."""
    base, _ = pieces(dict(values))
    out = []
    for name in names:
        p = params[name]
        if not p.vary:
            continue
        step = 1e-3 * max(abs(values[name]), abs(p.value), 1e-6)
        trial = dict(values)
        trial[name] = values[name] + step if values[name] + step <= p.max else values[name] - step
        moved, _ = pieces(trial)
        if np.all(moved == base):
            out.append(name)
    return tuple(out)


fit_model = fit_law  # the same function, for a Law that is not in the registry

__all__ = ["FitResult", "fit_law", "fit_model", "get_law", "guess", "FLOOR", "DEFAULT_FLOORS", "WARM_FLOORS"]
