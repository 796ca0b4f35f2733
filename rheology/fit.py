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

The statistics (chisqr = sum r^2/sigma^2, ln L, AIC, AICc, BIC) come from one code path,
:func:`rheology.error_model.information_criteria`.  lmfit's nan_policy is 'raise'.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import lmfit
import numpy as np
import pandas as pd

from .error_model import DEFAULT_ERROR_MODEL, FLOOR_MAX, FLOOR_START, ErrorModel, information_criteria, \
    neg2_log_likelihood, variance_floor
from .law_registry import Law
from .laws import LAWS
from .table import law_inputs, validate_table

logger = logging.getLogger(__name__)

FLOOR = "floor"  # the name of the error floor among the fitted quantities


def get_law(name: str | Law) -> Law:
    """The law called `name` (a Law passes through); an unknown name raises ValueError listing the known ones."""
    if isinstance(name, Law):
        return name
    try:
        return LAWS[name]
    except KeyError:
        raise ValueError(f"unknown law '{name}'; allowed: {sorted(LAWS)}") from None


def _finite_or_none(value):
    return None if value is None or not math.isfinite(value) else float(value)


@dataclass
class FitResult:
    """A fitted law: parameter values with standard errors, the error model and its floor, and the
    statistics of the fit.  `minimizer` keeps lmfit's MinimizerResult (covariance, correlations) in
    memory; :meth:`to_dict` writes the rest as JSON-safe plain data and :meth:`from_dict` reloads it."""

    law: str
    params: dict  # name -> fitted (or fixed) value
    stderr: dict  # name -> standard error; None where lmfit could not estimate it (or fixed)
    fixed: tuple  # names held fixed
    chisqr: float  # sum of ((model - data)/sigma)^2
    redchi: float  # chisqr/(ndata - nvarys)
    aic: float
    bic: float
    ndata: int
    nvarys: int  # estimated quantities: the law's free parameters, plus the floor when fitted
    residuals: np.ndarray = field(repr=False)  # (model - data)/sigma, one per row
    weighted: bool = False  # the table had mu_err
    success: bool = True
    message: str = ""
    aicc: float = float("nan")
    loglike: float = float("nan")  # ln L of the error model at the optimum
    error_model: str = "none"  # kind: relative, absolute or none
    floor: float = 0.0  # the floor's value (fitted or fixed)
    floor_stderr: float | None = None
    floor_fitted: bool = False
    start: dict = field(default_factory=dict)  # starting values (after clipping into the bounds)
    bounds: dict = field(default_factory=dict)  # name -> (low, high)
    correl: dict = field(default_factory=dict)  # name -> {name: correlation}
    intervals: dict = field(default_factory=dict)  # name -> (low, high), from a bootstrap when run
    interval_level: float = 0.95
    bootstrap: dict = field(default_factory=dict)  # B, failed, unit of the bootstrap behind `intervals`
    warnings: list = field(default_factory=list)  # one line each: on a bound, at its start, stderr large
    insensitive: tuple = ()  # free parameters the fitted residuals do not depend on (data cannot constrain)
    sigma: np.ndarray = field(default=None, repr=False)  # sigma_i of each row
    minimizer: object = field(default=None, repr=False, compare=False)  # lmfit's MinimizerResult
    law_object: Law | None = field(default=None, repr=False, compare=False)  # when not in LAWS
    data_range: dict = field(default_factory=dict)  # I, C, K -> (min, max) over the fitted rows

    @property
    def n_law_varys(self) -> int:
        return self.nvarys - int(self.floor_fitted)

    @property
    def model(self) -> ErrorModel:
        """The error model of this fit with its floor fixed at the fitted value."""
        return ErrorModel(self.error_model, None if self.error_model == "none" else self.floor)

    def starting_point(self) -> dict:
        """The free parameters (and the fitted floor) as starting values for refits on similar tables."""
        start = {k: v for k, v in self.params.items() if k not in self.fixed}
        if self.floor_fitted:
            start[FLOOR] = self.floor
        return start

    def _law(self) -> Law:
        return self.law_object if self.law_object is not None else get_law(self.law)

    def predict(self, table: pd.DataFrame, *, check: bool = True) -> np.ndarray:
        """mu of the fitted law at the rows of `table`.

        Parameters
        ----------
        table : pandas.DataFrame
            Columns I, C, K and the law's extra inputs (phi, alpha).
        check : bool
            Validate a table that has a mu column first.

        Returns
        -------
        numpy.ndarray
            mu_law at each row.
        """
        law = self._law()
        table = validate_table(table, source="prediction table") if check and "mu" in table else table
        extra = law_inputs(table, law.extra_inputs)
        return np.asarray(law.function(table["I"].to_numpy(float), table["C"].to_numpy(float),
                                       table["K"].to_numpy(float), **extra, **self.params), dtype=float)

    def variance(self, table: pd.DataFrame, mu_model=None) -> np.ndarray:
        """sigma_i^2 of the rows of `table` under this fit's error model and floor."""
        mu_model = self.predict(table, check=False) if mu_model is None else mu_model
        err = table["mu_err"].to_numpy(float) if "mu_err" in table.columns else None
        return self.model.variance(err, mu_model, self.floor)

    def report(self, *, min_correl: float = 0.1) -> str:
        """A text report in the manner of lmfit's fit_report (see :func:`rheology.fit_report.fit_report`).

        Parameters
        ----------
        min_correl : float
            Correlations of smaller magnitude are not listed.

        Returns
        -------
        str
            Statistics, error floor, parameters with standard errors, bootstrap intervals, starts and
            bounds, correlations and warnings.
        """
        from .fit_report import fit_report

        return fit_report(self, min_correl=min_correl)

    def __str__(self) -> str:
        return self.report()

    def _repr_pretty_(self, printer, cycle):  # IPython and Jupyter show the report
        printer.text(f"FitResult({self.law!r})" if cycle else self.report())

    def plot(self, table: pd.DataFrame, *, left_out: pd.DataFrame | None = None, K: float | None = None, ax=None):
        """The data of `table` and this law's curve at each C (:func:`rheology.plots.plot_flow_curves`,
        one panel); returns the matplotlib Figure."""
        from .plots import plot_flow_curves

        return plot_flow_curves(table, {self.law: self}, left_out=left_out, K=K, ax=ax)

    def tabulate(self, C: float, K: float, I=None, **options) -> pd.DataFrame:
        """mu(I), dmu/dI and mu/I of the fitted law at fixed C and K (:func:`rheology.export.tabulate`)."""
        from .export import tabulate

        return tabulate(self, C, K, I, **options)

    def law_record(self) -> dict:
        """The versioned JSON record of the fitted law for another solver (:func:`rheology.export.law_record`)."""
        from .export import law_record

        return law_record(self)

    def to_dict(self) -> dict:
        """A JSON-safe summary (no arrays, no NaN): what `cohesive fit --json` prints."""
        law = self._law()
        return {
            "law": self.law, "equation": law.equation, "citation": law.citation,
            "params": {k: float(v) for k, v in self.params.items()},
            "stderr": {k: _finite_or_none(v) for k, v in self.stderr.items()},
            "fixed": list(self.fixed),
            "error_model": self.error_model, "floor": float(self.floor),
            "floor_stderr": _finite_or_none(self.floor_stderr), "floor_fitted": bool(self.floor_fitted),
            "chisqr": float(self.chisqr), "redchi": _finite_or_none(self.redchi),
            "loglike": _finite_or_none(self.loglike), "aic": float(self.aic), "aicc": _finite_or_none(self.aicc),
            "bic": float(self.bic), "ndata": int(self.ndata), "nvarys": int(self.nvarys),
            "weighted": bool(self.weighted), "success": bool(self.success), "message": str(self.message),
            "start": {k: float(v) for k, v in self.start.items()},
            "bounds": {k: [float(lo), float(hi)] for k, (lo, hi) in self.bounds.items()},
            "correl": {k: {q: float(r) for q, r in v.items()} for k, v in self.correl.items()},
            "intervals": {k: [float(lo), float(hi)] for k, (lo, hi) in self.intervals.items()},
            "interval_level": float(self.interval_level), "bootstrap": dict(self.bootstrap),
            "warnings": list(self.warnings), "insensitive": list(self.insensitive),
            "data_range": {k: [float(lo), float(hi)] for k, (lo, hi) in self.data_range.items()},
        }

    def save(self, path) -> "Path":
        """Write :meth:`to_dict` as JSON to `path` (atomically); :func:`load_fit` reads it back, as lmfit's
        ``save_modelresult`` / ``load_modelresult``."""
        from .provenance import atomic_write_json

        return atomic_write_json(path, self.to_dict())

    @classmethod
    def from_dict(cls, d: dict) -> "FitResult":
        """The FitResult that :meth:`to_dict` wrote (without the per-row arrays and lmfit's result)."""
        def num(key, default=float("nan")):
            value = d.get(key)
            return default if value is None else float(value)

        law = d["law"]
        return cls(
            law=law, params={k: float(v) for k, v in d["params"].items()},
            stderr={k: (None if v is None else float(v)) for k, v in d.get("stderr", {}).items()},
            fixed=tuple(d.get("fixed", ())), chisqr=num("chisqr"), redchi=num("redchi"), aic=num("aic"),
            bic=num("bic"), ndata=int(d.get("ndata", 0)), nvarys=int(d.get("nvarys", 0)),
            residuals=np.array([]), weighted=bool(d.get("weighted", False)), success=bool(d.get("success", True)),
            message=str(d.get("message", "")), aicc=num("aicc", float("inf")), loglike=num("loglike"),
            error_model=d.get("error_model", "none"), floor=num("floor", 0.0),
            floor_stderr=None if d.get("floor_stderr") is None else float(d["floor_stderr"]),
            floor_fitted=bool(d.get("floor_fitted", False)),
            start={k: float(v) for k, v in d.get("start", {}).items()},
            bounds={k: (float(v[0]), float(v[1])) for k, v in d.get("bounds", {}).items()},
            correl={k: {q: float(r) for q, r in v.items()} for k, v in d.get("correl", {}).items()},
            intervals={k: (float(v[0]), float(v[1])) for k, v in d.get("intervals", {}).items()},
            interval_level=num("interval_level", 0.95), bootstrap=dict(d.get("bootstrap", {})),
            warnings=list(d.get("warnings", [])), insensitive=tuple(d.get("insensitive", ())), sigma=np.array([]),
            data_range={k: (float(v[0]), float(v[1])) for k, v in d.get("data_range", {}).items()},
        )


