"""The six cohesive friction laws compared in Macaulay & Rognon (2021, ESI section 3), and their registry.

Each law is a plain vectorised function of the inertial number I, the cohesion number C and the softness
K (see :mod:`rheology.numbers`), with its constants as keyword-only parameters, so that it reads like its
equation.  All six share the non-cohesive base law mu_d(I), so that they differ only in their cohesive
corrections.  The registry :data:`LAWS` wraps each function in a :class:`Law` that adds the parameter
defaults and their sources, fitting bounds, the analytic derivative dmu/dI, the viscosity mu/I and the
law's singularities (:attr:`Law.domain`), and registers it with :func:`rheology.law_registry.register_law`.
Roy's law with its published a = 1.47 held is registered as ``roy_published``; this project's extensions
of Macaulay's law (a free softness exponent, a softness-dependent dry friction) live in
:mod:`rheology.laws_softness` and are registered after the six.

Out-of-domain input raises ValueError naming the parameter, the value and the allowed domain:
I <= 0, C < 0, K <= 0, NaN anywhere, I_c >= 1 in Berger's and Mandal's laws, alpha outside (0, 1],
phi missing or outside (0, 1) for Gu's law.

This module imports nothing from lmfit: fitting lives in :mod:`rheology.fit`.
"""
from __future__ import annotations

import json
from importlib import resources

import numpy as np
from numpy.typing import ArrayLike

from .domain import check_in_interval, check_nonnegative, check_positive
from .dry_friction import BASE_PARAMETERS, dmu_d_dI, guess_base, guess_linear, mu_d
from .dry_friction import BASE_SPECS as _BASE
from .dry_friction import START as _START
from .law_registry import LAWS, Law, Parameter, register_law


def _inputs(I, C, K):
    return check_positive("I", I), check_nonnegative("C", C), check_positive("K", K)


# --------------------------------------------------------------------------------------------------
# Macaulay & Rognon (2021), ESI eqs 4-5
# --------------------------------------------------------------------------------------------------
def macaulay(I: ArrayLike, C: ArrayLike, K: ArrayLike, *, mu_s: float, mu_2: float, I_0: float, b: float,
             I_1: float) -> np.ndarray:
    """mu = mu_d(I) g(W, I),  g = 1 + b W/(1 + I_1/I),  W = C K^(1/2)/I   (ESI eqs 4-5).

    Written as g = 1 + b C K^(1/2)/(I + I_1): for I << I_1 it tends to 1 + b C K^(1/2)/I_1 (cohesive-
    strength regime, eq. 6) and for I >> I_1 to 1 + b W (cohesive-energy regime, eq. 7).

    Parameters
    ----------
    I : array_like
        Inertial number, > 0.
    C : array_like
        Cohesion number, >= 0.
    K : array_like
        Softness, > 0.
    mu_s, mu_2, I_0 : float
        The base law :func:`mu_d`.
    b : float
        Strength of the cohesive enhancement.
    I_1 : float
        The inertial number of the crossover between the two regimes.

    Returns
    -------
    numpy.ndarray
        The friction coefficient mu = tau/P, broadcast over I, C and K.

    Examples
    --------
    >>> round(float(macaulay(0.1, 10.0, 1e-3, mu_s=0.26, mu_2=0.9, I_0=0.5, b=0.2, I_1=0.02)), 6)
    0.559917
    """
    I, C, K = _inputs(I, C, K)
    g = 1.0 + b * C * np.sqrt(K) / (I + I_1)
    return mu_d(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0) * g


def _dmacaulay_dI(I, C, K, *, mu_s, mu_2, I_0, b, I_1):
    I, C, K = _inputs(I, C, K)
    X = b * C * np.sqrt(K)
    base = mu_d(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0)
    dbase = dmu_d_dI(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0)
    return dbase * (1.0 + X / (I + I_1)) - base * X / (I + I_1) ** 2


