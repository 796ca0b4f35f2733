"""Two extensions of Macaulay's law in softness K: this project's own, not published laws.

The DEM data of this project do not collapse on Macaulay's W = C K^(1/2)/I: the cohesive enhancement
scales as K^beta with beta about 0.3, and the dry friction itself falls with K (at I = 0.3, mu = 0.542,
0.517 and 0.470 at K = 1e-4, 1e-3 and 1e-2), which every law with a K-independent mu_d(I) carries as
misfit (issue 18).  Each extension frees one of these two assumptions and keeps the rest of Macaulay &
Rognon's law (ESI eqs 4-5)::

    macaulay_beta:  mu = mu_d(I) (1 + b C K^beta/(I + I_1)),      W = C K^beta/I, beta in [0, 1]
    macaulay_kdry:  mu = mu_d(I, K) (1 + b C K^(1/2)/(I + I_1)),
                    mu_d(I, K) = mu_s + (mu_2 - mu_s) (1 - (K/K_d)^(1/2)) I/(I + I_0)

beta = 1/2 gives Macaulay's law back, and so does K_d -> infinity.  The softness factor 1 - (K/K_d)^(1/2)
has the shape of Roy, Luding & Weinhart's (2017, ESI eq. 9), here on the rate-dependent part of mu_d only:
in the data the dry friction's K-dependence grows with I (mu at I = 0.02 changes by 4 % from K = 1e-4 to
1e-2, at I = 0.3 by 13 %), while mu_s, the friction at I -> 0, is the same.  Both are registered in
:data:`rheology.laws.LAWS` like the six.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .domain import check_nonnegative, check_positive
from .dry_friction import BASE_SPECS, START, dmu_d_dI, guess_base, mu_d
from .law_registry import Law, Parameter, register_law

_OURS = "this project's extension of Macaulay & Rognon 2021 (ESI eqs 4-5), not a published law"


def _inputs(I, C, K):
    return check_positive("I", I), check_nonnegative("C", C), check_positive("K", K)


def macaulay_beta(I: ArrayLike, C: ArrayLike, K: ArrayLike, *, mu_s: float, mu_2: float, I_0: float, b: float,
                  I_1: float, beta: float) -> np.ndarray:
    """mu = mu_d(I) (1 + b W/(1 + I_1/I)),  W = C K^beta/I: Macaulay's law with a free softness exponent.

    Written as 1 + b C K^beta/(I + I_1); beta = 1/2 is Macaulay & Rognon's W (ESI eqs 4-5).  This
    project's extension, not a published law.

    Parameters
    ----------
    I, C, K : array_like
        Inertial number (> 0), cohesion number (>= 0), softness (> 0).
    mu_s, mu_2, I_0 : float
        The base law :func:`rheology.dry_friction.mu_d`.
    b, I_1 : float
        The cohesive enhancement's strength and crossover inertial number, as in Macaulay's law.
    beta : float
        The softness exponent of W, in [0, 1].

    Returns
    -------
    numpy.ndarray
        The friction coefficient mu = tau/P.

    Examples
    --------
    >>> round(float(macaulay_beta(0.1, 10.0, 1e-3, mu_s=0.26, mu_2=0.9, I_0=0.5, b=0.2, I_1=0.02, beta=0.5)), 6)
    0.559917
    """
    I, C, K = _inputs(I, C, K)
    return mu_d(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0) * (1.0 + b * C * K**beta / (I + I_1))


def _dmacaulay_beta_dI(I, C, K, *, mu_s, mu_2, I_0, b, I_1, beta):
    I, C, K = _inputs(I, C, K)
    X = b * C * K**beta
    return (dmu_d_dI(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0) * (1.0 + X / (I + I_1))
            - mu_d(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0) * X / (I + I_1) ** 2)


def softened_dry_friction(I: ArrayLike, K: ArrayLike, *, mu_s: float, mu_2: float, I_0: float,
                          K_d: float) -> np.ndarray:
    """mu_d(I, K) = mu_s + (mu_2 - mu_s) (1 - (K/K_d)^(1/2)) I/(I + I_0): the dry friction of soft grains.

    The rate-dependent part of mu_d (Jop, Forterre & Pouliquen 2006 form) weakened by Roy et al.'s (2017)
    softness factor; K_d -> infinity is mu_d(I).  This project's extension; K < K_d is its domain.

    Examples
    --------
    >>> round(float(softened_dry_friction(0.1, 1e-3, mu_s=0.26, mu_2=0.9, I_0=0.5, K_d=0.1)), 6)
    0.356
    """
    I, K = check_positive("I", I), check_positive("K", K)
    return mu_s + (mu_2 - mu_s) * (1.0 - np.sqrt(K / K_d)) * I / (I + I_0)


def macaulay_kdry(I: ArrayLike, C: ArrayLike, K: ArrayLike, *, mu_s: float, mu_2: float, I_0: float, K_d: float,
                  b: float, I_1: float) -> np.ndarray:
    """mu = mu_d(I, K) (1 + b C K^(1/2)/(I + I_1)): Macaulay's law on a softness-dependent dry friction.

    mu_d(I, K) is :func:`softened_dry_friction`.  This project's extension, not a published law.

    Parameters
    ----------
    I, C, K : array_like
        Inertial number (> 0), cohesion number (>= 0), softness (> 0).
    mu_s, mu_2, I_0 : float
        The dry friction at I -> 0 and I -> infinity (of rigid grains), and its half-way inertial number.
    K_d : float
        The softness at which the rate dependence of the dry friction would vanish (K < K_d).
    b, I_1 : float
        As in Macaulay's law.

    Returns
    -------
    numpy.ndarray
        The friction coefficient mu = tau/P.

    Examples
    --------
    >>> round(float(macaulay_kdry(0.1, 10.0, 1e-3, mu_s=0.26, mu_2=0.9, I_0=0.5, K_d=1e12, b=0.2, I_1=0.02)), 5)
    0.55992
    """
    I, C, K = _inputs(I, C, K)
    return softened_dry_friction(I, K, mu_s=mu_s, mu_2=mu_2, I_0=I_0, K_d=K_d) * (1.0 + b * C * np.sqrt(K) / (I + I_1))


def _dmacaulay_kdry_dI(I, C, K, *, mu_s, mu_2, I_0, K_d, b, I_1):
    I, C, K = _inputs(I, C, K)
    X = b * C * np.sqrt(K)
    base = softened_dry_friction(I, K, mu_s=mu_s, mu_2=mu_2, I_0=I_0, K_d=K_d)
    dbase = (mu_2 - mu_s) * (1.0 - np.sqrt(K / K_d)) * I_0 / (I + I_0) ** 2
    return dbase * (1.0 + X / (I + I_1)) - base * X / (I + I_1) ** 2


def _kdry_domain(I, C, K, *, K_d, **_):
    """K >= K_d turns the dry friction's rate dependence round (mu_d falling with I): outside the law."""
    K = np.broadcast_to(np.asarray(K, float), np.broadcast(I, C, K).shape)
    out = np.full(K.shape, "", dtype=object)
    bad = K >= K_d
    out[bad] = [f"macaulay_kdry: K = {k:.3g} >= K_d = {K_d:.3g} (1 - (K/K_d)^(1/2) <= 0)" for k in K[bad]]
    return out


