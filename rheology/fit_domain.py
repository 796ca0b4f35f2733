"""Where a fitted law may be used: its own domain (singularities, mu <= 0) and the fit's data range.

A fit knows the box of I, C and K its rows spanned (``FitResult.data_range``).  :func:`domain_problems`
gives, per point, why the fitted law should not be used there: a singularity of the law with the fitted
parameters (:meth:`rheology.law_registry.Law.problems`, e.g. Mandal's I_c >= 1), or a point outside the
fitted range ("I = 0.001 below the fitted range 0.01-0.3").  :func:`singularity_notes` looks for the
law's singularities along each fitted series from the smallest I of the data to :data:`REACH` times the
largest, the rates a banded continuum solve visits, so that the fit's report says where they are.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

#: How far past the largest I of the data a fit's singularities are looked for: a shear band's local
#: inertial number is several times the cell's mean, and the continuum evaluates the law there.
REACH = 10.0
_RELATIVE = 1e-3  # a point this close to an end of the range (relative) is inside it: I, C, K are measured


def _fmt(value: float) -> str:
    return f"{value:.3g}"


def range_problems(data_range: dict, table: pd.DataFrame) -> np.ndarray:
    """Per row, the coordinates (I, C, K) outside `data_range`, as text ('' when inside or unknown)."""
    out = np.full(len(table), "", dtype=object)
    for name in ("I", "C", "K"):
        if name not in data_range:
            continue
        low, high = data_range[name]
        value = table[name].to_numpy(float)
        below = value < low - _RELATIVE * abs(low)
        above = value > high + _RELATIVE * abs(high)
        where = f"the fitted range {_fmt(low)}-{_fmt(high)}"
        for i in np.flatnonzero(below | above):
            text = f"{name} = {_fmt(value[i])} {'below' if below[i] else 'above'} {where}"
            out[i] = f"{out[i]}; {text}" if out[i] else text
    return out


def _inputs(law, table: pd.DataFrame) -> dict:
    missing = [k for k in law.extra_inputs if k not in table.columns]
    if missing:
        raise ValueError(f"law '{law.name}' needs the column(s) {missing} to check its domain")
    return {k: table[k].to_numpy(float) for k in law.extra_inputs}


def domain_problems(fit, table: pd.DataFrame) -> pd.Series:
    """Per row of `table`, why `fit` should not be used there: the law's own problems with the fitted
    parameters, then the coordinates outside the fit's data range; '' where neither."""
    law = fit._law()
    I, C, K = (table[c].to_numpy(float) for c in ("I", "C", "K"))
    own = law.problems(I, C, K, **_inputs(law, table), **fit.params) if len(table) else np.array([], dtype=object)
    ranges = range_problems(fit.data_range or {}, table)
    joined = [f"{a}; {b}" if a and b else a or b for a, b in zip(own, ranges)]
    return pd.Series(joined, index=table.index, dtype=object, name="domain")


def singularity_notes(law, params: dict, table: pd.DataFrame, *, reach: float = REACH, points: int = 41) -> list[str]:
    """Where `law` with `params` stops being a friction law along the series of `table` (one line each,
    the lowest such I first): 'WARNING: ...' when rows of the data are affected, a note when the problem
    starts between the data's largest I and `reach` times it."""
    if not len(table):
        return []
    I = table["I"].to_numpy(float)
    C, K = table["C"].to_numpy(float), table["K"].to_numpy(float)
    extra = _inputs(law, table)
    at_rows = law.problems(I, C, K, **extra, **params)
    out = []
    bad = at_rows != ""
    if bad.any():
        first = np.flatnonzero(bad)[0]
        out.append(f"WARNING: the fitted law is not defined at {int(bad.sum())} of the {len(I)} rows fitted, "
                   f"e.g. I = {_fmt(I[first])}, C = {_fmt(C[first])}, K = {_fmt(K[first])}: {at_rows[first]}")
    grid = np.geomspace(I.min(), reach * I.max(), points)
    keys = np.column_stack([C, K, *extra.values()]) if extra else np.column_stack([C, K])
    series, index = np.unique(keys, axis=0, return_index=True)
    first_bad = None
    for row in index:
        sub = {k: np.full(points, v[row]) for k, v in extra.items()}
        reasons = law.problems(grid, np.full(points, C[row]), np.full(points, K[row]), **sub, **params)
        hit = np.flatnonzero(reasons != "")
        if hit.size and (first_bad is None or grid[hit[0]] < first_bad[0]):
            first_bad = (grid[hit[0]], C[row], K[row], reasons[hit[0]])
    if first_bad is not None and first_bad[0] > I.max():
        I_bad, C_bad, K_bad, reason = first_bad
        out.append(f"WARNING: the fitted law becomes singular at I = {_fmt(I_bad)} (C = {_fmt(C_bad)}, "
                   f"K = {_fmt(K_bad)}: {reason}), {I_bad / I.max():.2g} times the largest I of the data "
                   f"({_fmt(I.max())}): a continuum solve with a shear band reaches such rates and fails there")
    return out


__all__ = ["domain_problems", "range_problems", "singularity_notes", "REACH"]
