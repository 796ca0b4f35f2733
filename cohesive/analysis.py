"""One pass of the verdict analysis on one table: what every claim and the ranking are decided from.

:func:`analyse` fits every law under one error model, takes I_1 from the Macaulay fit, and computes the
laws' extra scatter in each regime, the figure-1 analysis (weighted with the Macaulay fit's floor), the
softness exponent beta, and the shear-weakening slope.  It runs on the data, on each bootstrap resample
and on each robustness variant, so that a claim is the same rule applied to each (`cohesive.claims`).
Nothing here raises for a quantity the table cannot give: it is None, with the reason in `errors`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from rheology.bootstrap import REFIT_TOL
from rheology.enhancement import SlopeFit, energy_exponent, fit_cohesion_slopes
from rheology.fit import FitResult, fit_law
from rheology.regimes import Slope, regime_floors, softness_exponent, weakening_slope
from rheology.selection import imposed

MACAULAY = "macaulay"


@dataclass
class Analysis:
    """The fits and derived quantities of one table (see the module docstring)."""

    fits: dict  # law -> FitResult, or None where the fit failed
    I_1: float | None  # from the Macaulay fit
    floors: dict  # law -> {regime: f_R or None}
    slope_fit: SlopeFit | None  # figure 1
    energy_exponent: tuple | None  # (n, n_err) of a(I) = A (I + I_1)^-n, figure 1
    softness: FitResult | None  # the fit with beta free
    weakening: Slope | None
    n_rows: int
    I_min: float  # the smallest measured I among cohesive rows at figure 1's softness (or all cohesive rows)
    errors: dict = field(default_factory=dict)  # what failed, and why

    @property
    def aicc(self) -> dict:
        """law -> AICc (None where the fit failed)."""
        return {law: (None if fit is None else fit.aicc) for law, fit in self.fits.items()}

    def ranking(self) -> list[str]:
        """The laws with a fit, best (lowest AICc) first."""
        ok = {law: v for law, v in self.aicc.items() if v is not None and np.isfinite(v)}
        return sorted(ok, key=ok.get)

    @property
    def best(self) -> str | None:
        ranking = self.ranking()
        return ranking[0] if ranking and len(ranking) == len(self.fits) else None

    @property
    def beta(self) -> float | None:
        return None if self.softness is None else self.softness.params["beta"]


def _try(errors, key, function):
    try:
        return function()
    except ValueError as exc:
        errors[key] = str(exc)
        return None


def analyse(table: pd.DataFrame, laws, *, error_model=None, reference: Analysis | None = None,
            fits: dict | None = None) -> Analysis:
    """The :class:`Analysis` of a validated table.  `reference` (the analysis of the full data) gives warm
    starts and the solver tolerance of refits; `fits` (law -> FitResult), where given, are used as they
    are instead of refitting (the cross-validation's fits of the same rows)."""
    laws = list(dict.fromkeys([*laws, MACAULAY]))
    errors = {}
    tol = None if reference is None else REFIT_TOL
    out = {}
    for law in laws:
        if fits is not None and fits.get(law) is not None:
            out[law] = fits[law]
            continue
        start = None
        if reference is not None and reference.fits.get(law) is not None:
            start = reference.fits[law].starting_point()
        fit = _try(errors, law, lambda: fit_law(table, law, error_model=error_model, initial=start, check=False,
                                                tol=tol))
        if fit is not None and not fit.success:
            errors[law] = f"did not converge: {fit.message}"
            fit = None
        out[law] = fit
    macaulay = out[MACAULAY]
    I_1 = None if macaulay is None else macaulay.params["I_1"]
    floors = {law: (None if fit is None or I_1 is None else regime_floors(fit, table, I_1)) for law, fit in out.items()}
    floor = macaulay.floor if macaulay is not None and macaulay.error_model == "relative" else 0.0
    slope_fit = _try(errors, "figure 1", lambda: fit_cohesion_slopes(table, floor=floor, check=False))
    exponent = None if slope_fit is None else _try(errors, "energy exponent", lambda: energy_exponent(slope_fit))
    softness = None
    if macaulay is not None:
        start = {**macaulay.starting_point(), "beta": 0.5}
        if reference is not None and reference.softness is not None:
            start = reference.softness.starting_point()
        softness = _try(errors, "softness exponent",
                        lambda: softness_exponent(table, error_model=error_model, initial=start, tol=tol))
    series = {}  # the series the data chose: a resample tests the same one
    if reference is not None and reference.weakening is not None:
        series = {"C": reference.weakening.C, "K": reference.weakening.K}
    weakening = None if macaulay is None else _try(errors, "weakening",
                                                   lambda: weakening_slope(table, I_1, macaulay, **series))
    cohesive = table["C"].to_numpy(float) > 0
    I_min = float(table.loc[cohesive, "I"].min()) if cohesive.any() else float("nan")
    if slope_fit is not None:
        at_K = cohesive & np.isclose(imposed(table, "K"), slope_fit.K)
        if at_K.any():
            I_min = float(table.loc[at_K, "I"].min())
    return Analysis(out, I_1, floors, slope_fit, exponent, softness, weakening, len(table), I_min, errors)


__all__ = ["Analysis", "analyse", "MACAULAY"]
