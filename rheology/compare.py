"""Comparing the laws on one table: likelihood, information criteria, grouped cross-validation, and the
laws' extra scatter in each regime.

Every law is fitted under the same error model (default: mu_err plus a relative floor fitted per law,
:mod:`rheology.error_model`) to the same rows, and ranked by AICc; Akaike weights come from AICc.  The
cross-validation holds out whole (C, K) series (:mod:`rheology.crossval`).  The regimes are those of the
seed (ESI eqs 6-7): cohesive strength for I < I_1 and cohesive energy for I >= I_1, cohesive rows only,
with I_1 from the Macaulay fit of the same table; floor_strength and floor_energy are each law's extra
relative scatter there beyond the stat errors (:func:`rheology.error_model.regime_floor`).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .crossval import cross_validate
from .error_model import DEFAULT_ERROR_MODEL, akaike_weights
from .fit import fit_law, get_law
from .laws import LAWS
from .regimes import ENERGY, STRENGTH, regime_floors, regime_masks
from .selection import series_keys
from .table import validate_table

COLUMNS = ("law", "nvarys", "floor", "floor_err", "redchi", "loglike", "aic", "aicc", "bic", "akaike_weight",
           "rmse", "cv_rmse", "cv_nll", "floor_strength", "floor_energy", "rmse_strength", "rmse_energy",
           "n_strength", "n_energy", "warnings")

__all__ = ["compare", "akaike_weights", "COLUMNS"]


def _rmse(residual) -> float:
    residual = np.asarray(residual, dtype=float)
    return float(np.sqrt(np.mean(residual**2))) if residual.size else float("nan")


def compare(table: pd.DataFrame, names=None, *, folds: int | None = None, seed: int = 0, fits: dict | None = None,
            error_model=None, details: dict | None = None, progress=None) -> pd.DataFrame:
    """Fit every law to the same rows under one error model and rank them by AICc.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows in the schema of :mod:`rheology.table`.
    names : sequence of str, optional
        The laws (default: every law of :data:`rheology.laws.LAWS` whose extra inputs the table has).
    folds : int, optional
        Folds of whole (C, K) series in the cross-validation (None: leave one series out).
    seed : int
        Seed of the fold assignment.
    fits : dict, optional
        Receives each law's FitResult.
    error_model : ErrorModel, optional
        How rows are weighted (default: mu_err plus a relative floor fitted per law).
    details : dict, optional
        Receives ``fits`` and ``cross_validation``.
    progress : callable, optional
        ``progress(done, total)`` after each cross-validation fold.

    Returns
    -------
    pandas.DataFrame
        One row per law, sorted by AICc (columns :data:`COLUMNS`): estimated quantities (the floor
        included when fitted), the fitted floor and its stderr, reduced chi-square, ln L, AIC, AICc, BIC,
        Akaike weight, rmse on mu, grouped cross-validated rmse and held-out -2 ln L, the regime floors
        and rmse, rows per regime, and the number of fit warnings.  Its attrs carry I_1, the error model,
        the folds and, when `names` is None, the laws the table cannot evaluate with what they lack
        (``skipped``).
    """
    table = validate_table(table)
    model = DEFAULT_ERROR_MODEL if error_model is None else error_model
    skipped = {}
    if names is None:  # every law the table can evaluate; the others are named with what they lack
        names = []
        for name, law in LAWS.items():
            lacking = [k for k in law.extra_inputs if k not in table.columns]
            if lacking:
                skipped[name] = "needs the column(s) " + ", ".join(
                    "alpha (or e)" if k == "alpha" else k for k in lacking)
            else:
                names.append(name)
    names = list(names)
    for name in names:
        get_law(name)
    results = {name: fit_law(table, name, error_model=model) for name in names}
    macaulay = results["macaulay"] if "macaulay" in results else fit_law(table, "macaulay", error_model=model)
    I_1 = macaulay.params["I_1"]
    masks = regime_masks(table, I_1)
    n_series = len(set(series_keys(table)))
    cv = None
    if n_series >= 2:
        starts = {name: fit.starting_point() for name, fit in results.items()}
        cv = cross_validate(table, names, error_model=model, folds=folds, seed=seed, initial=starts,
                            progress=progress)
    rows = []
    mu = table["mu"].to_numpy(float)
    for name, result in results.items():
        error = result.predict(table) - mu
        floors = regime_floors(result, table, I_1)
        score = cv.scores.set_index("law").loc[name] if cv is not None else {}
        rows.append({
            "law": name, "nvarys": result.nvarys, "floor": result.floor,
            "floor_err": np.nan if result.floor_stderr is None else result.floor_stderr,
            "redchi": result.redchi, "loglike": result.loglike, "aic": result.aic, "aicc": result.aicc,
            "bic": result.bic, "rmse": _rmse(error),
            "cv_rmse": float(score["cv_rmse"]) if cv is not None else np.nan,
            "cv_nll": float(score["cv_nll"]) if cv is not None else np.nan,
            "floor_strength": np.nan if floors[STRENGTH] is None else floors[STRENGTH],
            "floor_energy": np.nan if floors[ENERGY] is None else floors[ENERGY],
            "rmse_strength": _rmse(error[masks[STRENGTH]]), "rmse_energy": _rmse(error[masks[ENERGY]]),
            "n_strength": int(masks[STRENGTH].sum()), "n_energy": int(masks[ENERGY].sum()),
            "warnings": len(result.warnings),
        })
    frame = pd.DataFrame(rows)
    frame["akaike_weight"] = akaike_weights(frame["aicc"])
    frame = frame.sort_values("aicc", kind="stable").reset_index(drop=True)[list(COLUMNS)]
    frame.attrs.update(I_1=I_1, error_model=model.label(), n_series=n_series, skipped=skipped,
                       folds=cv.describe() if cv is not None else "none (fewer than 2 series)")
    if fits is not None:
        fits.update(results)
    if details is not None:
        details.update(fits=results, cross_validation=cv)
    return frame
