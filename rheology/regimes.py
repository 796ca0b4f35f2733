"""The statistics behind the seed's regime statements (ESI section 3), on one table.

- :func:`regime_masks`: the cohesive-strength regime I < I_1 and the cohesive-energy regime I >= I_1
  (ESI eqs 6-7), rows with C > 0 only: a C = 0 row tests no cohesive correction.  With an interval of
  I_1 (`I_1_high`), the rows inside it belong to neither regime: I_1's uncertainty is carried into the
  split, and a row on a grid column next to I_1 does not change regime between resamples.
- :func:`regime_floors`: a law's extra relative scatter f_R in each regime beyond the stat errors
  (:func:`rheology.error_model.regime_floor`), from the residuals of the law fitted to all rows.
- :func:`weakening_slope`: d mu/d ln I of the data at the highest C that has >= 3 inertial numbers below
  I_1 at the main softness (shear-induced weakening, ESI 3.1 and 3.3), a straight line weighted by the
  stat errors (times the replica check's factor): a model-free slope, no law-misfit floor.
- :func:`softness_exponent`: beta in g - 1 proportional to C K^beta, from Macaulay's law with K^(1/2)
  replaced by K_ref^(1/2) (K/K_ref)^beta (equal to it at beta = 1/2): Macaulay's law, Mandal's and Roy's
  put the cohesion in through C K^(1/2) (or not at all: Roy's (1 + aC), Gu's C-only term, beta = 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .error_model import regime_floor
from .fit import fit_law
from .fit_result import FitResult
from .law_registry import Law, Parameter
from .laws import LAWS, guess_base, mu_d
from .selection import distinct_runs, imposed, main_softness

STRENGTH, ENERGY = "strength", "energy"
REGIMES = (STRENGTH, ENERGY)
MIN_REGIME_ROWS = 3  # distinct runs in a regime below which its floor is not evaluated


def regime_masks(table: pd.DataFrame, I_1: float, I_1_high: float | None = None) -> dict:
    """regime -> boolean mask of the cohesive rows (C > 0) on each side of I_1; with `I_1_high`, the
    strength regime is I < I_1 and the energy regime I > I_1_high (the interval [I_1, I_1_high] of the
    crossover holds neither)."""
    I, C = table["I"].to_numpy(float), table["C"].to_numpy(float)
    if I_1_high is None:
        return {STRENGTH: (C > 0) & (I < I_1), ENERGY: (C > 0) & (I >= I_1)}
    return {STRENGTH: (C > 0) & (I < I_1), ENERGY: (C > 0) & (I > I_1_high)}


def regime_floors(fit: FitResult, table: pd.DataFrame, I_1: float, *, min_rows=MIN_REGIME_ROWS,
                  I_1_high: float | None = None) -> dict:
    """regime -> f_R of `fit` in that regime, or None when it holds fewer than `min_rows` distinct runs
    (the split of :func:`regime_masks`)."""
    model = fit.predict(table)
    r = model - table["mu"].to_numpy(float)
    err = table["mu_err"].to_numpy(float) if "mu_err" in table.columns else None
    out = {}
    for regime, mask in regime_masks(table, I_1, I_1_high).items():
        if distinct_runs(table[mask]) < min_rows:
            out[regime] = None
            continue
        out[regime] = regime_floor(r[mask], None if err is None else err[mask], model[mask])
    return out


@dataclass(frozen=True)
class Slope:
    """A weighted straight line mu = a + slope ln I through one series."""

    C: float
    K: float
    slope: float
    slope_err: float
    n: int  # distinct inertial numbers
    I_range: tuple


def weakening_slope(table: pd.DataFrame, I_1: float, *, error_scale: float = 1.0, min_points=3, C=None,
                    K=None) -> Slope | None:
    """d mu/d ln I below I_1 at the highest C with >= `min_points` distinct imposed I there, at the main
    softness; weights 1/(s mu_err)^2, the stat errors times `error_scale` s (the replica check's factor,
    :mod:`rheology.replicas`), equal weights without mu_err.  None when no cohesion number qualifies.
    `C` and `K` (e.g. those chosen on the full data, for a bootstrap
    resample) fix the series instead: None when it has fewer than `min_points` I below I_1."""
    K_main = main_softness(table) if K is None else K
    K_all, C_all, I_imp = imposed(table, "K"), imposed(table, "C"), imposed(table, "I")
    low = (np.isclose(K_all, K_main)) & (C_all > 0) & (table["I"].to_numpy(float) < I_1)
    candidates = sorted(set(C_all[low]), reverse=True) if C is None else [C]
    for c in candidates:
        rows = low & np.isclose(C_all, c)
        if len(set(I_imp[rows])) < min_points:
            continue
        sub = table[rows]
        x = np.log(sub["I"].to_numpy(float))
        y = sub["mu"].to_numpy(float)
        w = (1.0 / (error_scale * sub["mu_err"].to_numpy(float)) ** 2 if "mu_err" in sub.columns
             else np.ones(len(sub)))
        X = np.column_stack([np.ones_like(x), x])
        cov = np.linalg.inv(X.T @ (w[:, None] * X))
        coef = cov @ X.T @ (w * y)
        return Slope(float(c), K_main, float(coef[1]), float(np.sqrt(cov[1, 1])), len(set(I_imp[rows])),
                     (float(np.exp(x.min())), float(np.exp(x.max()))))
    return None


def softness_law(K_ref: float) -> Law:
    """Macaulay's law with the softness exponent free: g = 1 + b C K_ref^(1/2) (K/K_ref)^beta/(I + I_1)."""
    base = LAWS["macaulay"]

    def function(I, C, K, *, mu_s, mu_2, I_0, b, I_1, beta):
        I, C, K = (np.asarray(v, dtype=float) for v in (I, C, K))
        g = 1.0 + b * C * np.sqrt(K_ref) * (K / K_ref) ** beta / (I + I_1)
        return mu_d(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0) * g

    specs = base.parameter_specs + (Parameter("beta", 0.5, (-2.0, 3.0), "1/2 is Macaulay's law"),)
    return Law(name="macaulay_softness", function=function, derivative=None, parameter_specs=specs,
               equation=f"Macaulay's law with C K^(1/2) -> C K_ref^(1/2) (K/K_ref)^beta, K_ref = {K_ref:g}",
               citation="this project (the K-collapse test)", dry_guess=guess_base)


def softness_exponent(table: pd.DataFrame, *, error_model=None, initial=None, tol=None) -> FitResult | None:
    """The fit of :func:`softness_law` (K_ref = the main softness), or None when the cohesive rows have
    fewer than two softnesses (beta is not defined by one)."""
    cohesive = table["C"].to_numpy(float) > 0
    if len(set(imposed(table, "K")[cohesive])) < 2:
        return None
    law = softness_law(main_softness(table))
    start = dict(initial or {})
    return fit_law(table, law, error_model=error_model, initial=start or None, tol=tol)


__all__ = ["regime_masks", "regime_floors", "weakening_slope", "softness_law", "softness_exponent", "Slope",
           "STRENGTH", "ENERGY", "REGIMES", "MIN_REGIME_ROWS"]
