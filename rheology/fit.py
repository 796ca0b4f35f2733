"""Fitting a friction law of :data:`rheology.laws.LAWS` to a table of steady flows, with lmfit.

The residual is (mu_law - mu)/mu_err when the table has mu_err, else mu_law - mu.  The statistics
(chisqr, redchi, aic, bic, standard errors) are lmfit's own, computed together in its minimizer; nothing
is re-derived here.  lmfit's nan_policy is 'raise'.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import lmfit
import numpy as np
import pandas as pd

from .laws import LAWS, mu_d
from .table import law_inputs, validate_table

_BASE_PARAMETERS = ("mu_s", "mu_2", "I_0")


def get_law(name):
    """The law called `name`; an unknown name raises ValueError listing the known ones."""
    try:
        return LAWS[name]
    except KeyError:
        raise ValueError(f"unknown law '{name}'; allowed: {sorted(LAWS)}") from None


@dataclass
class FitResult:
    """A fitted law: parameter values with standard errors and lmfit's goodness-of-fit statistics."""

    law: str
    params: dict  # name -> fitted (or fixed) value
    stderr: dict  # name -> standard error; None where lmfit could not estimate it (or fixed)
    fixed: tuple  # names held fixed
    chisqr: float
    redchi: float
    aic: float
    bic: float
    ndata: int
    nvarys: int
    residuals: np.ndarray = field(repr=False)  # (model - data) [/ mu_err], one per row
    weighted: bool = False
    success: bool = True
    message: str = ""

    def predict(self, table: pd.DataFrame) -> np.ndarray:
        """mu of the fitted law at the rows of `table` (columns I, C, K and the law's extra inputs)."""
        law = get_law(self.law)
        table = validate_table(table, source="prediction table") if "mu" in table else table
        extra = law_inputs(table, law.extra_inputs)
        return np.asarray(law.function(table["I"].to_numpy(float), table["C"].to_numpy(float),
                                       table["K"].to_numpy(float), **extra, **self.params), dtype=float)

    def to_dict(self) -> dict:
        """A JSON-safe summary (no arrays, no NaN): what `cohesive fit --json` prints."""
        law = get_law(self.law)
        return {
            "law": self.law,
            "equation": law.equation,
            "citation": law.citation,
            "params": {k: float(v) for k, v in self.params.items()},
            "stderr": {k: (None if v is None else float(v)) for k, v in self.stderr.items()},
            "fixed": list(self.fixed),
            "chisqr": float(self.chisqr),
            "redchi": float(self.redchi),
            "aic": float(self.aic),
            "bic": float(self.bic),
            "ndata": int(self.ndata),
            "nvarys": int(self.nvarys),
            "weighted": bool(self.weighted),
            "success": bool(self.success),
            "message": str(self.message),
        }


def guess(table: pd.DataFrame, name: str) -> dict:
    """Starting values for `name` on `table`: the law's defaults, with the non-cohesive part first fitted
    to the rows with C = 0 when there are at least three distinct I among them (lmfit's `guess()` habit)."""
    law = get_law(name)
    start = law.defaults
    dry = table[table["C"] == 0]
    if dry["I"].nunique() < 3:
        return start
    I, mu = dry["I"].to_numpy(float), dry["mu"].to_numpy(float)
    if name == "rognon":
        slope, intercept = np.polyfit(I, mu, 1)
        start.update(mu_min0=float(intercept), b0=float(slope))
        return start
    if set(_BASE_PARAMETERS) <= set(law.parameters):
        params = lmfit.Parameters()
        for p in law.parameter_specs:
            if p.name in _BASE_PARAMETERS:
                params.add(p.name, value=p.default, min=p.bounds[0], max=p.bounds[1])
        base = lmfit.minimize(lambda q: mu_d(I, **q.valuesdict()) - mu, params, nan_policy="raise")
        if base.success:
            start.update({k: float(v) for k, v in base.params.valuesdict().items()})
    return start


def fit_law(table: pd.DataFrame, name: str, *, fixed=None, initial=None) -> FitResult:
    """Fit law `name` to `table` (see :mod:`rheology.table` for the schema).

    Parameters
    ----------
    fixed : dict name -> value, or a sequence of names (held at their starting value); optional.
    initial : dict name -> starting value; optional.  Unknown names in either raise ValueError.
    """
    law = get_law(name)
    table = validate_table(table)
    fixed = dict(fixed) if isinstance(fixed, dict) else {k: None for k in (fixed or ())}
    initial = dict(initial or {})
    for label, names in (("fixed", fixed), ("initial", initial)):
        unknown = sorted(set(names) - set(law.parameters))
        if unknown:
            raise ValueError(f"{label}: unknown parameter(s) {unknown} for law '{name}'; "
                             f"allowed: {list(law.parameters)}")
    start = guess(table, name)
    start.update(initial)
    start.update({k: v for k, v in fixed.items() if v is not None})

    I, C, K, mu = (table[c].to_numpy(float) for c in ("I", "C", "K", "mu"))
    extra = law_inputs(table, law.extra_inputs)
    weighted = "mu_err" in table.columns
    weight = 1.0 / table["mu_err"].to_numpy(float) if weighted else 1.0

    params = lmfit.Parameters()
    for p in law.parameter_specs:
        lo, hi = p.bounds
        margin = 0.0 if p.name in fixed else 1e-3 * (hi - lo)  # a start on a bound stalls the minimiser
        value = float(np.clip(start[p.name], lo + margin, hi - margin))
        params.add(p.name, value=value, min=lo, max=hi, vary=p.name not in fixed)
    if not any(params[p].vary for p in params):
        raise ValueError(f"fixed: every parameter of '{name}' is fixed; nothing to fit")
    n_free = sum(params[p].vary for p in params)
    if len(table) <= n_free:
        raise ValueError(f"the table has {len(table)} rows; fitting '{name}' needs more than {n_free}")

    def residual(q):
        return (law.function(I, C, K, **extra, **q.valuesdict()) - mu) * weight

    out = lmfit.minimize(residual, params, nan_policy="raise")
    return FitResult(
        law=name,
        params={k: float(v.value) for k, v in out.params.items()},
        stderr={k: (None if (v.stderr is None or not v.vary) else float(v.stderr)) for k, v in out.params.items()},
        fixed=tuple(k for k in law.parameters if k in fixed),
        chisqr=float(out.chisqr), redchi=float(out.redchi), aic=float(out.aic), bic=float(out.bic),
        ndata=int(out.ndata), nvarys=int(out.nvarys), residuals=np.asarray(out.residual, dtype=float),
        weighted=weighted, success=bool(out.success), message=str(out.message),
    )
