"""Laws ranked by prediction: fit on all rows but one group, predict the group, score the held-out error.

An in-sample criterion (AICc) says how well a law fits the rows it was fitted to; when every law misfits
(the residuals along I within a series are correlated, lag-1 about 0.98 on the shipped data), its Akaike
weights are not probabilities.  The question a user asks is whether a law *predicts* a flow it was not
fitted to (docs/equations.rst, S2; the project's statistics notes, section 7).  Three ways of holding out,
each a leave-one-group-out split (scikit-learn's LeaveOneGroupOut):

- ``softness``: one softness K left out (fit two K, predict the third): does the law extrapolate in K?
- ``inertial number``: one imposed I left out: does it interpolate (and, at the ends, extrapolate) in I?
- ``series``: one (C, K) series left out: does it predict a cohesion it has not seen?

Per law and split, on the rows every law predicted, the prediction error is

    e_%    = 100 [mean ((mu_pred - mu)/mu)^2]^(1/2)           (rms relative error, in % of mu)
    e_stat = [mean ((mu_pred - mu)/mu_err)^2]^(1/2)          (rms error in units of the stat error)

and the headline score is e_% averaged over the three splits.  Its 95 % interval comes from a bootstrap
over whole (C, K) series (the rows of a series are correlated) applied to the held-out errors, the same
resamples for every law, so that the difference between two laws has its own (paired) interval.  A law
predicts best when the interval of its difference with every other law lies below zero; otherwise no law
predicts better than the others within the intervals.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .bootstrap import percentile_interval, resample_indices
from .fit import fit_law
from .selection import imposed, series_keys

SCHEMES = ("softness", "inertial number", "series")
LEVEL = 0.95


def holdout_groups(table: pd.DataFrame, scheme: str) -> np.ndarray:
    """The group label of each row for `scheme` (one of SCHEMES)."""
    if scheme == "softness":
        return np.array([f"K = {k:.3g}" for k in imposed(table, "K")], dtype=object)
    if scheme == "inertial number":
        return np.array([f"I = {i:.3g}" for i in imposed(table, "I")], dtype=object)
    if scheme == "series":
        return np.asarray(series_keys(table), dtype=object)
    raise ValueError(f"hold-out scheme '{scheme}' is unknown; allowed: {list(SCHEMES)}")


@dataclass
class HeldOut:
    """Held-out predictions of one split: per law, mu predicted for every row by the fit without its group."""

    scheme: str
    groups: np.ndarray  # group label per row
    predictions: dict  # law -> array (NaN where the fold's fit failed)
    errors: list = field(default_factory=list)  # (group, law, message)


def held_out_predictions(table: pd.DataFrame, laws, scheme: str, *, error_model=None, initial=None,
                         fits=None, progress=None) -> HeldOut:
    """Leave each group of `scheme` out in turn, fit each law on the rest, predict the group.

    Parameters
    ----------
    table : pandas.DataFrame
        Validated rows.
    laws : sequence of str
        The laws (names of the registry).
    scheme : str
        One of SCHEMES.
    error_model : ErrorModel, optional
        How the training rows are weighted (the floor refitted on each).
    initial : dict, optional
        law -> starting values (the full-data fits), which speeds the refits up.
    fits : dict, optional
        group label -> {law: FitResult} already fitted without that group (a leave-one-series-out
        cross-validation's), used instead of refitting.
    progress : callable, optional
        ``progress(done, total)`` after each group.

    Returns
    -------
    HeldOut
        The predictions; a group with a single label (nothing to train on) raises ValueError.
    """
    groups = holdout_groups(table, scheme)
    names = sorted(set(groups))
    if len(names) < 2:
        raise ValueError(f"hold-out by {scheme} needs >= 2 groups; the rows have {len(names)} ({names})")
    predictions = {law: np.full(len(table), np.nan) for law in laws}
    errors = []
    for done, name in enumerate(names, start=1):
        held = groups == name
        train = table[~held].reset_index(drop=True)
        test = table[held].reset_index(drop=True)
        for law in laws:
            start = None if initial is None else initial.get(law)
            try:
                fit = (fits or {}).get(name, {}).get(law)
                if fit is None:
                    fit = fit_law(train, law, error_model=error_model, initial=start,
                                  tol=None if start is None else 1e-6)
                predictions[law][held] = fit.predict(test)
            except ValueError as exc:
                errors.append((name, law, str(exc)))
        if progress is not None:
            progress(done, len(names))
    return HeldOut(scheme, groups, predictions, errors)


def prediction_errors(predicted, mu, mu_err=None) -> tuple[float, float]:
    """(e_% , e_stat): the rms relative error in % and the rms error in units of mu_err (NaN without it)."""
    predicted, mu = np.asarray(predicted, float), np.asarray(mu, float)
    pct = 100.0 * float(np.sqrt(np.mean(((predicted - mu) / mu) ** 2)))
    stat = float("nan") if mu_err is None else float(np.sqrt(np.mean(((predicted - mu) / np.asarray(mu_err)) ** 2)))
    return pct, stat


@dataclass
class PredictionRanking:
    """The laws ranked by held-out prediction error (see the module docstring)."""

    scores: pd.DataFrame  # law, scheme, error_pct, its interval, error_stat, its interval, n, failed_groups
    overall: pd.DataFrame  # law, error_pct (mean over the splits), interval, difference to the best, interval
    best: str | None  # the law that predicts best beyond the intervals, else None
    verdict: str  # one plain sentence
    held_out: dict  # scheme -> HeldOut
    B: int = 0
    unit: str = "series"

    def ranking(self) -> list[str]:
        """The laws, lowest mean held-out error first."""
        return list(self.overall["law"])


def _scores(held: HeldOut, laws, mu, mu_err, rows=None):
    """law -> (e_%, e_stat) on `rows` (indices; default all) where every law has a prediction."""
    idx = np.arange(len(mu)) if rows is None else rows
    common = np.all([np.isfinite(held.predictions[law][idx]) for law in laws], axis=0)
    idx = idx[common]
    if idx.size == 0:
        return {law: (np.nan, np.nan) for law in laws}, 0
    err = None if mu_err is None else mu_err[idx]
    return {law: prediction_errors(held.predictions[law][idx], mu[idx], err) for law in laws}, int(idx.size)


def rank_by_prediction(table: pd.DataFrame, laws, *, schemes=SCHEMES, error_model=None, initial=None, B: int = 500,
                       seed: int = 0, level: float = LEVEL, fold_fits=None, progress=None) -> PredictionRanking:
    """Held-out predictions of every law under each split of `schemes` (those with >= 2 groups), scored,
    with bootstrap intervals over whole series and a verdict (see the module docstring).

    Parameters
    ----------
    table : pandas.DataFrame
        Validated rows to fit.
    laws : sequence of str
        The laws to rank.
    schemes : sequence of str
        The splits (default all of SCHEMES; one with a single group is skipped).
    error_model : ErrorModel, optional
        How the training rows are weighted.
    initial : dict, optional
        law -> starting values (e.g. the full-data fits).
    fold_fits : dict, optional
        scheme -> {group label: {law: FitResult}}: fits already made without a group (the series
        scheme's from a leave-one-series-out cross-validation), reused.
    B, seed : int
        Bootstrap resamples of the held-out errors (whole series) and their seed.
    level : float
        Coverage of the intervals.
    progress : callable, optional
        ``progress(done, total)`` after each held-out group.

    Returns
    -------
    PredictionRanking
        Scores per law and split, the overall ranking, the best law (or None) and the verdict.
    """
    laws = list(laws)
    mu = table["mu"].to_numpy(float)
    mu_err = table["mu_err"].to_numpy(float) if "mu_err" in table.columns else None
    plan = [s for s in schemes if len(set(holdout_groups(table, s))) >= 2]
    if not plan:
        raise ValueError("ranking by prediction needs >= 2 softnesses, inertial numbers or series; the rows have one")
    total = sum(len(set(holdout_groups(table, s))) for s in plan)
    done = [0]

    def step(_d, _t):
        done[0] += 1
        if progress is not None:
            progress(done[0], total)

    held = {s: held_out_predictions(table, laws, s, error_model=error_model, initial=initial,
                                    fits=(fold_fits or {}).get(s), progress=step) for s in plan}
    samples = resample_indices(table, B, seed, unit="series")
    rows, point = [], {}
    boot, stat_boots = {}, {}
    for s in plan:
        both = np.array([[_scores(held[s], laws, mu, mu_err, idx)[0][law] for law in laws] for idx in samples])
        boot[s], stat_boots[s] = both[:, :, 0], both[:, :, 1]
    for s in plan:
        values, n = _scores(held[s], laws, mu, mu_err)
        point[s] = np.array([values[law][0] for law in laws])
        stat_boot = stat_boots[s]
        failed = {law: sorted({g for g, name, _ in held[s].errors if name == law}) for law in laws}
        for k, law in enumerate(laws):
            lo, hi = percentile_interval(boot[s][:, k], level)
            slo, shi = percentile_interval(stat_boot[:, k], level)
            rows.append({"law": law, "scheme": s, "error_pct": values[law][0], "error_pct_low": lo,
                         "error_pct_high": hi, "error_stat": values[law][1], "error_stat_low": slo,
                         "error_stat_high": shi, "n": n, "failed_groups": ", ".join(failed[law])})
    scores = pd.DataFrame(rows)
    mean_point = np.mean([point[s] for s in plan], axis=0)
    mean_boot = np.mean([boot[s] for s in plan], axis=0)
    order = np.argsort(mean_point)
    best_k = int(order[0])
    overall = []
    for k in order:
        lo, hi = percentile_interval(mean_boot[:, k], level)
        d = mean_boot[:, k] - mean_boot[:, best_k]
        dlo, dhi = percentile_interval(d, level) if k != best_k else (0.0, 0.0)
        overall.append({"law": laws[k], "error_pct": float(mean_point[k]), "error_pct_low": lo, "error_pct_high": hi,
                        "minus_best": float(mean_point[k] - mean_point[best_k]), "minus_best_low": dlo,
                        "minus_best_high": dhi})
    overall = pd.DataFrame(overall)
    others = overall.iloc[1:]
    lead = overall.iloc[0]
    shown = lambda r: f"{r.error_pct:.2g} % [{r.error_pct_low:.2g}, {r.error_pct_high:.2g}]"  # noqa: E731
    if len(others) and bool((others["minus_best_low"] > 0).all()):
        second = others.iloc[0]
        best = str(lead.law)
        verdict = (f"{best} predicts best: its held-out error is {shown(lead)} against {shown(second)} for "
                   f"{second.law} (difference {second.minus_best:.2g} points [{second.minus_best_low:.2g}, "
                   f"{second.minus_best_high:.2g}], {100 * level:g} % bootstrap over series)")
    elif len(others):
        best = None
        tied = [str(lead.law)] + list(others.loc[others["minus_best_low"] <= 0, "law"])
        verdict = (f"no law predicts better than the others within the intervals: {lead.law} has the lowest held-out "
                   f"error, {shown(lead)}, but " + ", ".join(
                       f"{r.law} ({shown(r)})" for r in others.itertuples() if r.law in tied)
                   + " are within its interval of difference")
    else:
        best, verdict = str(lead.law), f"{lead.law} is the only law: its held-out error is {shown(lead)}"
    return PredictionRanking(scores, overall, best, verdict, held, int(B), "series")




def fits_per_softness(table: pd.DataFrame, laws, *, error_model=None, initial=None) -> pd.DataFrame:
    """Each law fitted to each softness alone (in sample): law, K, n, floor, rms % of mu, AICc, or the
    reason it could not be fitted.  A law that fits every K alone but predicts one K from the others
    badly describes the softnesses separately, not the softness dependence."""
    rows = []
    K_all = imposed(table, "K")
    for K in sorted(set(K_all)):
        part = table[np.isclose(K_all, K)].reset_index(drop=True)
        for law in laws:
            row = {"law": law, "K": float(K), "n": len(part)}
            try:
                start = None if initial is None else initial.get(law)
                fit = fit_law(part, law, error_model=error_model, initial=start)
                mu = part["mu"].to_numpy(float)
                row.update(floor=fit.floor, rms_pct=prediction_errors(fit.predict(part), mu)[0],
                           aicc=fit.aicc, note="" if fit.success else f"did not converge: {fit.message}")
            except ValueError as exc:
                row.update(floor=np.nan, rms_pct=np.nan, aicc=np.nan, note=str(exc))
            rows.append(row)
    return pd.DataFrame(rows, columns=["law", "K", "n", "floor", "rms_pct", "aicc", "note"])


__all__ = ["SCHEMES", "holdout_groups", "held_out_predictions", "prediction_errors", "rank_by_prediction",
           "fits_per_softness", "PredictionRanking", "HeldOut"]