# --------------------------------------------------------------------------------------------------
# Rognon et al. (2008), ESI eq. 8
# --------------------------------------------------------------------------------------------------
def rognon(I: ArrayLike, C: ArrayLike, K: ArrayLike, *, mu_min0: float, mu_minC: float, b0: float,
           bC: float) -> np.ndarray:
    """mu = mu_min(C) + b(C) I with mu_min = mu_min0 + mu_minC C and b = b0 + bC C   (ESI eq. 8).

    ESI section 3.1: "both functions mu_min(C) and b(C) are linearly increasing with C", so the fit
    bounds hold mu_minC >= 0 and bC >= 0.  K is accepted for a uniform signature and does not enter.

    Parameters
    ----------
    I : array_like
        Inertial number, > 0.
    C : array_like
        Cohesion number, >= 0.
    K : array_like
        Softness, > 0.
    mu_min0, mu_minC : float
        mu_min(C) = mu_min0 + mu_minC C.
    b0, bC : float
        b(C) = b0 + bC C.

    Returns
    -------
    numpy.ndarray
        The friction coefficient mu = tau/P, broadcast over I, C and K.

    Examples
    --------
    >>> round(float(rognon(0.1, 10.0, 1e-3, mu_min0=0.26, mu_minC=0.02, b0=1.0, bC=0.0)), 6)
    0.56
    """
    I, C, K = _inputs(I, C, K)
    return (mu_min0 + mu_minC * C) + (b0 + bC * C) * I


def _drognon_dI(I, C, K, *, mu_min0, mu_minC, b0, bC):
    I, C, K = _inputs(I, C, K)
    return np.broadcast_to(b0 + bC * C, np.broadcast(I, C).shape).astype(float)


# --------------------------------------------------------------------------------------------------
# Roy, Luding & Weinhart (2017), ESI eq. 9
# --------------------------------------------------------------------------------------------------
def roy(I: ArrayLike, C: ArrayLike, K: ArrayLike, *, mu_s: float, mu_2: float, I_0: float, a: float,
        K_0: float) -> np.ndarray:
    """mu = mu_d(I) (1 - (K/K_0)^(1/2)) (1 + a C)   (ESI eq. 9; a = 1.47 published).

    Parameters
    ----------
    I : array_like
        Inertial number, > 0.
    C : array_like
        Cohesion number, >= 0.
    K : array_like
        Softness, > 0.
    mu_s, mu_2, I_0 : float
        The base law :func:`mu_d`.
    a : float
        Linear enhancement per unit C.
    K_0 : float
        The softness at which the friction would vanish.

    Returns
    -------
    numpy.ndarray
        The friction coefficient mu = tau/P, broadcast over I, C and K.

    Examples
    --------
    >>> round(float(roy(0.1, 10.0, 1e-3, mu_s=0.26, mu_2=0.9, I_0=0.5, a=1.47, K_0=0.9)), 6)
    5.564778
    """
    I, C, K = _inputs(I, C, K)
    return mu_d(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0) * (1.0 - np.sqrt(K / K_0)) * (1.0 + a * C)


#: Roy, Luding & Weinhart's published enhancement per unit C, as quoted in ESI eq. 9.
ROY_A = 1.47


def roy_published(I: ArrayLike, C: ArrayLike, K: ArrayLike, *, mu_s: float, mu_2: float, I_0: float,
                  K_0: float) -> np.ndarray:
    """Roy's law (ESI eq. 9) with its published a = 1.47 held: mu = mu_d(I) (1 - (K/K_0)^(1/2)) (1 + 1.47 C).

    The same as ``fit_law(table, "roy", fixed={"a": 1.47})``, registered so that the ranking sees Roy's
    law as published beside the refitted one.

    Examples
    --------
    >>> round(float(roy_published(0.1, 10.0, 1e-3, mu_s=0.26, mu_2=0.9, I_0=0.5, K_0=0.9)), 6)
    5.564778
    """
    return roy(I, C, K, mu_s=mu_s, mu_2=mu_2, I_0=I_0, a=ROY_A, K_0=K_0)


def _droy_published_dI(I, C, K, *, mu_s, mu_2, I_0, K_0):
    return _droy_dI(I, C, K, mu_s=mu_s, mu_2=mu_2, I_0=I_0, a=ROY_A, K_0=K_0)


