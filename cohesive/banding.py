"""Continuum predictions of banding for each DEM point, beside what the DEM measured over time.

For every steady row of a DEM table the fitted law is taken at the row's C and K (at the measured
pressure, as fitted; its phi and alpha where the law needs them), and the continuum solver predicts the
steady profile of a Lees-Edwards cell whose period is the DEM cell's own mean height H at the row's
inertial number.  Both sides use the same metric (`rheology.homogeneity.delta_v2`) and threshold
(Delta v > 0.15); the DEM side is its banding class over time (dem.shear_bands), not one window value.

The regularisation length l of the fluidity model is measured, not assumed (:func:`calibrate_length`):
the continuum band's width at half maximum grows in proportion to l, so l is chosen so that the continuum
band of each banded DEM run is as wide as the DEM's own band (the banded blocks' mean local shear rate at
half maximum, dem.shear_bands.band_width), the median over the banded runs, then held fixed for every row.

Beside the class, each row carries: the reduced viscosity mu/I of both (eta_reduced_dem, eta_reduced_continuum:
the continuum's from its selected stress at the imposed mean I); the DEM's mu against the continuum's selected stress mu* (the
equal-area rule) for banded runs; the DEM's typical block Delta v (its time-resolved value) against the
continuum's Delta v; whether the law is shear-weakening at the row (dmu/dI < 0); and, for a band the
continuum predicts, whether the law's weakening branch there is constrained by any homogeneous row of the
same (C, K) series, or only *extrapolated* from rows elsewhere.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from continuum import ConvergenceError, flow_curve_from_law, solve_steady
from continuum.selection import spinodal
from continuum.steady import DEFAULT_LENGTH, element_count
from rheology.fit import FitResult, get_law
from rheology.homogeneity import HOMOGENEOUS_DELTA_V
from rheology.numbers import reduced_viscosity

logger = logging.getLogger(__name__)

DECIDED = ("homogeneous", "banded")  # DEM classes in the confusion table; intermittent is shown apart too
APART = ("intermittent", "unresolved")
#: A band a hundredth of the cell wide carries the whole velocity jump: its local I is ~100 times the mean.
BAND_REACH = 100.0


def _series_key(row):
    C = row["C_imposed"] if "C_imposed" in row and pd.notna(row["C_imposed"]) else round(float(row["C"]), 3)
    K = row["K_imposed"] if "K_imposed" in row and pd.notna(row["K_imposed"]) else float(f"{float(row['K']):.3g}")
    return float(C), float(K)


def _law_values(fit: FitResult, row):
    law = get_law(fit.law)
    values = dict(fit.params)
    for name in law.extra_inputs:
        values[name] = float(row[name])
    return law, values


def _period(row):
    if "H" not in row or not np.isfinite(row["H"]):
        raise ValueError("the table has no cell height H (re-analyse the campaign: cohesive reanalyse)")
    return float(row["H"])


def _solve(fit, row, l):
    law, values = _law_values(fit, row)
    flow = flow_curve_from_law(law, float(row["C"]), float(row["K"]), values)
    period = _period(row)
    return flow, solve_steady(flow, float(row["I"]), period, l, n_elements=element_count(flow, period, l))


@dataclass(frozen=True)
class LengthCalibration:
    """The regularisation length l and where it came from."""

    l: float
    source: str  # "measured: ..." or "assumed: ..."
    estimates: pd.DataFrame  # per banded DEM run used: I, C, K, band_width_dem, band_width_continuum, l


def calibrate_length(table: pd.DataFrame, fit: FitResult, *, l_ref=DEFAULT_LENGTH) -> LengthCalibration:
    """l such that the continuum bands are as wide as the DEM's (module docstring); l_ref when no banded
    DEM run has a measured band width or no continuum solve there bands."""
    rows = []
    if "band_width" in table and "banding_class" in table:
        banded = table[(table["banding_class"] == "banded") & np.isfinite(table["band_width"])]
        for _, row in banded.iterrows():
            try:
                _, state = _solve(fit, row, l_ref)
            except (ValueError, ConvergenceError):
                continue
            if state.profile.banded and state.profile.band_width > 0:
                rows.append({"I": row["I"], "C": row["C"], "K": row["K"], "band_width_dem": row["band_width"],
                             "band_width_continuum": state.profile.band_width,
                             "l": l_ref * row["band_width"] / state.profile.band_width})
    estimates = pd.DataFrame(rows, columns=["I", "C", "K", "band_width_dem", "band_width_continuum", "l"])
    if estimates.empty:
        return LengthCalibration(float(l_ref), f"assumed: l = {l_ref:g} d (no banded DEM run with a measured "
                                 f"band width where the continuum bands)", estimates)
    l = float(np.median(estimates["l"]))
    return LengthCalibration(l, f"measured: l = {l:.3g} d, the median over {len(estimates)} banded DEM runs of "
                             f"l_ref x (DEM band width / continuum band width at l_ref = {l_ref:g} d)", estimates)


def _constrained(table, key, I_a, I_b):
    """Whether a homogeneous row of series `key` lies on the weakening branch [I_a, I_b] of its law."""
    if "homogeneous" not in table:
        return False
    in_series = np.array([_series_key(r) == key for _, r in table.iterrows()], dtype=bool)
    same = table[in_series & table["homogeneous"].astype(bool).to_numpy()]
    return bool(((same["I"] >= I_a) & (same["I"] <= I_b)).any())


def _failure_reason(law, values, row, exc) -> str:
    """Why the continuum solve at `row` failed: the law's singularity on the rates a band reaches (up to
    BAND_REACH times the imposed I) when it has one there, with the solver's message."""
    I = float(row["I"])
    grid = np.geomspace(I, BAND_REACH * I, 61)
    inputs = {k: np.full(grid.size, v) if k in law.extra_inputs else v for k, v in values.items()}
    reasons = law.problems(grid, np.full(grid.size, float(row["C"])), np.full(grid.size, float(row["K"])), **inputs)
    hit = np.flatnonzero(reasons != "")
    if hit.size:
        return (f"the law is singular at I = {grid[hit[0]]:.3g}, {grid[hit[0]] / I:.2g} times the imposed I, "
                f"which a band's local rate reaches: {reasons[hit[0]]} (the solver: {exc})")
    return str(exc)


