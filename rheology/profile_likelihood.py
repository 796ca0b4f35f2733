"""Profile-likelihood intervals of a fitted law's parameters (as lmfit's ``conf_interval``, beside the
bootstrap of :mod:`rheology.bootstrap`).

For a free parameter theta_j the profile log-likelihood is the maximum of ln L over the other free
parameters (and the fitted floor) with theta_j held fixed,

    ln L_p(theta_j) = max_{theta_-j} ln L(theta_j, theta_-j),

and the interval at level 1 - alpha is where the deviance stays below the chi-square quantile of one degree
of freedom (Wilks' theorem; Venzon & Moolgavkar, Appl. Statist. 37, 87 (1988)):

    D(theta_j) = 2 [ln L_max - ln L_p(theta_j)] <= chi^2_{1, 1-alpha}   (3.84 at 95 %).

Unlike the standard error of the curvature at the optimum it follows a likelihood that is not quadratic
(a parameter near a bound, a skewed one); an end that reaches the parameter's bound before the deviance
crosses the quantile is reported as that bound, flagged open.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.optimize import brentq
from scipy.stats import chi2

from .error_model import ErrorModel

MAX_DOUBLINGS = 12  # steps of doubling length searched on each side before the end is called open


@dataclass(frozen=True)
class ProfileIntervals:
    """Each free parameter's profile-likelihood interval at `level`."""

    law: str
    level: float
    best: dict  # name -> fitted value
    intervals: dict  # name -> (low, high)
    open_ends: dict = field(default_factory=dict)  # name -> ("low" and/or "high"): the end is the bound
    evaluations: int = 0  # refits made

    def to_dict(self) -> dict:
        return {"law": self.law, "level": self.level, "best": dict(self.best),
                "intervals": {k: [float(lo), float(hi)] for k, (lo, hi) in self.intervals.items()},
                "open_ends": {k: list(v) for k, v in self.open_ends.items()}, "evaluations": self.evaluations}

    def report(self) -> str:
        lines = [f"[[Profile-likelihood intervals]] ({self.level:.0%}, deviance <= "
                 f"{chi2.ppf(self.level, 1):.2f}, {self.evaluations} refits)"]
        for name, (lo, hi) in self.intervals.items():
            ends = self.open_ends.get(name, ())
            note = f"  (open at the {' and '.join(ends)} bound)" if ends else ""
            lines.append(f"    {name:<10} {self.best[name]:.6g}  [{lo:.6g}, {hi:.6g}]{note}")
        return "\n".join(lines)


def profile_intervals(table: pd.DataFrame, fit, *, level: float = 0.95, names=None) -> ProfileIntervals:
    """The profile-likelihood interval of each free parameter of `fit` (a rheology.fit.FitResult) on the
    rows `table` it was fitted to (module docstring).

    Parameters
    ----------
    table : pandas.DataFrame
        The rows of the fit.
    fit : FitResult
        A successful fit (its floor is refitted at every point when it was fitted).
    level : float
        Confidence level in (0, 1).
    names : sequence of str, optional
        The parameters to profile (default: every free one).

    Returns
    -------
    ProfileIntervals
    """
    from .fit import fit_law

    if not 0 < level < 1:
        raise ValueError(f"level = {level!r} is out of range; allowed: 0 < level < 1")
    if not fit.success or not math.isfinite(fit.loglike):
        raise ValueError(f"profile intervals need a successful fit with a likelihood; {fit.law}: {fit.message!r}")
    free = [k for k in fit.params if k not in fit.fixed]
    names = free if names is None else list(names)
    unknown = [k for k in names if k not in free]
    if unknown:
        raise ValueError(f"names {unknown} are not free parameters of the fit; allowed: {free}")
    threshold = chi2.ppf(level, 1)
    floor = None if fit.floor_fitted or fit.error_model == "none" else fit.floor
    model = ErrorModel(fit.error_model, floor)
    held = {k: fit.params[k] for k in fit.fixed}
    law = fit.law_object if fit.law_object is not None else fit.law
    count = [0]

    def deviance(name, value):
        count[0] += 1
        start = {k: v for k, v in fit.params.items() if k not in fit.fixed and k != name}
        refit = fit_law(table, law, fixed={**held, name: value}, initial=start, error_model=model)
        if not refit.success or not math.isfinite(refit.loglike):
            return math.nan
        return max(0.0, 2.0 * (fit.loglike - refit.loglike))

    intervals, open_ends = {}, {}
    for name in names:
        best = fit.params[name]
        low_bound, high_bound = fit.bounds.get(name, (-math.inf, math.inf))
        stderr = fit.stderr.get(name)
        step = stderr if stderr and math.isfinite(stderr) and stderr > 0 else max(abs(best) * 0.1, 1e-3)
        ends = []
        for side, bound in ((-1, low_bound), (+1, high_bound)):
            inner, end = best, None
            for doubling in range(MAX_DOUBLINGS):
                trial = best + side * step * 2.0**doubling
                at_bound = (side < 0 and trial <= bound) or (side > 0 and trial >= bound)
                if at_bound:
                    trial = bound
                d = deviance(name, trial)
                if math.isfinite(d) and d >= threshold:
                    end = brentq(lambda x, name=name: deviance(name, x) - threshold,
                                 min(inner, trial), max(inner, trial), xtol=1e-6 * max(abs(best), step), maxiter=50)
                    break
                if at_bound:
                    end = bound
                    open_ends.setdefault(name, []).append("low" if side < 0 else "high")
                    break
                inner = trial
            if end is None:  # no crossing within the search: open at the farthest point tried
                end = inner
                open_ends.setdefault(name, []).append("low" if side < 0 else "high")
            ends.append(float(end))
        intervals[name] = (ends[0], ends[1])
    return ProfileIntervals(fit.law, float(level), {k: float(fit.params[k]) for k in names}, intervals,
                            {k: tuple(v) for k, v in open_ends.items()}, count[0])


def deviance_at(table: pd.DataFrame, fit, name: str, value: float) -> float:
    """D(value) = 2 [ln L_max - ln L_p(value)] of parameter `name` (the quantity the intervals bound)."""
    from .fit import fit_law

    floor = None if fit.floor_fitted or fit.error_model == "none" else fit.floor
    model = ErrorModel(fit.error_model, floor)
    held = {k: fit.params[k] for k in fit.fixed}
    start = {k: v for k, v in fit.params.items() if k not in fit.fixed and k != name}
    refit = fit_law(table, fit.law, fixed={**held, name: value}, initial=start, error_model=model)
    return float(np.maximum(0.0, 2.0 * (fit.loglike - refit.loglike)))