def _roy_domain(I, C, K, *, K_0, **_):
    """Roy's softness factor 1 - (K/K_0)^(1/2) is <= 0 for K >= K_0: no friction left."""
    K = np.broadcast_to(np.asarray(K, float), np.broadcast(I, C, K).shape)
    out = np.full(K.shape, "", dtype=object)
    bad = K >= K_0
    out[bad] = [f"Roy: K = {k:.3g} >= K_0 = {K_0:.3g} (1 - (K/K_0)^(1/2) <= 0)" for k in K[bad]]
    return out


def _droy_dI(I, C, K, *, mu_s, mu_2, I_0, a, K_0):
    I, C, K = _inputs(I, C, K)
    return dmu_d_dI(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0) * (1.0 - np.sqrt(K / K_0)) * (1.0 + a * C)


# --------------------------------------------------------------------------------------------------
# Berger et al. (2016), ESI eq. 11, and Mandal et al. (2020)
# --------------------------------------------------------------------------------------------------
def _cohesive_inertial_number(I, C, a2):
    """I_c = I/(1 + a2 C)^(1/2), required < 1 for ln(1 - I_c) to exist."""
    I_c = I / np.sqrt(1.0 + a2 * C)
    return check_in_interval("I_c = I/(1 + a2 C)^(1/2)", I_c, 0.0, 1.0, high_open=True)


def _singular_I_c(label, I, C, a2):
    """Where I_c = I/(1 + a2 C)^(1/2) >= 1 (ln(1 - I_c) singular): the reason, else ''."""
    I, C = np.broadcast_arrays(np.asarray(I, float), np.asarray(C, float))
    I_c = I / np.sqrt(1.0 + a2 * C)
    out = np.full(I.shape, "", dtype=object)
    bad = I_c >= 1.0
    out[bad] = [f"{label}: I_c = {v:.3g} >= 1 (log singular)" for v in I_c[bad]]
    return out


def _berger_domain(I, C, K, *, a2, **_):
    return _singular_I_c("Berger", I, C, a2)


def _mandal_domain(I, C, K, *, alpha, a2, **_):
    alpha = np.asarray(alpha, float)
    C_eff = np.asarray(C, float) ** 1.5 * np.sqrt(np.asarray(K, float)) / np.clip(alpha, 1e-300, None) ** 0.25
    return _singular_I_c("Mandal", I, C_eff, a2)


def _berger_form(I, C, *, mu_s, mu_2, I_0, a0, a1, a2):
    I_c = _cohesive_inertial_number(I, C, a2)
    return mu_d(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0) + a0 * C / (1.0 - a1 * np.log1p(-I_c))


def _dberger_form_dI(I, C, *, mu_s, mu_2, I_0, a0, a1, a2):
    s = np.sqrt(1.0 + a2 * C)
    I_c = _cohesive_inertial_number(I, C, a2)
    D = 1.0 - a1 * np.log1p(-I_c)
    return dmu_d_dI(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0) - a0 * C * a1 / (D**2 * (1.0 - I_c) * s)


def berger(I: ArrayLike, C: ArrayLike, K: ArrayLike, *, mu_s: float, mu_2: float, I_0: float, a0: float,
           a1: float, a2: float) -> np.ndarray:
    """mu = mu_d(I) + a0 C/(1 - a1 ln(1 - I_c)),  I_c = I/(1 + a2 C)^(1/2)   (ESI eq. 11).

    K is accepted for a uniform signature and does not enter.  I_c must be < 1.

    Parameters
    ----------
    I : array_like
        Inertial number, > 0.
    C : array_like
        Cohesion number, >= 0.
    K : array_like
        Softness, > 0.
    mu_s, mu_2, I_0 : float
        The base law :func:`mu_d`.
    a0, a1, a2 : float
        The cohesive term's amplitude, its rate dependence and the cohesive inertial number's scale.

    Returns
    -------
    numpy.ndarray
        The friction coefficient mu = tau/P, broadcast over I, C and K.

    Examples
    --------
    >>> round(float(berger(0.1, 10.0, 1e-3, mu_s=0.26, mu_2=0.9, I_0=0.5, a0=0.05, a1=1.0, a2=1.0)), 6)
    0.851814
    """
    I, C, K = _inputs(I, C, K)
    return _berger_form(I, C, mu_s=mu_s, mu_2=mu_2, I_0=I_0, a0=a0, a1=a1, a2=a2)


