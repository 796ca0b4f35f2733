"""Cross-validation that holds out whole (C, K) series, the same folds for every law.

Rows of one series share a flow curve; a random split puts part of a series on each side and rewards a
flexible law for interpolating along it (docs/equations.rst, S2).  Here each fold is a set of whole
series (:func:`rheology.selection.series_keys`): by default every series is held out once
(leave-one-series-out, like scikit-learn's LeaveOneGroupOut); with `folds` = k the series are dealt,
in a seeded order, into k folds of about equal size (like GroupKFold).  A law is refitted on the other
folds (its error floor included) and scored on the held-out rows by

    rmse  = sqrt(mean (mu_law - mu)^2)                 (on mu, unweighted)
    nll   = sum [ r^2/sigma^2 + ln(2 pi sigma^2) ]      (-2 ln L of the held-out rows, sigma from the fold's fit)
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .error_model import neg2_log_likelihood
from .fit import fit_law
from .selection import series_keys


def group_folds(groups, folds: int | None = None, seed: int = 0) -> list[tuple[str, np.ndarray]]:
    """[(label, held-out row indices), ...]: each group in exactly one fold.

    `folds` None (or >= the number of groups) holds out one group per fold, labelled by the group;
    otherwise k folds, labelled 'fold 1'..'fold k', greedily balanced by rows in a seeded group order.
    """
    groups = np.asarray(groups, dtype=object)
    names = sorted(set(groups))
    if len(names) < 2:
        raise ValueError(f"cross-validation needs >= 2 series (groups); the table has {len(names)}")
    if folds is None or folds >= len(names):
        return [(str(name), np.flatnonzero(groups == name)) for name in names]
    if int(folds) != folds or folds < 2:
        raise ValueError(f"folds = {folds} is out of range; allowed: an integer >= 2, or None (one series per fold)")
    order = [names[i] for i in np.random.default_rng(seed).permutation(len(names))]
    order.sort(key=lambda name: -int(np.sum(groups == name)))  # stable: the seeded order breaks ties
    members = [[] for _ in range(int(folds))]
    sizes = np.zeros(int(folds), dtype=int)
    for name in order:
        k = int(np.argmin(sizes))
        members[k].append(name)
        sizes[k] += int(np.sum(groups == name))
    return [(f"fold {k + 1}", np.flatnonzero(np.isin(groups, m))) for k, m in enumerate(members)]


@dataclass
class CrossValidation:
    """Held-out scores per law and the fits of each fold (reused by the robustness analysis)."""

    folds: list  # [(label, held-out indices)]
    scores: pd.DataFrame  # law, cv_rmse, cv_nll, n_held_out, failed
    fits: dict = field(default_factory=dict)  # fold label -> {law: FitResult or None}
    errors: list = field(default_factory=list)  # (fold label, law, message)

    def describe(self) -> str:
        return f"{len(self.folds)} folds of whole (C, K) series"


def cross_validate(table: pd.DataFrame, names, *, error_model=None, folds: int | None = None, seed: int = 0,
                   initial: dict | None = None, progress=None) -> CrossValidation:
    """Grouped cross-validation of the laws `names` on `table` (validated).

    Parameters
    ----------
    table : pandas.DataFrame
        Validated rows with at least two (C, K) series.
    names : sequence of str
        The laws.
    error_model : ErrorModel, optional
        How rows are weighted (the floor is refitted on each training fold).
    folds : int, optional
        Folds of whole series (None: leave one series out).
    seed : int
        Seed of the fold assignment.
    initial : dict, optional
        law -> starting values (e.g. the full-data fits), which speeds the refits up.
    progress : callable, optional
        ``progress(done, total)`` after each fold.

    Returns
    -------
    CrossValidation
        Per law the held-out rmse and -2 ln L (``scores``), the folds and the refits.
    """
    plan = group_folds(series_keys(table), folds, seed)
    mu = table["mu"].to_numpy(float)
    errors_by_law = {name: np.full(len(table), np.nan) for name in names}
    nll = {name: 0.0 for name in names}
    failed = {name: 0 for name in names}
    fits, errors = {}, []
    for done, (label, held) in enumerate(plan, start=1):
        train = table.drop(index=table.index[held]).reset_index(drop=True)
        test = table.iloc[held].reset_index(drop=True)
        fits[label] = {}
        for name in names:
            try:
                fit = fit_law(train, name, error_model=error_model, tol=None if initial is None else 1e-6,
                              initial=None if initial is None else initial.get(name))
                predicted = fit.predict(test)
            except ValueError as exc:
                fits[label][name] = None
                errors.append((label, name, str(exc)))
                failed[name] += 1
                continue
            fits[label][name] = fit
            errors_by_law[name][held] = predicted - mu[held]
            nll[name] += neg2_log_likelihood(predicted - mu[held], fit.variance(test, predicted))
        if progress is not None:
            progress(done, len(plan))
    rows = []
    for name in names:
        e = errors_by_law[name]
        ok = np.isfinite(e)
        rows.append({"law": name, "cv_rmse": float(np.sqrt(np.mean(e[ok] ** 2))) if ok.any() else np.nan,
                     "cv_nll": nll[name] if failed[name] == 0 else np.nan, "n_held_out": int(ok.sum()),
                     "failed": failed[name]})
    return CrossValidation(plan, pd.DataFrame(rows), fits, errors)


__all__ = ["group_folds", "cross_validate", "CrossValidation"]
