"""`FitResult`: a fitted law with its statistics, what it reports, and its JSON form.

Written by :func:`rheology.fit.fit_law`; :meth:`FitResult.to_dict` and :meth:`FitResult.from_dict` are the
JSON that `cohesive fit --json` prints and `predict`, `map` and `export` read.  What is made from a fit
takes it as an argument: its figure :func:`rheology.plots.plot_fit`, its table mu(I)
:func:`rheology.export.tabulate` and its record for another solver :func:`rheology.export.law_record`
(those modules import this one, never the other way, so the fit has no import circle).  The fit's data range
(I, C, K of the rows fitted) travels with it: a fit written before the range was recorded loads with the
range unknown and a warning (:data:`RANGE_UNKNOWN`), and then nothing can be checked against it.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from . import laws as _laws  # noqa: F401  (registers the laws in LAWS)
from .error_model import ErrorModel
from .law_registry import LAWS, Law
from .table import law_inputs, validate_table

logger = logging.getLogger(__name__)

FLOOR = "floor"  # the name of the error floor among the fitted quantities
RANGE_UNKNOWN = ("WARNING: this fit was written without its data range (an older version): whether a point "
                 "lies inside the range of I, C and K it was fitted to is unknown")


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
    data_range: dict = field(default_factory=dict)  # I, C, K -> (min, max) over the fitted rows; {} unknown
    starts: list = field(default_factory=list)  # the multi-start: one dict per solve (floor, from, loglike)
    domain_notes: list = field(default_factory=list)  # where the fitted law is singular near the data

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

    def predict(self, table: pd.DataFrame) -> np.ndarray:
        """mu of the fitted law at the rows of `table`.

        Parameters
        ----------
        table : pandas.DataFrame
            Columns I, C, K and the law's extra inputs (phi, alpha).

        Returns
        -------
        numpy.ndarray
            mu_law at each row.
        """
        law = self._law()
        table = validate_table(table, source="prediction table") if "mu" in table else table
        extra = law_inputs(table, law.extra_inputs)
        return np.asarray(law.function(table["I"].to_numpy(float), table["C"].to_numpy(float),
                                       table["K"].to_numpy(float), **extra, **self.params), dtype=float)

    def domain_problems(self, table: pd.DataFrame) -> pd.Series:
        """Per row of `table`, '' where the fitted law is defined and the point is inside the fit's data
        range, else the reasons (:func:`rheology.fit_domain.domain_problems`), e.g.
        "Mandal: I_c = 1.3 >= 1 (log singular)" or "I = 0.001 below the fitted range 0.01-0.3".

        Parameters
        ----------
        table : pandas.DataFrame
            Columns I, C, K and the law's extra inputs (phi, alpha).

        Returns
        -------
        pandas.Series
            One str per row, with the table's index.
        """
        from .fit_domain import domain_problems

        return domain_problems(self, table)

    def variance(self, table: pd.DataFrame, mu_model=None) -> np.ndarray:
        """sigma_i^2 of the rows of `table` under this fit's error model and floor."""
        mu_model = self.predict(table) if mu_model is None else mu_model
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
            "starts": [dict(s) for s in self.starts], "domain_notes": list(self.domain_notes),
        }

    def save(self, path) -> Path:
        """Write :meth:`to_dict` as JSON to `path` (atomically); :func:`rheology.fit.load_fit` reads it back,
        as lmfit's ``save_modelresult`` / ``load_modelresult``."""
        from .provenance import atomic_write_json

        return atomic_write_json(path, self.to_dict())

    @classmethod
    def from_dict(cls, d: dict) -> "FitResult":
        """The FitResult that :meth:`to_dict` wrote (without the per-row arrays and lmfit's result)."""
        def num(key, default=float("nan")):
            value = d.get(key)
            return default if value is None else float(value)

        law = d["law"]
        warnings = list(d.get("warnings", []))
        if "data_range" not in d:
            warnings.append(RANGE_UNKNOWN)
            logger.warning("fit of %s: %s", law, RANGE_UNKNOWN)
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
            warnings=warnings, insensitive=tuple(d.get("insensitive", ())), sigma=np.array([]),
            data_range={k: (float(v[0]), float(v[1])) for k, v in d.get("data_range", {}).items()},
            starts=[dict(s) for s in d.get("starts", [])], domain_notes=list(d.get("domain_notes", [])),
        )


__all__ = ["FitResult", "get_law", "FLOOR", "RANGE_UNKNOWN"]