def _dberger_dI(I, C, K, *, mu_s, mu_2, I_0, a0, a1, a2):
    I, C, K = _inputs(I, C, K)
    return _dberger_form_dI(I, C, mu_s=mu_s, mu_2=mu_2, I_0=I_0, a0=a0, a1=a1, a2=a2)


def effective_cohesion_number(C: ArrayLike, K: ArrayLike, alpha: ArrayLike) -> np.ndarray:
    """C_eff = C^(3/2) K^(1/2)/alpha^(1/4)   (Mandal et al. 2020, as quoted in ESI section 3.4).

    alpha is the dissipation coefficient of :func:`rheology.numbers.dissipation_coefficient`, in (0, 1].

    Examples
    --------
    >>> round(float(effective_cohesion_number(10.0, 1e-3, 0.2)), 6)
    1.495349
    """
    C = check_nonnegative("C", C)
    K = check_positive("K", K)
    alpha = check_in_interval("alpha", alpha, 0.0, 1.0, low_open=True)
    return C**1.5 * np.sqrt(K) / alpha**0.25


def mandal(I: ArrayLike, C: ArrayLike, K: ArrayLike, *, alpha: ArrayLike, mu_s: float, mu_2: float, I_0: float,
           a0: float, a1: float, a2: float) -> np.ndarray:
    """Berger's form (ESI eq. 11) with C replaced everywhere by C_eff = C^(3/2) K^(1/2)/alpha^(1/4).

    Parameters
    ----------
    I : array_like
        Inertial number, > 0.
    C : array_like
        Cohesion number, >= 0.
    K : array_like
        Softness, > 0.
    alpha : array_like
        Dissipation coefficient alpha(e), in (0, 1] (an input, not fitted).
    mu_s, mu_2, I_0 : float
        The base law :func:`mu_d`.
    a0, a1, a2 : float
        As in :func:`berger`, with C_eff for C.

    Returns
    -------
    numpy.ndarray
        The friction coefficient mu = tau/P, broadcast over I, C and K.

    Examples
    --------
    >>> round(float(mandal(0.1, 10.0, 1e-3, alpha=0.2, mu_s=0.26, mu_2=0.9, I_0=0.5, a0=0.5, a1=1.0, a2=1.0)), 6)
    1.068447
    """
    I, C, K = _inputs(I, C, K)
    C_eff = effective_cohesion_number(C, K, alpha)
    return _berger_form(I, C_eff, mu_s=mu_s, mu_2=mu_2, I_0=I_0, a0=a0, a1=a1, a2=a2)


def _dmandal_dI(I, C, K, *, alpha, mu_s, mu_2, I_0, a0, a1, a2):
    I, C, K = _inputs(I, C, K)
    C_eff = effective_cohesion_number(C, K, alpha)
    return _dberger_form_dI(I, C_eff, mu_s=mu_s, mu_2=mu_2, I_0=I_0, a0=a0, a1=a1, a2=a2)


# --------------------------------------------------------------------------------------------------
# Gu, Chialvo & Sundaresan (2014), ESI eq. 12
# --------------------------------------------------------------------------------------------------
def _solid_fraction(phi):
    if phi is None:
        raise ValueError("phi (solid fraction) is required by Gu's law; allowed: phi in (0, 1)")
    return check_in_interval("phi", phi, 0.0, 1.0, low_open=True, high_open=True)


