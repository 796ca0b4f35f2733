"""The seed's figure-1 analysis: the friction enhancement g = mu/mu_d and its slope a(I) = dg/dC.

At fixed softness K, Macaulay's law (ESI eq. 5) gives g = 1 + a(I) C with a(I) = b K^(1/2)/(I + I_1).
So for each inertial number a straight line through g(C = 0) = 1 gives a(I), and a fit of a(I) gives b
and I_1 independently of the full law fit.
"""
from __future__ import annotations

from dataclasses import dataclass

import lmfit
import numpy as np
import pandas as pd

from .laws import LAWS, mu_d
from .table import validate_table


def fit_base_law(table: pd.DataFrame) -> dict:
    """mu_d(I) = mu_s + (mu_2 - mu_s)/(1 + I_0/I) fitted to the non-cohesive rows (C = 0) of `table`."""
    dry = table[table["C"] == 0]
    if dry["I"].nunique() < 3:
        raise ValueError(
            f"the figure-1 analysis needs non-cohesive rows (C = 0) at >= 3 distinct I to fit mu_d(I); "
            f"found {dry['I'].nunique()}"
        )
    specs = LAWS["macaulay"].parameter_specs[:3]
    params = lmfit.Parameters()
    for p in specs:
        params.add(p.name, value=p.default, min=p.bounds[0], max=p.bounds[1])
    I, mu = dry["I"].to_numpy(float), dry["mu"].to_numpy(float)
    out = lmfit.minimize(lambda q: mu_d(I, **q.valuesdict()) - mu, params, nan_policy="raise")
    return {k: float(v) for k, v in out.params.valuesdict().items()}


def group_inertial_number(table: pd.DataFrame) -> pd.Series:
    """The inertial number that groups rows into one flow curve: I_imposed when present, else I."""
    return table["I_imposed"] if "I_imposed" in table.columns else table["I"]


@dataclass
class SlopeFit:
    """a(I) = b K^(1/2)/(I + I_1) fitted to the slopes of g(C)."""

    K: float
    b: float
    b_err: float | None
    I_1: float
    I_1_err: float | None
    r_squared: float
    slopes: pd.DataFrame  # columns I, a, a_err, n

    def a(self, I):
        return self.b * np.sqrt(self.K) / (np.asarray(I, dtype=float) + self.I_1)


def cohesion_slopes(table: pd.DataFrame, base: dict) -> pd.DataFrame:
    """For each inertial number, a = dg/dC from the least-squares line g = 1 + a C (ESI figure 1).

    g = mu/mu_d(I) with mu_d given by `base`; rows with C = 0 constrain nothing and are left out of the
    slope.  Returns I (the group's mean measured I), a, its standard error a_err, and n (rows used).
    """
    rows = []
    for I_group, group in table.groupby(group_inertial_number(table)):
        wet = group[group["C"] > 0]
        if len(wet) < 2:
            continue
        C = wet["C"].to_numpy(float)
        g = wet["mu"].to_numpy(float) / mu_d(wet["I"].to_numpy(float), **base)
        a = float(np.sum(C * (g - 1.0)) / np.sum(C**2))
        resid = g - 1.0 - a * C
        a_err = float(np.sqrt(np.sum(resid**2) / (len(C) - 1) / np.sum(C**2)))
        rows.append({"I": float(group["I"].mean()), "I_group": float(I_group), "a": a, "a_err": a_err,
                     "n": len(C)})
    return pd.DataFrame(rows, columns=["I", "I_group", "a", "a_err", "n"])


def fit_cohesion_slopes(table: pd.DataFrame, *, K=None) -> SlopeFit:
    """The whole figure-1 analysis at one softness: mu_d from C = 0, a(I) per I, then b and I_1 with R^2.

    `K` selects the rows (default: the table's most common K).
    """
    table = validate_table(table)
    if K is None:
        K = float(table["K"].mode().iloc[0])
    at_K = table[np.isclose(table["K"], K, rtol=1e-9)]
    if at_K.empty:
        raise ValueError(f"K = {K} matches no row; the table has K in {sorted(table['K'].unique())}")
    slopes = cohesion_slopes(at_K, fit_base_law(at_K))
    if len(slopes) < 3:
        raise ValueError(f"the slope fit needs >= 3 inertial numbers with >= 2 cohesive rows each at K = {K}; "
                         f"found {len(slopes)}")
    params = lmfit.Parameters()
    params.add("b", value=1.0, min=0.0)
    params.add("I_1", value=0.02, min=1e-6)
    I, a, a_err = (slopes[c].to_numpy(float) for c in ("I", "a", "a_err"))
    weight = 1.0 / np.where(a_err > 0, a_err, np.max(a_err[a_err > 0], initial=1.0))
    model = lambda q: q["b"] * np.sqrt(K) / (I + q["I_1"])  # noqa: E731
    out = lmfit.minimize(lambda q: (model(q) - a) * weight, params, nan_policy="raise")
    ss_res = np.sum((model(out.params) - a) ** 2)
    ss_tot = np.sum((a - a.mean()) ** 2)
    return SlopeFit(K=K, b=float(out.params["b"].value), b_err=out.params["b"].stderr,
                    I_1=float(out.params["I_1"].value), I_1_err=out.params["I_1"].stderr,
                    r_squared=float(1.0 - ss_res / ss_tot), slopes=slopes)