def predict_banding(table: pd.DataFrame, fit: FitResult, *, l=DEFAULT_LENGTH, progress=None) -> pd.DataFrame:
    """One row per DEM row: the continuum's prediction beside the DEM's measurements (module docstring).

    A point where the continuum solve fails is reported with its error in `continuum_error` (and NaN
    predictions), never dropped.  `progress(done, total)`, if given, is called after each row.
    """
    if "H" not in table or not np.isfinite(table["H"].to_numpy(float)).all():
        raise ValueError("the table has no cell height H for every row (the continuum's period); re-analyse "
                         "the campaign: cohesive reanalyse SPEC --out DIR")
    domain = fit.domain_problems(table)
    if (domain != "").any():
        logger.warning("the fit of %s is used outside its data range or domain at %d of %d points (column 'domain')",
                       fit.law, int((domain != "").sum()), len(table))
    out_rows = []
    for n, (_, row) in enumerate(table.iterrows()):
        law, values = _law_values(fit, row)
        dem_class = str(row["banding_class"]) if "banding_class" in row else (
            "banded" if row.get("delta_v", 0.0) > HOMOGENEOUS_DELTA_V else "homogeneous")
        out = {"I": row["I"], "C": row["C"], "K": row["K"], "period": row.get("H", np.nan), "class_dem": dem_class,
               "mu_dem": row["mu"], "delta_v_dem": float(row["delta_v"]) if "delta_v" in row else np.nan,
               "delta_v_dem_corrected": float(row.get("delta_v_corrected", np.nan)),
               "block_delta_v_dem": float(row.get("block_delta_v", np.nan)),
               "banded_fraction_dem": float(row.get("banded_fraction", np.nan)),
               "weakening": bool(law.dmu_dI(float(row["I"]), float(row["C"]), float(row["K"]), **values) < 0),
               "domain": domain.iloc[n]}
        try:
            flow, state = _solve(fit, row, l)
        except (ValueError, ConvergenceError) as exc:
            logger.info("continuum solve at I = %g, C = %g, K = %g failed: %s", row["I"], row["C"], row["K"], exc)
            out.update(delta_v_continuum=np.nan, mu_continuum=np.nan, mu_star=np.nan, unstable=None,
                       band_count=None, band_width_continuum=np.nan, extrapolated=None,
                       continuum_error=_failure_reason(law, values, row, exc))
        else:
            profile = state.profile
            extrapolated = None
            if profile.banded:
                try:
                    spin = spinodal(flow)
                except ValueError:
                    spin = None
                extrapolated = spin is None or not _constrained(table, _series_key(row), spin.I_a, spin.I_b)
            out.update(delta_v_continuum=profile.delta_v, mu_continuum=profile.mu,
                       mu_star=np.nan if state.binodal is None else state.binodal.mu, unstable=state.unstable,
                       band_count=profile.band_count, band_width_continuum=profile.band_width,
                       extrapolated=extrapolated, continuum_error="")
        out_rows.append(out)
        if progress is not None and callable(progress):
            progress(n + 1, len(table))
    frame = pd.DataFrame(out_rows)
    frame["eta_reduced_dem"] = reduced_viscosity(frame["mu_dem"].to_numpy(float), frame["I"].to_numpy(float))
    frame["eta_reduced_continuum"] = reduced_viscosity(frame["mu_continuum"].to_numpy(float), frame["I"].to_numpy(float))
    frame["banded_dem"] = frame["class_dem"] == "banded"
    frame["banded_continuum"] = frame["delta_v_continuum"] > HOMOGENEOUS_DELTA_V
    return frame