def gu(I: ArrayLike, C: ArrayLike, K: ArrayLike, *, phi: ArrayLike, mu_s: float, mu_2: float, I_0: float,
       a0: float, a1: float, a2: float, a3: float, a4: float) -> np.ndarray:
    """mu = mu_d(I) + a0/(I K^(1/2)/a1 + 1)^(3/2) + a2 phi (phi - a3) C/(I/(a4 C^(1/2)) + 1)   (ESI eq. 12).

    The last term is evaluated as a2 phi (phi - a3) C a4 C^(1/2)/(I + a4 C^(1/2)), equal for C > 0 and
    regular at C = 0, where it vanishes.  phi is the measured solid fraction, an input, not a parameter.

    Parameters
    ----------
    I : array_like
        Inertial number, > 0.
    C : array_like
        Cohesion number, >= 0.
    K : array_like
        Softness, > 0.
    phi : array_like
        Solid fraction, in (0, 1) (an input, not fitted).
    mu_s, mu_2, I_0 : float
        The base law :func:`mu_d`.
    a0, a1 : float
        The softness term's amplitude and scale.
    a2, a3, a4 : float
        The cohesion term's amplitude, its solid-fraction offset and its rate scale.

    Returns
    -------
    numpy.ndarray
        The friction coefficient mu = tau/P, broadcast over I, C and K.

    Examples
    --------
    >>> round(float(gu(0.1, 10.0, 1e-3, phi=0.8, mu_s=0.26, mu_2=0.9, I_0=0.5, a0=0.05, a1=0.01, a2=0.5,
    ...                a3=0.5, a4=1.0)), 6)
    1.562994
    """
    I, C, K = _inputs(I, C, K)
    phi = _solid_fraction(phi)
    sqrtC = np.sqrt(C)
    softness_term = a0 / (I * np.sqrt(K) / a1 + 1.0) ** 1.5
    cohesion_term = a2 * phi * (phi - a3) * C * a4 * sqrtC / (I + a4 * sqrtC)
    return mu_d(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0) + softness_term + cohesion_term


def _dgu_dI(I, C, K, *, phi, mu_s, mu_2, I_0, a0, a1, a2, a3, a4):
    """Partial derivative at fixed phi."""
    I, C, K = _inputs(I, C, K)
    phi = _solid_fraction(phi)
    sqrtC, sqrtK = np.sqrt(C), np.sqrt(K)
    dsoft = -1.5 * a0 * (sqrtK / a1) / (I * sqrtK / a1 + 1.0) ** 2.5
    dcoh = -a2 * phi * (phi - a3) * C * a4 * sqrtC / (I + a4 * sqrtC) ** 2
    return dmu_d_dI(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0) + dsoft + dcoh


# --------------------------------------------------------------------------------------------------
# The registry
# --------------------------------------------------------------------------------------------------
#: The six laws of the seed (ESI section 3), in its order.
SEED_LAWS = tuple(
    register_law(law)
    for law in (
        Law(name="macaulay", function=macaulay, derivative=_dmacaulay_dI, dry_guess=guess_base,
            parameter_specs=_BASE + (
                Parameter("b", 0.2, (0.0, 100.0), _START),
                Parameter("I_1", 0.02, (1e-5, 10.0), _START),
            ),
            equation="mu = mu_d(I) (1 + b W/(1 + I_1/I)), W = C K^(1/2)/I",
            citation="Macaulay & Rognon 2021, ESI eqs 4-5"),
        Law(name="rognon", function=rognon, derivative=_drognon_dI, dry_guess=guess_linear,
            parameter_specs=(
                Parameter("mu_min0", 0.26, (-1.0, 2.0), _START),
                Parameter("mu_minC", 0.02, (0.0, 5.0), _START + "; >= 0: mu_min(C) increases (ESI section 3.1)"),
                Parameter("b0", 1.0, (-10.0, 20.0), _START),
                Parameter("bC", 0.01, (0.0, 20.0), _START + "; >= 0: b(C) increases (ESI section 3.1)"),
            ),
            equation="mu = (mu_min0 + mu_minC C) + (b0 + bC C) I, mu_minC >= 0, bC >= 0",
            citation="Rognon et al. 2008, ESI eq. 8 and section 3.1"),
        Law(name="roy", function=roy, derivative=_droy_dI, dry_guess=guess_base, domain=_roy_domain,
            parameter_specs=_BASE + (
                Parameter("a", 1.47, (0.0, 100.0), "published: Roy et al. 2017, quoted in ESI eq. 9"),
                Parameter("K_0", 0.9, (1e-3, 100.0), "recalled, unverified: Roy et al. 2017, K_0 ~ 0.9 "
                          "(docs/references.rst)"),
            ),
            equation="mu = mu_d(I) (1 - (K/K_0)^(1/2)) (1 + a C)", citation="Roy, Luding & Weinhart 2017, ESI eq. 9"),
        Law(name="berger", function=berger, derivative=_dberger_dI, dry_guess=guess_base, domain=_berger_domain,
            parameter_specs=_BASE + (
                Parameter("a0", 0.05, (0.0, 10.0), _START),
                Parameter("a1", 1.0, (0.0, 1000.0), _START),
                Parameter("a2", 1.0, (0.0, 1000.0), _START),
            ),
            equation="mu = mu_d(I) + a0 C/(1 - a1 ln(1 - I_c)), I_c = I/(1 + a2 C)^(1/2)",
            citation="Berger et al. 2016, ESI eq. 11"),
        Law(name="mandal", function=mandal, derivative=_dmandal_dI, dry_guess=guess_base, extra_inputs=("alpha",),
            domain=_mandal_domain,
            parameter_specs=_BASE + (
                Parameter("a0", 0.5, (0.0, 100.0), _START),
                Parameter("a1", 1.0, (0.0, 1000.0), _START),
                Parameter("a2", 1.0, (0.0, 1000.0), _START),
            ),
            equation="Berger's form with C -> C_eff = C^(3/2) K^(1/2)/alpha^(1/4)",
            citation="Mandal, Nicolas & Pouliquen 2020, ESI section 3.4"),
        Law(name="gu", function=gu, derivative=_dgu_dI, dry_guess=guess_base, extra_inputs=("phi",),
            parameter_specs=_BASE + (
                Parameter("a0", 0.05, (-5.0, 5.0), _START),
                Parameter("a1", 0.01, (1e-6, 100.0), _START),
                Parameter("a2", 0.5, (-100.0, 100.0), _START),
                Parameter("a3", 0.5, (-5.0, 5.0), _START),
                Parameter("a4", 1.0, (1e-6, 1000.0), _START),
            ),
            equation="mu = mu_d(I) + a0/(I K^(1/2)/a1 + 1)^(3/2) + a2 phi (phi - a3) C/(I/(a4 C^(1/2)) + 1)",
            citation="Gu, Chialvo & Sundaresan 2014, ESI eq. 12"),
    )
)

