"""The non-cohesive base law mu_d(I) that the cohesive laws share, and starting guesses from dry rows.

Written once here so that :mod:`rheology.laws` (the seed's six laws) and :mod:`rheology.laws_softness`
(this project's extensions) build on the same mu_d and the same parameter specifications.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import least_squares

from .domain import check_positive
from .law_registry import Parameter


# --------------------------------------------------------------------------------------------------
# mu_d(I): the non-cohesive base law
# --------------------------------------------------------------------------------------------------
def mu_d(I: ArrayLike, *, mu_s: float, mu_2: float, I_0: float) -> np.ndarray:
    """mu_d(I) = mu_s + (mu_2 - mu_s)/(1 + I_0/I)   (Jop, Forterre & Pouliquen 2006 form).

    Written as mu_s + (mu_2 - mu_s) I/(I + I_0), which is regular as I -> 0 (mu_d -> mu_s).

    Parameters
    ----------
    I : array_like
        Inertial number, > 0.
    mu_s, mu_2 : float
        Friction at I -> 0 and I -> infinity.
    I_0 : float
        The inertial number half-way between them.

    Returns
    -------
    numpy.ndarray
        The non-cohesive friction coefficient.

    Examples
    --------
    >>> round(float(mu_d(0.1, mu_s=0.26, mu_2=0.9, I_0=0.5)), 6)
    0.366667
    """
    I = check_positive("I", I)
    return mu_s + (mu_2 - mu_s) * I / (I + I_0)


def dmu_d_dI(I: ArrayLike, *, mu_s: float, mu_2: float, I_0: float) -> np.ndarray:
    """d mu_d/dI = (mu_2 - mu_s) I_0/(I + I_0)^2."""
    I = check_positive("I", I)
    return (mu_2 - mu_s) * I_0 / (I + I_0) ** 2


# --------------------------------------------------------------------------------------------------
# Starting guesses from the non-cohesive rows (each law's `dry_guess`)
# --------------------------------------------------------------------------------------------------
BASE_PARAMETERS = ("mu_s", "mu_2", "I_0")


def guess_base(I, mu, law) -> dict:
    """mu_s, mu_2, I_0 of mu_d(I) fitted (bounded least squares, from the law's defaults) to rows with
    C = 0; {} when the fit fails.  The guess of every law built on mu_d."""
    specs = [p for p in law.parameter_specs if p.name in BASE_PARAMETERS]
    low = np.array([p.bounds[0] for p in specs])
    high = np.array([p.bounds[1] for p in specs])
    start = np.clip([p.default for p in specs], low + 1e-3 * (high - low), high - 1e-3 * (high - low))

    def residual(x):
        return mu_d(I, **dict(zip(BASE_PARAMETERS, x))) - mu

    out = least_squares(residual, start, bounds=(low, high))
    return {name: float(v) for name, v in zip(BASE_PARAMETERS, out.x)} if out.success else {}


def guess_linear(I, mu, law) -> dict:
    """mu_min0 and b0 of Rognon's law, the straight line through the rows with C = 0."""
    slope, intercept = np.polyfit(I, mu, 1)
    return {"mu_min0": float(intercept), "b0": float(slope)}


START = "starting value, no published constant for 2D disks (replaced by a fit to this project's DEM data)"
BASE_SPECS = (
    Parameter("mu_s", 0.26, (0.0, 2.0), "starting value: 2D frictional disks, mu(I -> 0) ~ 0.25-0.30 "
              "(da Cruz et al. 2005, recalled; docs/references.rst)"),
    Parameter("mu_2", 0.90, (0.0, 5.0), START),
    Parameter("I_0", 0.50, (1e-4, 10.0), START),
)


__all__ = ["mu_d", "dmu_d_dI", "guess_base", "guess_linear", "BASE_PARAMETERS", "BASE_SPECS", "START"]