def confusion_table(predictions: pd.DataFrame) -> pd.DataFrame:
    """Counts of DEM class (rows: homogeneous, banded, then intermittent and unresolved apart) against the
    continuum's banded/homogeneous (columns), over the rows with a continuum prediction."""
    p = predictions[predictions["delta_v_continuum"].notna()]
    index = [f"DEM {c}" for c in DECIDED + APART]
    table = pd.DataFrame(0, index=index, columns=["continuum banded", "continuum homogeneous"])
    for dem, banded in zip(p["class_dem"], p["banded_continuum"]):
        table.loc[f"DEM {dem}", "continuum banded" if banded else "continuum homogeneous"] += 1
    return table


def agreement(predictions: pd.DataFrame) -> float:
    """Fraction of the decided points (DEM homogeneous or banded) where the continuum agrees."""
    c = confusion_table(predictions)
    decided = int(c.loc[["DEM homogeneous", "DEM banded"]].to_numpy().sum())
    if decided == 0:
        raise ValueError("no decided point (DEM homogeneous or banded) has a continuum Delta v to compare")
    return float((c.loc["DEM banded", "continuum banded"] + c.loc["DEM homogeneous", "continuum homogeneous"])
                 / decided)


def banded_comparison(predictions: pd.DataFrame) -> pd.DataFrame:
    """The banded DEM runs: their mu against mu*, their block Delta v against the continuum's."""
    p = predictions[predictions["class_dem"] == "banded"]
    return p[["I", "C", "K", "mu_dem", "mu_star", "mu_continuum", "block_delta_v_dem", "delta_v_continuum",
              "extrapolated"]].reset_index(drop=True)


def summary_numbers(predictions: pd.DataFrame) -> dict:
    """A few figures of the comparison for the report."""
    decided = predictions[predictions["class_dem"].isin(DECIDED) & predictions["delta_v_continuum"].notna()]
    predicted = predictions[predictions["banded_continuum"]]
    banded = predictions[(predictions["class_dem"] == "banded") & predictions["mu_star"].notna()]
    return {
        "decided": int(len(decided)),
        "apart": int(predictions["class_dem"].isin(APART).sum()),
        "failed": int((predictions["continuum_error"] != "").sum()),
        "predicted_banded": int(len(predicted)),
        "extrapolated": int(predicted["extrapolated"].fillna(False).astype(bool).sum()),
        "homogeneous_weakening": int((predictions["class_dem"].eq("homogeneous") & predictions["weakening"]).sum()),
        "mu_star_relative_error": (float(np.median(np.abs(banded["mu_star"] / banded["mu_dem"] - 1.0)))
                                   if len(banded) else math.nan),
    }
