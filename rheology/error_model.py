"""Error models of a fit: the statistical error bars of the table plus a systematic floor, and the
information criteria computed from the likelihood they define.

    sigma_i^2 = mu_err_i^2 + s^2                  kind "absolute" (s in units of mu)
    sigma_i^2 = mu_err_i^2 + (f mu_model,i)^2     kind "relative" (f a fraction of mu, the default)
    sigma_i^2 = mu_err_i^2                        kind "none" (the table's bars taken at face value)

    -2 ln L = sum_i [ r_i^2/sigma_i^2 + ln(2 pi sigma_i^2) ],   r_i = mu_model,i - mu_i

The floor is either fixed by the user (``ErrorModel("relative", 0.02)``) or fitted by maximum likelihood
jointly with the law's parameters (``floor=None``).  Without the log term the floor would run to infinity;
with it the fit is the ML one, biased low by about p/N like any ML variance (docs/equations.rst, S1).
A table without mu_err has sigma_i = s (ordinary least squares with the ML variance) or f mu_model,i.

An error bar that the DEM flags as not converged is a lower bound, not a weight: the additive floor
covers it, so such rows need no special treatment once the floor is fitted.

AIC = -2 ln L + 2 k, AICc = AIC + 2 k (k + 1)/(n - k - 1), BIC = -2 ln L + k ln n, with k the law's free
parameters plus one when the floor is fitted, from the same ln L for every error model (not lmfit's
N ln(chi2/N) form, which silently profiles one overall scale of the bars).  Akaike weights use AICc.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize_scalar

KINDS = ("relative", "absolute", "none")
FLOOR_MAX = {"relative": 1.0, "absolute": 10.0}  # upper fitting bounds: 100 % of mu, or 10 in units of mu
FLOOR_START = {"relative": 0.02, "absolute": 0.01}
_TINY = 1e-12  # relative lower bound of a variance when the table has no mu_err


@dataclass(frozen=True)
class ErrorModel:
    """How the residuals of a fit are weighted: `kind` in KINDS, and `floor` fixed (a number) or fitted
    (None).  A floor of kind "none" is meaningless and must be left None."""

    kind: str = "relative"
    floor: float | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"error model kind '{self.kind}' is unknown; allowed: {list(KINDS)}")
        if self.floor is not None:
            floor = float(self.floor)
            if not np.isfinite(floor) or floor < 0:
                raise ValueError(f"error floor = {self.floor!r} is out of range; allowed: floor >= 0")
            if self.kind == "none" and floor != 0:
                raise ValueError("an error model of kind 'none' has no floor; use kind 'relative' or 'absolute'")
            object.__setattr__(self, "floor", floor)

    @property
    def fitted(self) -> bool:
        """True when the floor is a parameter of the fit."""
        return self.kind != "none" and self.floor is None

    def variance(self, mu_err, mu_model, floor: float) -> np.ndarray:
        """sigma_i^2 for stat errors `mu_err` (None: no bars), model values and a floor value.

        Parameters
        ----------
        mu_err : array_like or None
            The table's error bars.
        mu_model : array_like
            The law's values (the relative floor scales them).
        floor : float
            f (relative) or s (absolute).

        Returns
        -------
        numpy.ndarray
            sigma_i^2 = mu_err_i^2 + (f mu_model,i)^2, or + s^2, or mu_err_i^2 alone.
        """
        stat = 0.0 if mu_err is None else np.square(mu_err)
        if self.kind == "none":
            if mu_err is None:
                raise ValueError("an error model of kind 'none' needs the table's mu_err column; "
                                 "use kind 'absolute' (least squares with the ML variance) or 'relative'")
            return np.broadcast_to(stat, np.shape(mu_model)).astype(float)
        mu_model = np.asarray(mu_model, dtype=float)
        extra = np.full(mu_model.shape, floor**2) if self.kind == "absolute" else (floor * mu_model) ** 2
        return stat + extra

    def check(self, has_errors: bool) -> None:
        """Raise when this model cannot weight a table with (or without) mu_err."""
        if has_errors:
            return
        if self.kind == "none":
            self.variance(None, np.zeros(1), 0.0)
        if self.floor == 0:
            raise ValueError("a floor of 0 on a table without mu_err gives zero error bars; "
                             "fit the floor (floor=None) or give floor > 0")

    def describe(self, floor=None, *, fitted=None) -> str:
        """One line, e.g. 'sigma^2 = mu_err^2 + (f mu)^2, f = 0.031 (fitted)'; `fitted` overrides how the
        floor is said to have been set (a fit result's model has its fitted floor fixed)."""
        if self.kind == "none":
            return "sigma = mu_err (the table's error bars, no floor)"
        form = "(f mu)^2" if self.kind == "relative" else "s^2"
        symbol = "f" if self.kind == "relative" else "s"
        value = self.floor if floor is None else floor
        how = "fitted" if (self.fitted if fitted is None else fitted) else "fixed"
        shown = "" if value is None else f", {symbol} = {value:.3g}"
        return f"sigma^2 = mu_err^2 + {form}{shown} ({how})"

    def label(self) -> str:
        """A short name: 'relative floor fitted', 'relative floor 2 %', 'stat errors only'."""
        if self.kind == "none":
            return "stat errors only"
        if self.fitted:
            return f"{self.kind} floor fitted"
        return f"relative floor {100 * self.floor:g} %" if self.kind == "relative" else f"absolute floor {self.floor:g}"


DEFAULT_ERROR_MODEL = ErrorModel()


def variance_floor(mu_err, mu) -> float:
    """A positive lower bound of sigma^2 for the log term: the smallest mu_err^2, else a tiny share of mu^2."""
    if mu_err is not None:
        return float(np.min(np.square(mu_err)))
    return float(_TINY * max(np.median(np.square(mu)), 1e-300))


def neg2_log_likelihood(residual, variance) -> float:
    """-2 ln L = sum[r^2/sigma^2 + ln(2 pi sigma^2)] for Gaussian residuals.

    Parameters
    ----------
    residual : array_like
        r_i = mu_model,i - mu_i.
    variance : array_like
        sigma_i^2 (> 0).

    Returns
    -------
    float
        -2 ln L.

    Examples
    --------
    >>> import math
    >>> round(neg2_log_likelihood([0.0], [1.0 / (2 * math.pi)]), 12)
    0.0
    """
    residual = np.asarray(residual, dtype=float)
    variance = np.asarray(variance, dtype=float)
    return float(np.sum(residual**2 / variance + np.log(2.0 * np.pi * variance)))


def information_criteria(neg2lnl: float, k: int, n: int) -> dict[str, float]:
    """aic, aicc and bic from -2 ln L, k estimated quantities and n rows; aicc is inf when n <= k + 1.

    Parameters
    ----------
    neg2lnl : float
        -2 ln L at the optimum.
    k : int
        Estimated quantities (the floor included when fitted).
    n : int
        Rows.

    Returns
    -------
    dict
        ``aic`` = -2 ln L + 2k, ``aicc`` = aic + 2k(k+1)/(n-k-1), ``bic`` = -2 ln L + k ln n.

    Examples
    --------
    >>> information_criteria(10.0, 2, 10)["aicc"]
    15.714285714285714
    """
    aic = neg2lnl + 2.0 * k
    aicc = aic + 2.0 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else float("inf")
    return {"aic": float(aic), "aicc": float(aicc), "bic": float(neg2lnl + k * np.log(n))}


def akaike_weights(criterion: ArrayLike) -> np.ndarray:
    """w_i = exp(-Delta_i/2) / sum_j exp(-Delta_j/2), Delta_i = AICc_i - min AICc (Burnham & Anderson 2002).

    A law with an infinite criterion gets weight 0; all infinite gives NaN."""
    criterion = np.asarray(criterion, dtype=float)
    finite = np.isfinite(criterion)
    if not finite.any():
        return np.full(criterion.shape, np.nan)
    rel = np.where(finite, np.exp(-0.5 * (np.where(finite, criterion, 0.0) - criterion[finite].min())), 0.0)
    return rel / rel.sum()


def regime_floor(residual, mu_err, mu_model, *, upper=FLOOR_MAX["relative"]) -> float:
    """The ML relative scatter f_R of some rows beyond their stat errors (docs/equations.rst, S4):

        f_R = argmin_{f >= 0} sum_R [ r^2/(e^2 + f^2 mu^2) + ln(e^2 + f^2 mu^2) ],

    r the residuals of a law fitted to all rows, e = mu_err (0 when None), mu the law's values.  Returns
    0 when the stat errors already explain the rows.  Without stat errors this is the rms of r/mu.
    """
    r = np.asarray(residual, dtype=float)
    m = np.abs(np.asarray(mu_model, dtype=float))
    if mu_err is None:
        return float(min(np.sqrt(np.mean((r / m) ** 2)), upper))
    e2 = np.square(np.asarray(mu_err, dtype=float))

    def objective(f):
        v = e2 + (f * m) ** 2
        return float(np.sum(r**2 / v + np.log(v)))

    grid = np.concatenate([[0.0], np.geomspace(1e-4 * upper, upper, 41)])  # a sum of such terms can
    v = e2[None, :] + (grid[:, None] * m[None, :]) ** 2                       # have several minima
    values = np.sum(r[None, :] ** 2 / v + np.log(v), axis=1)
    i = int(np.argmin(values))
    if i == 0:
        return 0.0
    low, high = grid[i - 1], grid[min(i + 1, len(grid) - 1)]
    best = minimize_scalar(objective, bounds=(low, high), method="bounded", options={"xatol": 1e-7})
    return float(best.x) if best.fun <= values[i] else float(grid[i])


__all__ = ["ErrorModel", "DEFAULT_ERROR_MODEL", "KINDS", "neg2_log_likelihood", "information_criteria",
           "akaike_weights", "regime_floor", "variance_floor"]
