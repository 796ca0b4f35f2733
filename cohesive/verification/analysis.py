"""One pass of the verdict analysis on one table: what every claim and the ranking are decided from.

:func:`analyse` fits every law under one error model (the law-misfit floor fitted: it serves the laws),
takes I_1 from the Macaulay fit, refits the laws at the main softness alone (the regime claims are
judged at fixed K and across K), fits Roy's law with its published a = 1.47 beside the refitted one, and
computes the model-free quantities on the stat errors (times the replica check's factor): figure 1, its
energy exponent, the softness exponent beta, and the shear-weakening slope.  It runs on the data, on each
bootstrap resample and on each robustness variant, so that a claim is the same statistic computed on
each (`cohesive.verification.claims`).  The fixed-K fits are made once, on the data: a resample or a floor variant
reuses them on its own rows at that softness (refitting them, Gu's law above all, would cost more than
the rest of the verification), so their intervals carry the rows' scatter, not the fits'.  Nothing here
raises for a quantity the table cannot give: it is None, with
the reason in `errors`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from rheology.bootstrap import REFIT_TOL
from rheology.enhancement import SlopeFit, energy_exponent, figure_one
from rheology.error_model import ErrorModel
from rheology.fit import FitResult, fit_law
from rheology.regimes import Slope, softness_exponent, weakening_slope
from rheology.replicas import ReplicaCheck, replica_check
from rheology.selection import imposed, main_softness

MACAULAY = "macaulay"
ROY_PUBLISHED_A = 1.47  # Roy et al. (2017), as the seed's ESI 3.2 quotes it


@dataclass
class Analysis:
    """The fits and derived quantities of one table (see the module docstring).

    Attributes
    ----------
    fits : dict
        Law name -> :class:`rheology.fit.FitResult` on all rows and softnesses, or None where the fit failed.
    I_1 : float or None
        The inertial number I_1 of the Macaulay fit.
    slope_fit : rheology.enhancement.SlopeFit or None
        Figure 1's fit, on the stat errors.
    energy_exponent : tuple or None
        (n, n_err) of a(I) = A (I + I_1)^-n, from figure 1.
    softness : rheology.fit.FitResult or None
        The fit with the softness exponent beta free, on the stat errors.
    weakening : rheology.regimes.Slope or None
        The shear-weakening slope, on the stat errors.
    n_rows : int
        The number of rows analysed.
    I_min : float
        The smallest measured I among the cohesive rows at figure 1's softness (among all cohesive rows when
        figure 1 has no fit; NaN when no row is cohesive).
    table : pandas.DataFrame or None
        The rows analysed.
    K_main : float or None
        The softness of the fixed-K fits.
    fixed_K : dict
        Law name -> FitResult on the rows at `K_main` alone, or None.
    roy_published : rheology.fit.FitResult or None
        Roy's law with its published a = 1.47 held.
    error_scale : float
        The factor on mu_err of the model-free quantities (the replica check's).
    replicas : rheology.replicas.ReplicaCheck or None
        The replica check of the data.
    errors : dict
        Quantity -> why it could not be computed.
    """

    fits: dict
    I_1: float | None
    slope_fit: SlopeFit | None
    energy_exponent: tuple | None
    softness: FitResult | None
    weakening: Slope | None
    n_rows: int
    I_min: float
    table: pd.DataFrame | None = field(default=None, repr=False)
    K_main: float | None = None
    fixed_K: dict = field(default_factory=dict)
    roy_published: FitResult | None = None
    error_scale: float = 1.0
    replicas: ReplicaCheck | None = None
    errors: dict = field(default_factory=dict)

    @property
    def aicc(self) -> dict:
        """law -> AICc (None where the fit failed)."""
        return {law: (None if fit is None else fit.aicc) for law, fit in self.fits.items()}

    def ranking(self) -> list[str]:
        """The laws with a fit, best (lowest AICc) first.

        Returns
        -------
        list of str
            The names of the laws whose AICc is finite, in increasing AICc.
        """
        ok = {law: v for law, v in self.aicc.items() if v is not None and np.isfinite(v)}
        return sorted(ok, key=ok.get)

    @property
    def best(self) -> str | None:
        ranking = self.ranking()
        return ranking[0] if ranking and len(ranking) == len(self.fits) else None

    @property
    def beta(self) -> float | None:
        return None if self.softness is None else self.softness.params["beta"]

    @property
    def at_K_main(self) -> pd.DataFrame | None:
        """The rows at the main softness (those the fixed-K fits saw)."""
        if self.table is None or self.K_main is None:
            return None
        return self.table[np.isclose(imposed(self.table, "K"), self.K_main)]


def _try(errors, key, function):
    try:
        return function()
    except ValueError as exc:
        errors[key] = str(exc)
        return None


def _fit(errors, key, table, law, *, error_model, start, tol, fixed=None):
    fit = _try(errors, key, lambda: fit_law(table, law, error_model=error_model, initial=start, tol=tol,
                                            fixed=fixed))
    if fit is not None and not fit.success:
        errors[key] = f"did not converge: {fit.message}"
        fit = None
    return fit


def analyse(table: pd.DataFrame, laws, *, error_model=None, reference: Analysis | None = None,
            fits: dict | None = None, extras: bool = True) -> Analysis:
    """The :class:`Analysis` of a validated table.

    Parameters
    ----------
    table : pandas.DataFrame
        The validated rows to analyse.
    laws : iterable of str
        The laws to fit; the Macaulay law is added when absent (I_1 comes from it).
    error_model : rheology.error_model.ErrorModel, optional
        The error model of the laws' fits (None: the fitted law-misfit floor).
    reference : Analysis, optional
        The analysis of the full data: it gives warm starts, the solver tolerance of refits, the replica
        check's error scale (a resample's duplicated runs are no replicas), the main softness and the fixed-K
        fits, which are reused rather than refitted.
    fits : dict, optional
        Law name -> FitResult of the same rows (the cross-validation's), used as they are instead of refitting.
    extras : bool
        False skips the fixed-K fits and Roy's published a (the leave-one-series-out variants).

    Returns
    -------
    Analysis
        The fits and derived quantities; a quantity the table cannot give is None, with the reason in
        ``errors``.
    """
    laws = list(dict.fromkeys([*laws, MACAULAY]))
    errors = {}
    tol = None if reference is None else REFIT_TOL
    warm = lambda source, law: (None if source is None or source.get(law) is None  # noqa: E731
                                else source[law].starting_point())
    out = {}
    for law in laws:
        if fits is not None and fits.get(law) is not None:
            out[law] = fits[law]
            continue
        out[law] = _fit(errors, law, table, law, error_model=error_model,
                        start=warm(None if reference is None else reference.fits, law), tol=tol)
    macaulay = out[MACAULAY]
    I_1 = None if macaulay is None else macaulay.params["I_1"]
    replicas = reference.replicas if reference is not None else replica_check(table)
    scale = reference.error_scale if reference is not None else replicas.scale
    stat_only = ErrorModel("none") if "mu_err" in table.columns else None
    K_main, fixed_K, roy = None, {}, None
    if extras:
        K_main = reference.K_main if reference is not None and reference.K_main is not None else main_softness(table)
        at_K = table[np.isclose(imposed(table, "K"), K_main)].reset_index(drop=True)
        one_softness = len(at_K) == len(table)
        for law in laws:
            if one_softness:
                fixed_K[law] = out[law]
            elif reference is not None:
                fixed_K[law] = reference.fixed_K.get(law)  # not refitted: see the module docstring
            else:
                fixed_K[law] = _fit(errors, f"{law} at K = {K_main:g}", at_K, law, error_model=error_model,
                                    start=warm(out, law), tol=tol)
        if "roy" in laws:
            start = (reference.roy_published.starting_point() if reference is not None
                     and reference.roy_published is not None else warm(out, "roy"))
            start = None if start is None else {k: v for k, v in start.items() if k != "a"}
            roy = _fit(errors, "roy (a = 1.47)", table, "roy", error_model=error_model, start=start, tol=tol,
                       fixed={"a": ROY_PUBLISHED_A})
    slope_fit = _try(errors, "figure 1", lambda: figure_one(table, error_scale=scale, curvature=reference is None))
    exponent = None if slope_fit is None else _try(errors, "energy exponent", lambda: energy_exponent(slope_fit))
    softness = None
    if macaulay is not None:
        start = {**{k: v for k, v in macaulay.starting_point().items() if k != "floor"}, "beta": 0.5}
        if reference is not None and reference.softness is not None:
            start = reference.softness.starting_point()
        softness = _try(errors, "softness exponent",
                        lambda: softness_exponent(_scaled(table, scale), error_model=stat_only, initial=start,
                                                  tol=tol))
    series = {}  # the series the data chose: a resample tests the same one
    if reference is not None and reference.weakening is not None:
        series = {"C": reference.weakening.C, "K": reference.weakening.K}
    weakening = None if I_1 is None else _try(errors, "weakening",
                                              lambda: weakening_slope(table, I_1, error_scale=scale, **series))
    cohesive = table["C"].to_numpy(float) > 0
    I_min = float(table.loc[cohesive, "I"].min()) if cohesive.any() else float("nan")
    if slope_fit is not None:
        at_K = cohesive & np.isclose(imposed(table, "K"), slope_fit.K)
        if at_K.any():
            I_min = float(table.loc[at_K, "I"].min())
    return Analysis(out, I_1, slope_fit, exponent, softness, weakening, len(table), I_min, table, K_main, fixed_K,
                    roy, scale, replicas, errors)


def _scaled(table: pd.DataFrame, scale: float) -> pd.DataFrame:
    """The table with mu_err multiplied by `scale` (the same table when 1)."""
    if scale == 1.0 or "mu_err" not in table.columns:
        return table
    return table.assign(mu_err=scale * table["mu_err"].to_numpy(float))


__all__ = ["Analysis", "analyse", "MACAULAY", "ROY_PUBLISHED_A"]