#: Roy's law with its published a = 1.47 held, registered beside the refitted one.
ROY_PUBLISHED = register_law(
    Law(name="roy_published", function=roy_published, derivative=_droy_published_dI, dry_guess=guess_base,
        domain=_roy_domain,
        parameter_specs=_BASE + (
            Parameter("K_0", 0.9, (1e-3, 100.0), "recalled, unverified: Roy et al. 2017, K_0 ~ 0.9 "
                      "(docs/references.rst)"),
        ),
        equation="mu = mu_d(I) (1 - (K/K_0)^(1/2)) (1 + 1.47 C)",
        citation="Roy, Luding & Weinhart 2017, ESI eq. 9, with the published a = 1.47 held"))

from .laws_softness import SOFTNESS_LAWS  # noqa: E402  (this project's extensions, registered after the six)


def with_fitted_defaults(laws: dict, path) -> dict:
    """Replace every default that is not a published constant by its value fitted to this project's DEM
    dataset, when `rheology/fitted_defaults.json` exists (written by scripts/fit_defaults.py, which names
    the dataset, command and version that each value comes from)."""
    if not path.is_file():
        return laws
    record = json.loads(path.read_text())
    source = f"fit to {record['dataset']} ({record['command']}, version {record['version']})"
    out = dict(laws)
    for name, values in record["laws"].items():
        if name not in laws:
            continue
        law = laws[name]
        kept = {p.name for p in law.parameter_specs if p.source.startswith("published")}
        inside = {k: v for k, v in values.items() if k not in kept and k in law.bounds
                  and law.bounds[k][0] <= v <= law.bounds[k][1]}  # a value outside today's bounds is stale
        out[name] = law.with_defaults(inside, source)
    return out


FITTED_DEFAULTS = "fitted_defaults.json"
LAWS.update(with_fitted_defaults(dict(LAWS), resources.files("rheology") / FITTED_DEFAULTS))

__all__ = ["LAWS", "SEED_LAWS", "SOFTNESS_LAWS", "register_law", "roy_published", "ROY_A", "Law", "Parameter", "mu_d",
           "guess_base", "guess_linear", "BASE_PARAMETERS", "dmu_d_dI", "macaulay", "rognon", "roy", "berger",
           "mandal", "gu", "effective_cohesion_number"]