def load_fit(path) -> FitResult:
    """The FitResult that :meth:`FitResult.save` (or ``cohesive fit --save`` / ``--json``) wrote to `path`.

    Raises
    ------
    ValueError
        A file that is not JSON or holds no fit (keys 'law' and 'params').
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
            error_model: ErrorModel | None = None, check: bool = True, tol: float | None = None) -> FitResult:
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
    check : bool
        Validate the table first (pass False for a table already validated, e.g. in a bootstrap).
    tol : float, optional
        The solver's relative tolerances ftol = xtol = gtol (default scipy's 1e-8); refits from a warm
        start in a bootstrap use 1e-6, which moves AICc by < 1e-3 and halves the time.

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
    from .fit_report import fit_warnings

    law = get_law(name)
    model = DEFAULT_ERROR_MODEL if error_model is None else error_model
    table = validate_table(table) if check else table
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

    I, C, K, mu = (table[c].to_numpy(float) for c in ("I", "C", "K", "mu"))
    extra = law_inputs(table, law.extra_inputs)
    weighted = "mu_err" in table.columns
    err = table["mu_err"].to_numpy(float) if weighted else None
    model.check(weighted)

    params = lmfit.Parameters()
    for p in law.parameter_specs:
        lo, hi = p.bounds
        margin = 0.0 if p.name in fixed else 1e-3 * (hi - lo)  # a start on a bound stalls the minimiser
        value = float(np.clip(start[p.name], lo + margin, hi - margin))
        if value != start[p.name]:
            logger.debug("fit of %s: start %s = %g clipped into its bounds to %g", law.name, p.name,
                         start[p.name], value)
        params.add(p.name, value=value, min=lo, max=hi, vary=p.name not in fixed)
    var_min = variance_floor(err, mu)
    if model.fitted:
        low = 0.0 if weighted else np.sqrt(var_min) / max(float(np.median(np.abs(mu))), 1e-300)
        high = FLOOR_MAX[model.kind]
        value = FLOOR_START[model.kind] if floor_start is None else float(floor_start)
        params.add(FLOOR, value=float(np.clip(value, low + 1e-6 * high, 0.999 * high)), min=low, max=high)
    if not any(params[p].vary for p in params):
        raise ValueError(f"fixed: every parameter of '{law.name}' is fixed and so is the error floor; nothing to fit")
    n_free = sum(params[p].vary for p in params)
    if len(table) <= n_free:
        raise ValueError(f"the table has {len(table)} rows; fitting '{law.name}' needs more than {n_free}")
    fixed_floor = 0.0 if model.floor is None else model.floor
    augmented = model.fitted or (model.kind == "relative" and fixed_floor > 0)
    offset = 1.0 - np.log(var_min)  # ln sigma^2 + offset >= 1 for every admissible sigma

    def pieces(values):
        floor = values.pop(FLOOR, fixed_floor)
        m = law.function(I, C, K, **extra, **values)
        var = np.maximum(model.variance(err, m, floor), var_min)
        return m, var

    def residual(q):
        m, var = pieces(q.valuesdict())
        z = (m - mu) / np.sqrt(var)
        return np.concatenate([z, np.sqrt(np.log(var) + offset)]) if augmented else z

    options = {} if tol is None else {"ftol": tol, "xtol": tol, "gtol": tol}
    with np.errstate(invalid="ignore", divide="ignore"):  # lmfit: sqrt(negative), 0/0 for a singular J^T J
        out = lmfit.minimize(residual, params, method="least_squares", nan_policy="raise", scale_covar=False,
                             **options)
    values = {k: float(v.value) for k, v in out.params.items()}
    m, var = pieces(dict(values))
    z = (m - mu) / np.sqrt(var)
    n, k = len(mu), int(out.nvarys)
    neg2lnl = neg2_log_likelihood(m - mu, var)
    criteria = information_criteria(neg2lnl, k, n)
    chisqr = float(np.sum(z**2))
    correl = {p: {q: float(r) for q, r in (v.correl or {}).items() if np.isfinite(r)}
              for p, v in out.params.items() if v.vary and v.correl}
    floor_param = out.params.get(FLOOR)
    result = FitResult(
        law=law.name,
        params={p: values[p] for p in law.parameters},
        stderr={p: (_finite_or_none(out.params[p].stderr) if out.params[p].vary else None) for p in law.parameters},
        fixed=tuple(p for p in law.parameters if p in fixed),
        chisqr=chisqr, redchi=chisqr / (n - k) if n > k else float("nan"),
        aic=criteria["aic"], bic=criteria["bic"], aicc=criteria["aicc"], loglike=-0.5 * neg2lnl,
        ndata=n, nvarys=k, residuals=np.asarray(z, dtype=float), weighted=weighted, success=bool(out.success),
        message=str(out.message), error_model=model.kind,
        floor=float(values.get(FLOOR, fixed_floor)) if model.kind != "none" else 0.0,
        floor_stderr=None if floor_param is None else _finite_or_none(floor_param.stderr),
        floor_fitted=model.fitted,
        start={p: float(params[p].value) for p in params},
        bounds={p: (float(params[p].min), float(params[p].max)) for p in params},
        correl=correl, sigma=np.sqrt(var), minimizer=out,
        law_object=None if law.name in LAWS and LAWS[law.name] is law else law,
        data_range={c: (float(v.min()), float(v.max())) for c, v in (("I", I), ("C", C), ("K", K))},
    )
    result.insensitive = _insensitive(pieces, values, params, mu, law.parameters)
    result.warnings = fit_warnings(result)
    if not result.success:
        logger.warning("fit of %s did not converge: %s", law.name, result.message)
    return result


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

__all__ = ["FitResult", "fit_law", "fit_model", "get_law", "guess", "FLOOR"]
