"""Comparing the six laws on one table: information criteria, cross-validation and regime-wise errors.

The regimes are those of the seed (ESI eqs 6-7): cohesive strength for I < I_1 and cohesive energy for
I > I_1, with I_1 taken from the Macaulay fit of the same table.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .domain import check_positive
from .fit import fit_law, get_law
from .laws import LAWS
from .table import validate_table

COLUMNS = ("law", "nvarys", "chisqr", "redchi", "aic", "bic", "akaike_weight", "rmse", "cv_rmse",
           "rmse_strength", "rmse_energy", "n_strength", "n_energy")


def akaike_weights(aic) -> np.ndarray:
    """w_i = exp(-(AIC_i - AIC_min)/2) / sum_j exp(-(AIC_j - AIC_min)/2)   (Burnham & Anderson 2002)."""
    aic = np.asarray(aic, dtype=float)
    rel = np.exp(-0.5 * (aic - aic.min()))
    return rel / rel.sum()


def _rmse(residual) -> float:
    residual = np.asarray(residual, dtype=float)
    return float(np.sqrt(np.mean(residual**2))) if residual.size else float("nan")


def cross_validated_rmse(table: pd.DataFrame, name: str, *, folds=5, seed=0) -> float:
    """k-fold cross-validated RMSE of mu: fit on k-1 folds, predict the held-out fold, over all rows.

    Folds are a seeded random partition of the rows, the same for every law for a given seed.
    """
    check_positive("folds", folds)
    if folds < 2 or folds > len(table):
        raise ValueError(f"folds = {folds} is out of range; allowed: 2 <= folds <= number of rows ({len(table)})")
    order = np.random.default_rng(seed).permutation(len(table))
    errors = np.empty(len(table))
    for part in np.array_split(order, int(folds)):
        train = table.drop(index=table.index[part])
        result = fit_law(train, name)
        held = table.iloc[part]
        errors[part] = result.predict(held) - held["mu"].to_numpy(float)
    return _rmse(errors)


def compare(table: pd.DataFrame, names=None, *, folds=5, seed=0, fits=None) -> pd.DataFrame:
    """One row per law, sorted by AIC: nvarys, chisqr, redchi, aic, bic, Akaike weight, rmse (unweighted,
    on mu), k-fold cross-validated rmse, and rmse in the cohesive-strength (I < I_1) and cohesive-energy
    (I > I_1) regimes, I_1 from the Macaulay fit.

    `fits`, if given, is a dict that receives each law's :class:`~rheology.fit.FitResult`.
    """
    table = validate_table(table)
    names = list(LAWS) if names is None else list(names)
    for name in names:
        get_law(name)
    results = {name: fit_law(table, name) for name in names}
    macaulay = results["macaulay"] if "macaulay" in results else fit_law(table, "macaulay")
    I_1 = macaulay.params["I_1"]
    strength = table["I"].to_numpy(float) < I_1
    rows = []
    for name, result in results.items():
        error = result.predict(table) - table["mu"].to_numpy(float)
        rows.append({
            "law": name, "nvarys": result.nvarys, "chisqr": result.chisqr, "redchi": result.redchi,
            "aic": result.aic, "bic": result.bic, "rmse": _rmse(error),
            "cv_rmse": cross_validated_rmse(table, name, folds=folds, seed=seed),
            "rmse_strength": _rmse(error[strength]), "rmse_energy": _rmse(error[~strength]),
            "n_strength": int(strength.sum()), "n_energy": int((~strength).sum()),
        })
    frame = pd.DataFrame(rows)
    frame["akaike_weight"] = akaike_weights(frame["aic"])
    frame = frame.sort_values("aic").reset_index(drop=True)
    frame.attrs["I_1"] = I_1
    if fits is not None:
        fits.update(results)
    return frame[list(COLUMNS)]