_COHESIVE = (Parameter("b", 0.2, (0.0, 100.0), START), Parameter("I_1", 0.02, (1e-5, 10.0), START))

SOFTNESS_LAWS = (
    register_law(Law(
        name="macaulay_beta", function=macaulay_beta, derivative=_dmacaulay_beta_dI, dry_guess=guess_base,
        parameter_specs=BASE_SPECS + _COHESIVE + (
            Parameter("beta", 0.5, (0.0, 1.0), "starting value: 1/2 is Macaulay & Rognon's W"),),
        equation="mu = mu_d(I) (1 + b W/(1 + I_1/I)), W = C K^beta/I", citation=_OURS)),
    register_law(Law(
        name="macaulay_kdry", function=macaulay_kdry, derivative=_dmacaulay_kdry_dI, dry_guess=guess_base,
        domain=_kdry_domain,
        parameter_specs=BASE_SPECS + (
            Parameter("K_d", 0.1, (1e-4, 1e6), "starting value: the dry friction of this project's DEM data "
                      "(the rate-dependent part 25 % lower at K = 1e-2 than at 1e-4)"),) + _COHESIVE,
        equation="mu = mu_d(I, K) (1 + b W/(1 + I_1/I)), W = C K^(1/2)/I, "
                 "mu_d(I, K) = mu_s + (mu_2 - mu_s) (1 - (K/K_d)^(1/2)) I/(I + I_0)",
        citation=_OURS + "; softness factor shaped like Roy, Luding & Weinhart 2017, ESI eq. 9")),
)

__all__ = ["macaulay_beta", "macaulay_kdry", "softened_dry_friction", "SOFTNESS_LAWS"]
