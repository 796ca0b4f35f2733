"""The claims of the seed's section 3, checked on a table through `rheology.compare`.

Macaulay & Rognon (2021, ESI 3.6): existing models "appear to successfully capture either the cohesive-energy
(Berger's, Mandal's, Gu's) or the cohesive-strength (Rognon's, Roy's) regimes. However, none seem to
capture both", while Macaulay's law captures both, with shear-induced weakening at high C.

A law *captures* a regime when its RMSE there is within a factor CAPTURE_FACTOR of the best law's RMSE in
that regime, or within twice the median measurement error mu_err of the regime when the table has one.
Each claim is reported as holding or not, with the numbers: where the data contradict the paper, the
report says so plainly.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from rheology.fit import FitResult, get_law

CAPTURE_FACTOR = 1.5
STRENGTH, ENERGY = "strength", "energy"


@dataclass(frozen=True)
class Claim:
    statement: str
    holds: bool
    evidence: str


def regime_tolerance(comparison: pd.DataFrame, table: pd.DataFrame, regime: str) -> float:
    """The RMSE below which a law captures `regime` (see the module docstring)."""
    best = float(comparison[f"rmse_{regime}"].min())
    tolerance = CAPTURE_FACTOR * best
    if "mu_err" in table:
        I_1 = comparison.attrs["I_1"]
        mask = table["I"] < I_1 if regime == STRENGTH else table["I"] >= I_1
        if mask.any():
            tolerance = max(tolerance, 2.0 * float(np.median(table.loc[mask, "mu_err"])))
    return tolerance


def captures(comparison, table) -> dict:
    """law -> {regime: bool}."""
    tol = {r: regime_tolerance(comparison, table, r) for r in (STRENGTH, ENERGY)}
    return {row.law: {r: bool(getattr(row, f"rmse_{r}") <= tol[r]) for r in tol}
            for row in comparison.itertuples()}


def shear_weakening(table: pd.DataFrame, fit: FitResult, min_points=3) -> tuple[bool, str]:
    """At the main softness (the most common K) and the highest C with at least `min_points` inertial
    numbers: does mu fall with I at the lowest three I (data), and does the fitted law fall there too?"""
    law = get_law(fit.law)
    at_K = table[np.isclose(table["K"], table["K"].mode().iloc[0])]
    counts = at_K.groupby("C")["I"].nunique()
    candidates = counts[counts >= min_points]
    if candidates.empty:
        return False, f"no cohesion number has {min_points} inertial numbers at K = {at_K['K'].iloc[0]:g}"
    top = at_K[at_K["C"] == candidates.index.max()].sort_values("I")
    low = top.iloc[:3]
    data_slope = float(np.polyfit(np.log(low["I"]), low["mu"], 1)[0])
    extra = {k: float(low[k].iloc[0]) for k in law.extra_inputs}
    fit_slope = float(law.dmu_dI(low["I"].iloc[0], low["C"].iloc[0], low["K"].iloc[0], **extra, **fit.params))
    holds = data_slope < 0 and fit_slope < 0
    return holds, (f"at C = {low['C'].iloc[0]:g}, K = {low['K'].iloc[0]:g}, I = {low['I'].min():.3g} to "
                   f"{low['I'].max():.3g}: dmu/dlnI of the data = {data_slope:+.3g}; fitted {fit.law} dmu/dI "
                   f"at I = {low['I'].iloc[0]:.3g} = {fit_slope:+.3g}")


def evaluate_claims(comparison: pd.DataFrame, table: pd.DataFrame, fits: dict) -> list[Claim]:
    """The seed's section-3 claims, each with whether this table supports it and the evidence."""
    cap = captures(comparison, table)
    tol = {r: regime_tolerance(comparison, table, r) for r in (STRENGTH, ENERGY)}
    rmse = comparison.set_index("law")

    def numbers(law):
        return (f"{law}: rmse strength {rmse.loc[law, 'rmse_strength']:.4f} (tolerance {tol[STRENGTH]:.4f}), "
                f"energy {rmse.loc[law, 'rmse_energy']:.4f} (tolerance {tol[ENERGY]:.4f})")

    claims = []
    for laws, good, bad in ((("rognon", "roy"), STRENGTH, ENERGY), (("berger", "mandal", "gu"), ENERGY, STRENGTH)):
        for law in laws:
            if law not in cap:
                continue
            claims.append(Claim(f"{law} captures the cohesive-{good} regime but not the cohesive-{bad} one",
                                cap[law][good] and not cap[law][bad], numbers(law)))
    if "macaulay" in cap:
        claims.append(Claim("macaulay captures both regimes", cap["macaulay"][STRENGTH] and cap["macaulay"][ENERGY],
                            numbers("macaulay")))
        holds, evidence = shear_weakening(table, fits["macaulay"])
        claims.append(Claim("at high C, friction falls with I (shear-induced weakening) and macaulay's fit shows it",
                            holds, evidence))
    return claims
