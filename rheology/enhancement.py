"""The seed's figure-1 analysis: the friction enhancement g = mu/mu_d and its slope a(I) = dg/dC.

At fixed softness K, Macaulay's law (ESI eq. 5) gives g = 1 + a(I) C with a(I) = b K^(1/2)/(I + I_1).
So mu_d(I) is fitted to the rows with C = 0, g = mu/mu_d(I) is formed for the cohesive rows, a straight
line through g(C = 0) = 1 gives a(I) for each inertial number (one cohesive C suffices, so that the rows
at I <= 0.02 cover the low-I plateau), and a fit of a(I) gives b and I_1 independently of the full law
fit.  Every step is weighted: sigma_i^2 = (s mu_err_i)^2 + (f mu_i)^2, so sigma_g = sigma/mu_d, and
a_err = (sum C^2/sigma_g^2)^(-1/2) plus the error of mu_d that a whole I group shares
(:func:`cohesion_slopes`).  :func:`figure_one` is the one method both reports use (`cohesive dataset`
and `cohesive verify`): the block errors alone (f = 0), scaled by s = the replica check's factor
(:mod:`rheology.replicas`: 1 when the seed-to-seed scatter validates them); a law-misfit floor f serves
the ranking of laws, never a model-free quantity.  g(C) at fixed I need not be a line: each I group with
>= 2 cohesive C also gets the reduced chi-square of its line and the exponent n of g - 1 = A C^n (the
curvature; n = 1 is the line).  The errors of different I groups through mu_d are correlated, which
the a(I) fit ignores; the bootstrap over runs (`cohesive verify`) gives the intervals to trust.

:func:`reconcile` compares (b, I_1) of figure 1 with the full Macaulay fit's and, when their intervals do
not overlap, finds why by refitting Macaulay's law on figure 1's rows, then with figure 1's mu_d held.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import lmfit
import numpy as np
import pandas as pd

from .fit import fit_law
from .fit_result import FitResult
from .laws import LAWS, mu_d
from .selection import imposed, main_softness
from .table import validate_table

BASE = ("mu_s", "mu_2", "I_0")


def _sigma(table: pd.DataFrame, floor: float, error_scale: float = 1.0) -> np.ndarray:
    """sigma_i from mu_err (when present, times `error_scale`) and a relative floor on the measured mu; 1
    for neither."""
    mu = table["mu"].to_numpy(float)
    err = error_scale * (table["mu_err"].to_numpy(float) if "mu_err" in table.columns else np.zeros_like(mu))
    sigma = np.sqrt(err**2 + (floor * mu) ** 2)
    return sigma if np.all(sigma > 0) else np.ones_like(mu)


def fit_base_law(table: pd.DataFrame, *, floor: float = 0.0) -> dict[str, float]:
    """mu_d(I) = mu_s + (mu_2 - mu_s)/(1 + I_0/I) fitted (weighted) to the non-cohesive rows of `table`."""
    return _base_fit(table, floor)[0]


def _base_fit(table: pd.DataFrame, floor: float, error_scale: float = 1.0):
    """(parameters, their covariance or None) of :func:`fit_base_law`."""
    dry = table[table["C"] == 0]
    if len(set(imposed(dry, "I"))) < 3:
        raise ValueError(
            f"the figure-1 analysis needs non-cohesive rows (C = 0) at >= 3 distinct I to fit mu_d(I); "
            f"found {len(set(imposed(dry, 'I')))}"
        )
    params = lmfit.Parameters()
    for p in LAWS["macaulay"].parameter_specs[:3]:
        lo, hi = p.bounds
        inside = float(np.clip(p.default, lo + 1e-3 * (hi - lo), hi - 1e-3 * (hi - lo)))
        params.add(p.name, value=inside, min=lo, max=hi)
    I, mu, sigma = dry["I"].to_numpy(float), dry["mu"].to_numpy(float), _sigma(dry, floor, error_scale)
    with np.errstate(invalid="ignore", divide="ignore"):  # lmfit's correlations of a singular covariance
        out = lmfit.minimize(lambda q: (mu_d(I, **q.valuesdict()) - mu) / sigma, params, method="least_squares",
                             nan_policy="raise", scale_covar=False)
    covar = out.covar if out.covar is not None and out.nvarys == 3 and np.all(np.isfinite(out.covar)) else None
    return {k: float(v) for k, v in out.params.valuesdict().items()}, covar


def _base_variance(I, base, covar) -> np.ndarray:
    """Relative variance of mu_d(I) from the covariance of its parameters (mu_s, mu_2, I_0), linearised."""
    if covar is None:
        return np.zeros_like(I)
    x = I / (I + base["I_0"])
    jac = np.column_stack([1 - x, x, -(base["mu_2"] - base["mu_s"]) * I / (I + base["I_0"]) ** 2])
    return np.einsum("ij,jk,ik->i", jac, covar, jac) / mu_d(I, **base) ** 2


def group_inertial_number(table: pd.DataFrame) -> pd.Series:
    """The inertial number that groups rows into one flow curve: I_imposed when present, else I."""
    return pd.Series(imposed(table, "I"), index=table.index)


@dataclass
class SlopeFit:
    """a(I) = b K^(1/2)/(I + I_1) fitted to the slopes of g(C)."""

    K: float
    b: float
    b_err: float | None
    I_1: float
    I_1_err: float | None
    r_squared: float
    slopes: pd.DataFrame  # columns I, I_group, a, a_err, n, line_redchi, n_C, n_C_err
    base: dict = field(default_factory=dict)  # the mu_d parameters used for g
    floor: float = 0.0
    redchi: float = float("nan")  # of the a(I) fit, with the a_err above
    intervals: dict = field(default_factory=dict)  # b, I_1 -> bootstrap interval, when run
    error_scale: float = 1.0  # the factor on mu_err (the replica check's)
    replicas: object = None  # the rheology.replicas.ReplicaCheck behind error_scale, when figure_one made it

    def a(self, I):
        return self.b * np.sqrt(self.K) / (np.asarray(I, dtype=float) + self.I_1)


def _power_law(C, g, sigma_g):
    """(n, n_err) of g - 1 = A C^n weighted by sigma_g (the curvature of g(C)); NaN when it cannot be fitted."""
    from scipy.optimize import curve_fit

    y = g - 1.0
    if np.any(y <= 0):
        return float("nan"), float("nan")
    try:
        (A, n), cov = curve_fit(lambda c, A, n: A * c**n, C, y, p0=(float(np.mean(y / C)), 1.0), sigma=sigma_g,
                                absolute_sigma=True, maxfev=2000)
    except (RuntimeError, ValueError):
        return float("nan"), float("nan")
    err = float(np.sqrt(cov[1, 1])) if np.all(np.isfinite(cov)) else float("nan")
    return float(n), err


def cohesion_slopes(table: pd.DataFrame, base: dict, *, floor: float = 0.0, base_covar=None,
                    error_scale: float = 1.0, curvature: bool = True) -> pd.DataFrame:
    """For each inertial number, a = dg/dC from the weighted line g = 1 + a C (ESI figure 1), over >= 1
    cohesive C (the line passes through g(0) = 1); rows with C = 0 constrain nothing.  Returns I (the
    group's mean measured I), I_group, a, a_err, n (cohesive rows used), and for groups with >= 2
    distinct cohesive C the line's reduced chi-square (line_redchi) and the exponent n_C (+- n_C_err) of
    g - 1 = A C^n (NaN otherwise, or with `curvature` False: a bootstrap resample does not need them).

    a_err adds to the line's own error the error of mu_d shared by the whole group (from `base_covar`,
    the covariance of mu_d's parameters): a relative error d of mu_d moves every g - 1 by about
    -d (1 + a C), hence a by -d sum w C (1 + a C)/sum w C^2, which dominates where a is small (high I)."""
    rows = []
    for I_group, group in table.groupby(group_inertial_number(table)):
        wet = group["C"] > 0
        if not wet.any():
            continue
        sub = group[wet]
        C = sub["C"].to_numpy(float)
        base_mu = mu_d(sub["I"].to_numpy(float), **base)
        g = sub["mu"].to_numpy(float) / base_mu
        sigma_g = _sigma(sub, floor, error_scale) / base_mu
        w = 1.0 / sigma_g**2
        a = float(np.sum(w * C * (g - 1.0)) / np.sum(w * C**2))
        lever = np.sum(w * C * (1.0 + a * C)) / np.sum(w * C**2)
        shared = float(np.mean(_base_variance(sub["I"].to_numpy(float), base, base_covar)))
        curved = sub["C"].nunique() >= 2
        line_redchi = float(np.sum(w * (g - 1.0 - a * C) ** 2) / (len(C) - 1)) if curved else float("nan")
        n_C, n_C_err = _power_law(C, g, sigma_g) if curved and curvature else (float("nan"), float("nan"))
        rows.append({"I": float(group["I"].mean()), "I_group": float(I_group), "a": a,
                     "a_err": float(np.sqrt(1.0 / np.sum(w * C**2) + lever**2 * shared)), "n": len(C),
                     "line_redchi": line_redchi, "n_C": n_C, "n_C_err": n_C_err})
    return pd.DataFrame(rows, columns=["I", "I_group", "a", "a_err", "n", "line_redchi", "n_C", "n_C_err"])


def fit_cohesion_slopes(table: pd.DataFrame, *, K: float | None = None, floor: float = 0.0,
                        error_scale: float = 1.0, curvature: bool = True) -> SlopeFit:
    """The whole figure-1 analysis at one softness: mu_d from C = 0, a(I) per I, then b and I_1.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows with C = 0 at >= 3 inertial numbers and >= 2 cohesive C at >= 3 inertial numbers.
    K : float, optional
        The softness whose rows are used (default: the main softness,
        :func:`rheology.selection.main_softness`).
    floor : float
        The relative error floor added to mu_err in the weights (0 for the model-free figure 1).
    error_scale : float
        The factor mu_err is multiplied by (the replica check's, :func:`figure_one`).
    curvature : bool
        Fit g - 1 = A C^n per inertial number too (:func:`cohesion_slopes`).

    Returns
    -------
    SlopeFit
        b, I_1 with their errors, R^2, the slopes a(I) and the mu_d used.

    Raises
    ------
    ValueError
        When the rows cannot support the analysis (the message says what is missing).
    """
    table = validate_table(table)
    K = main_softness(table) if K is None else K
    at_K = table[np.isclose(imposed(table, "K"), K, rtol=1e-9)]
    if at_K.empty:
        raise ValueError(f"K = {K} matches no row; the table has K in {sorted(set(imposed(table, 'K')))}")
    base, base_covar = _base_fit(at_K, floor, error_scale)
    slopes = cohesion_slopes(at_K, base, floor=floor, base_covar=base_covar, error_scale=error_scale,
                             curvature=curvature)
    if len(slopes) < 3:
        raise ValueError(f"the slope fit needs >= 3 inertial numbers with a cohesive C each at K = {K:g}; "
                         f"found {len(slopes)}")
    params = lmfit.Parameters()
    params.add("b", value=1.0, min=0.0)
    params.add("I_1", value=0.02, min=1e-6)
    I, a, a_err = (slopes[c].to_numpy(float) for c in ("I", "a", "a_err"))
    model = lambda q: q["b"] * np.sqrt(K) / (I + q["I_1"])  # noqa: E731
    with np.errstate(invalid="ignore", divide="ignore"):
        out = lmfit.minimize(lambda q: (model(q) - a) / a_err, params, method="least_squares", nan_policy="raise",
                             scale_covar=False)
    ss_res = np.sum((model(out.params) - a) ** 2)
    ss_tot = np.sum((a - a.mean()) ** 2)
    return SlopeFit(K=K, b=float(out.params["b"].value), b_err=out.params["b"].stderr,
                    I_1=float(out.params["I_1"].value), I_1_err=out.params["I_1"].stderr,
                    r_squared=float(1.0 - ss_res / ss_tot), slopes=slopes, base=base, floor=float(floor),
                    redchi=float(out.chisqr / max(len(a) - 2, 1)), error_scale=float(error_scale))


def figure_one(table: pd.DataFrame, *, K: float | None = None, error_scale: float | None = None,
               curvature: bool = True) -> SlopeFit:
    """The seed's figure 1 as both reports draw it: :func:`fit_cohesion_slopes` on the block errors alone
    (no law-misfit floor), scaled by the replica check of the same rows (:func:`rheology.replicas.replica_check`).

    Parameters
    ----------
    table : pandas.DataFrame
        The steady homogeneous rows (:func:`rheology.selection.select_rows`).
    K : float, optional
        The softness (default the main one).
    error_scale : float, optional
        The factor on mu_err; default from the replica check of `table` (a bootstrap resample passes the
        data's, since its duplicated runs are no replicas).
    curvature : bool
        Measure the curvature of g(C) per inertial number too.

    Returns
    -------
    SlopeFit
        With ``error_scale`` and ``replicas`` (the check, when made here) set.
    """
    from .replicas import replica_check

    table = validate_table(table)
    replicas = replica_check(table) if error_scale is None else None
    scale = replicas.scale if replicas is not None else float(error_scale)
    fit = fit_cohesion_slopes(table, K=K, floor=0.0, error_scale=scale, curvature=curvature)
    fit.replicas = replicas
    return fit


def energy_exponent(slope_fit: SlopeFit, *, min_groups: int = 4) -> tuple[float, float] | None:
    """(n, n_err) of a(I) = A (I + I_1)^(-n) fitted (weighted by a_err) to all the slopes of figure 1, with
    A, I_1 and n free: n = 1 is the seed's g - 1 = b W in the cohesive-energy regime (ESI eq. 7), n = 0
    an enhancement that does not fall with I.  Fitting I_1 with n (rather than fixing figure 1's I_1)
    keeps a misplaced crossover from biasing n.  None with fewer than `min_groups` inertial numbers."""
    s = slope_fit.slopes
    if len(s) < min_groups:
        return None
    I, a, a_err = (s[c].to_numpy(float) for c in ("I", "a", "a_err"))
    params = lmfit.Parameters()
    params.add("A", value=max(slope_fit.b * np.sqrt(slope_fit.K), 1e-12), min=0.0)
    params.add("I_1", value=max(slope_fit.I_1, 1e-5), min=1e-6, max=10.0)
    params.add("n", value=1.0, min=0.0, max=5.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = lmfit.minimize(lambda q: (q["A"] * (I + q["I_1"]) ** -q["n"] - a) / a_err, params,
                             method="least_squares", nan_policy="raise", scale_covar=False, max_nfev=400)
    # (at n -> 0, I_1 drops out and the solver crawls along a flat valley; n is settled long before)
    err = out.params["n"].stderr
    return float(out.params["n"].value), float("nan") if err is None or not np.isfinite(err) else float(err)


@dataclass
class Reconciliation:
    """Figure 1's (b, I_1) against the full Macaulay fit's, and why they differ if they do."""

    agree: bool
    figure1: dict  # b, I_1 and their intervals
    full: dict  # the same for the full Macaulay fit
    same_rows: dict  # Macaulay's law fitted to figure 1's rows (one softness)
    same_base: dict  # ... and with figure 1's mu_d held fixed
    reason: str


def _interval(point, err, intervals, name):
    if name in intervals and np.all(np.isfinite(intervals[name])):
        return tuple(intervals[name])
    err = 0.0 if err is None or not np.isfinite(err) else float(err)
    return (point - 2 * err, point + 2 * err)


def _inside(value, interval):
    return interval[0] <= value <= interval[1]


def reconcile(slope_fit: SlopeFit, macaulay: FitResult, table: pd.DataFrame, *, error_model=None) -> Reconciliation:
    """Agree when the intervals of b and of I_1 overlap (bootstrap intervals where present, else
    +/- 2 standard errors).  Otherwise the reason is found by two refits of Macaulay's law: on figure
    1's rows only (same softness, same rows): if its (b, I_1) fall in figure 1's intervals, the difference
    comes from the other rows (other softnesses); else with figure 1's mu_d held fixed: if that agrees,
    it comes from fitting mu_d jointly with the cohesive part; else from the weighting (figure 1 weights
    the a(I) of each I group, the full fit every row)."""
    fig = {name: (getattr(slope_fit, name), _interval(getattr(slope_fit, name), getattr(slope_fit, f"{name}_err"),
                                                       slope_fit.intervals, name)) for name in ("b", "I_1")}
    full = {name: (macaulay.params[name], _interval(macaulay.params[name], macaulay.stderr.get(name),
                                                     macaulay.intervals, name)) for name in ("b", "I_1")}
    agree = all(fig[n][1][0] <= full[n][1][1] and full[n][1][0] <= fig[n][1][1] for n in ("b", "I_1"))
    rows = table[np.isclose(imposed(table, "K"), slope_fit.K, rtol=1e-9)]
    start = {k: v for k, v in macaulay.params.items()}
    same_rows = fit_law(rows, "macaulay", error_model=error_model, initial=start)
    same_base = fit_law(rows, "macaulay", error_model=error_model, fixed=dict(slope_fit.base),
                        initial={k: start[k] for k in ("b", "I_1")})
    pick = lambda fit: {n: fit.params[n] for n in ("b", "I_1")}  # noqa: E731
    if agree:
        reason = "the intervals of b and of I_1 overlap"
    elif all(_inside(same_rows.params[n], fig[n][1]) for n in ("b", "I_1")):
        reason = (f"they differ because of the rows: Macaulay's law fitted to figure 1's rows only (K = "
                  f"{slope_fit.K:g}) agrees with figure 1; the rows at the other softnesses move the full fit")
    elif all(_inside(same_base.params[n], fig[n][1]) for n in ("b", "I_1")):
        reason = ("they differ because of the mu_d form: with figure 1's mu_d(I) (fitted to C = 0 only) held "
                  "fixed, Macaulay's law on the same rows agrees; fitted jointly, mu_d absorbs part of the "
                  "cohesive enhancement")
    else:
        reason = ("they differ because of the weighting: on the same rows and with the same mu_d, the full fit "
                  "(every row weighted by its sigma) and figure 1 (one slope a(I) per inertial number, then "
                  "a(I) weighted by its error) still disagree")
    return Reconciliation(agree, fig, full, pick(same_rows), pick(same_base), reason)


__all__ = ["fit_base_law", "cohesion_slopes", "fit_cohesion_slopes", "figure_one", "group_inertial_number", "SlopeFit",
           "energy_exponent", "Reconciliation", "reconcile"]
