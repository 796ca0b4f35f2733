"""A fitted law for another solver: a table mu(I) at fixed C and K, and a versioned JSON of the law::

    from rheology.export import law_record, load_law_record, tabulate

    table = tabulate(fit, C=20, K=1e-3)              # I, mu, dmu_dI, eta_reduced (= mu/I)
    record = law_record(fit)                         # JSON-safe: format, version, equation, parameters, ...
    law, values = load_law_record(record)            # back to a Law and its parameter values
    law.mu(0.05, 20, 1e-3, **values)

The JSON states its own format (:data:`FORMAT`, :data:`FORMAT_VERSION`), the law's equation and citation,
the parameter values with their standard errors and bounds, the extra inputs the law needs (phi for Gu's
law, alpha for Mandal's: a solver must supply them), the range of I, C and K the fit saw (outside it
the law is extrapolated), the error model and the statistics of the fit, and the package version that
wrote it.  A reader checks the format and version before anything else (:func:`load_law_record`).
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Mapping

import numpy as np
import pandas as pd

from . import __version__
from .domain import DataError, check_nonnegative, check_positive
from .law_registry import Law
from .numbers import reduced_viscosity

if TYPE_CHECKING:  # pragma: no cover
    from .fit_result import FitResult

__all__ = ["FORMAT", "FORMAT_VERSION", "tabulate", "law_record", "load_law_record"]

FORMAT = "cohesive-rheology/friction-law"
FORMAT_VERSION = 1
DEFAULT_I_RANGE = (1e-4, 1.0)


def _law_and_values(source) -> tuple[Law, dict]:
    """(Law, parameter values) of a FitResult, a (Law, values) pair, or a Law (its defaults)."""
    from .fit_result import FitResult

    if isinstance(source, FitResult):
        return source._law(), dict(source.params)
    if isinstance(source, Law):
        return source, source.defaults
    law, values = source
    return law, dict(values)


def tabulate(source, C: float, K: float, I=None, *, n: int = 200, inputs: Mapping[str, float] | None = None,
             I_range: tuple[float, float] | None = None) -> pd.DataFrame:
    """mu(I) of a fitted law at fixed cohesion number C and softness K, as a table another solver reads.

    Parameters
    ----------
    source : FitResult, Law, or (Law, values)
        The law and its parameter values (a Law alone: its defaults).
    C : float
        Cohesion number (>= 0).
    K : float
        Softness (> 0).
    I : array_like, optional
        The inertial numbers; default `n` log-spaced values over `I_range`.
    n : int
        Number of inertial numbers when `I` is not given.
    inputs : mapping, optional
        The law's extra inputs (``phi`` for Gu's law, ``alpha`` for Mandal's), held fixed along the table.
    I_range : (float, float), optional
        The range of I when `I` is not given (default: the fit's own range of I where known, else
        1e-4 to 1).

    Returns
    -------
    pandas.DataFrame
        Columns I, mu, dmu_dI (the slope at fixed C and K, which decides shear banding) and eta_reduced
        (mu/I = eta/(d (rho P)^(1/2))); attrs hold the law, C, K and the parameters.

    Examples
    --------
    >>> from rheology.laws import LAWS
    >>> t = tabulate(LAWS["rognon"], C=0.0, K=1e-3, I=[0.1])
    >>> round(float(t["mu"].iloc[0] - t["eta_reduced"].iloc[0] * 0.1), 12)
    0.0
    """
    law, values = _law_and_values(source)
    check_nonnegative("C", C)
    check_positive("K", K)
    if I is None:
        low, high = I_range or _fitted_range(source, "I") or DEFAULT_I_RANGE
        I = np.geomspace(low, high, int(n))
    I = check_positive("I", np.asarray(I, dtype=float).ravel())
    given = {**values, **dict(inputs or {})}
    mu = np.asarray(law.mu(I, C, K, **given), dtype=float)
    slope = np.asarray(law.dmu_dI(I, C, K, **given), dtype=float) if law.derivative is not None \
        else np.full_like(I, np.nan)
    frame = pd.DataFrame({"I": I, "mu": np.broadcast_to(mu, I.shape), "dmu_dI": np.broadcast_to(slope, I.shape),
                          "eta_reduced": reduced_viscosity(np.broadcast_to(mu, I.shape), I)})
    frame.attrs.update(law=law.name, C=float(C), K=float(K), params=dict(given), equation=law.equation)
    return frame


def _fitted_range(source, column):
    ranges = getattr(source, "data_range", None) or {}
    value = ranges.get(column)
    return None if value is None else (float(value[0]), float(value[1]))


def law_record(fit: "FitResult") -> dict:
    """The versioned, JSON-safe record of a fitted law (module docstring): what `cohesive export` writes.

    Parameters
    ----------
    fit : FitResult
        A fit (from :func:`rheology.fit.fit_law`, or reloaded with ``FitResult.from_dict``).

    Returns
    -------
    dict
        Keys: format, format_version, law, equation, citation, parameters (name -> value, stderr,
        bounds, fixed), extra_inputs, valid_range (I, C, K seen by the fit), error_model, statistics,
        written_by.
    """
    law = fit._law()
    parameters = {}
    for name, value in fit.params.items():
        low, high = fit.bounds.get(name, law.bounds.get(name, (None, None)))
        err = fit.stderr.get(name)
        stderr = None if err is None or not np.isfinite(err) else float(err)
        parameters[name] = {"value": float(value), "stderr": stderr,
                            "bounds": [low, high], "fixed": name in fit.fixed}
        if name in fit.intervals:
            parameters[name]["interval"] = [float(v) for v in fit.intervals[name]]
    finite = lambda v: None if v is None or not np.isfinite(v) else float(v)  # noqa: E731
    return {
        "format": FORMAT, "format_version": FORMAT_VERSION,
        "law": fit.law, "equation": law.equation, "citation": law.citation,
        "signature": f"mu = {fit.law}(I, C, K" + "".join(f", {k}" for k in law.extra_inputs) + "; parameters)",
        "parameters": parameters,
        "extra_inputs": {name: _EXTRA_INPUTS.get(name, "") for name in law.extra_inputs},
        "valid_range": {k: [float(a), float(b)] for k, (a, b) in (getattr(fit, "data_range", None) or {}).items()},
        "error_model": {"kind": fit.error_model, "floor": float(fit.floor), "floor_fitted": bool(fit.floor_fitted)},
        "statistics": {"ndata": int(fit.ndata), "nvarys": int(fit.nvarys), "redchi": finite(fit.redchi),
                       "aicc": finite(fit.aicc), "bic": finite(fit.bic)},
        "units": "reduced: d = rho = P = 1; I = gdot d (rho/P)^(1/2), C = f0/(P d^2), K = P d/k",
        "written_by": f"cohesive-rheology {__version__}",
    }


_EXTRA_INPUTS = {"phi": "solid fraction, in (0, 1), measured at each point (Gu's law)",
                 "alpha": "dissipation coefficient alpha(e) = -ln e/(pi^2 + ln^2 e)^(1/2), in (0, 1] (Mandal's law)"}


def load_law_record(record) -> tuple[Law, dict]:
    """The Law and parameter values of a record that :func:`law_record` wrote.

    Parameters
    ----------
    record : mapping, str or path
        The parsed JSON, or the path of a law.json file (`cohesive export` writes one).

    Returns
    -------
    (Law, dict)
        The law of :data:`rheology.laws.LAWS` and its parameter values.

    Raises
    ------
    ValueError
        A record of another format, a newer version, or a law this package does not know.
    """
    from .laws import LAWS

    if isinstance(record, (str, os.PathLike)):
        path = Path(record)
        try:
            record = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise DataError(f"{path}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
        if not isinstance(record, Mapping):
            raise DataError(f"{path}: not a friction-law record (a JSON object with 'format')")
    if record.get("format") != FORMAT:
        raise ValueError(f"not a friction-law record: format = {record.get('format')!r}; expected {FORMAT!r}")
    version = record.get("format_version")
    if not isinstance(version, int) or version > FORMAT_VERSION:
        raise ValueError(f"friction-law record version {version!r} is not supported; allowed: <= {FORMAT_VERSION} "
                         f"(upgrade cohesive-rheology)")
    name = record.get("law")
    if name not in LAWS:
        raise ValueError(f"unknown law {name!r}; allowed: {sorted(LAWS)}")
    law = LAWS[name]
    values = {k: float(v["value"]) for k, v in record["parameters"].items()}
    law.resolve({k: v for k, v in values.items()} | {k: 0.5 for k in law.extra_inputs})  # unknown names raise
    return law, values
