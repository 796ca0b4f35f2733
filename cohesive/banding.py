"""Continuum predictions of banding for each DEM point, beside the DEM's own Delta v.

For every row of a DEM table, the fitted law is taken at the row's C and K (and its phi and alpha where
the law needs them), and the continuum solver predicts the steady profile of a Lees-Edwards cell of
period L = the DEM cell height H at the row's mean inertial number.  Both sides are judged with the same
metric and the same threshold (`rheology.homogeneity`: banded when Delta v > 0.15).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
from tqdm import tqdm

from continuum import ConvergenceError, flow_curve_from_law, solve_steady
from continuum.steady import DEFAULT_LENGTH, element_count
from dem.params import ShearParams, mean_grain_mass
from rheology.fit import FitResult, get_law
from rheology.homogeneity import HOMOGENEOUS_DELTA_V

SEED_CELL_HEIGHT = 100.0  # the seed's cell: about 100 d tall


def cell_height(row) -> tuple[float, str]:
    """The Lees-Edwards period of a row and where it came from: the measured H, else a square cell of the
    row's N grains at its solid fraction, else the seed's 100 d."""
    if "H" in row and np.isfinite(row["H"]):
        return float(row["H"]), "H"
    if "N" in row and "phi" in row:
        mean_area = mean_grain_mass(ShearParams.polydispersity)  # the DEM's default grains; rho = d = 1: mean area
        return math.sqrt(row["N"] * mean_area / row["phi"]), "sqrt(N a/phi)"
    return SEED_CELL_HEIGHT, "seed's 100 d"


def predict_banding(table: pd.DataFrame, fit: FitResult, *, l=DEFAULT_LENGTH, progress=True) -> pd.DataFrame:
    """One row per DEM row: the continuum's Delta v, banded flag, selected mu, stability, beside the DEM's.

    A point where the continuum solve does not converge is reported with its error in `continuum_error`
    (and NaN predictions), never dropped.
    """
    law = get_law(fit.law)
    rows = []
    for _, row in tqdm(table.iterrows(), total=len(table), desc="continuum", unit="point", disable=not progress):
        values = dict(fit.params)
        for name in law.extra_inputs:
            values[name] = float(row[name])
        period, period_source = cell_height(row)
        out = {"I": row["I"], "C": row["C"], "K": row["K"], "period": period, "period_source": period_source,
               "delta_v_dem": float(row["delta_v"]) if "delta_v" in row else np.nan}
        try:
            flow = flow_curve_from_law(law, row["C"], row["K"], values)
            state = solve_steady(flow, float(row["I"]), period, l, n_elements=element_count(flow, period, l))
        except (ValueError, ConvergenceError) as exc:
            out.update(delta_v_continuum=np.nan, mu_continuum=np.nan, unstable=None, band_count=None,
                       continuum_error=str(exc))
        else:
            profile = state.profile
            out.update(delta_v_continuum=profile.delta_v, mu_continuum=profile.mu, unstable=state.unstable,
                       band_count=profile.band_count, continuum_error="")
        rows.append(out)
    frame = pd.DataFrame(rows)
    frame["banded_dem"] = frame["delta_v_dem"] > HOMOGENEOUS_DELTA_V
    frame["banded_continuum"] = frame["delta_v_continuum"] > HOMOGENEOUS_DELTA_V
    return frame


def confusion_table(predictions: pd.DataFrame) -> pd.DataFrame:
    """2 x 2 counts: DEM banded/homogeneous (rows) against continuum banded/homogeneous (columns)."""
    ok = predictions["delta_v_dem"].notna() & predictions["delta_v_continuum"].notna()
    p = predictions[ok]
    labels = {True: "banded", False: "homogeneous"}
    table = pd.DataFrame(0, index=["DEM banded", "DEM homogeneous"],
                         columns=["continuum banded", "continuum homogeneous"])
    for dem, cont in zip(p["banded_dem"], p["banded_continuum"]):
        table.loc[f"DEM {labels[bool(dem)]}", f"continuum {labels[bool(cont)]}"] += 1
    return table


def agreement(predictions: pd.DataFrame) -> float:
    """Fraction of points where the DEM and the continuum agree on banded/homogeneous."""
    c = confusion_table(predictions)
    total = int(c.to_numpy().sum())
    if total == 0:
        raise ValueError("no point has both a DEM and a continuum Delta v to compare")
    return float((c.iloc[0, 0] + c.iloc[1, 1]) / total)
