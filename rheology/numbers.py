"""Dimensionless numbers and time scales of cohesive plane shear: the one place they are defined.

Conventions (Macaulay & Rognon 2021, ESI section 2): grains are cylinders of height d, so a stress is a
force per area and a grain of diameter d has mass rho*(pi d^2/4)*d.  Reduced units: mean diameter d = 1,
grain density rho = 1, imposed pressure P = 1.  Every other module takes these numbers from here.

==========================  ==========================  ===========================
number                      definition                  as time scales (section 2)
==========================  ==========================  ===========================
inertial number I           gdot d sqrt(rho/P)          t_i / t_gdot
cohesion number C           f0 / (P d^2)                (t_i / t_c)^2
softness K                  P d / k                     (t_k / t_i)^2
cohesion-energy number W    C K^(1/2) / I               t_k t_gdot / t_c^2
==========================  ==========================  ===========================

W is the Hookean contact's: W^2 = 2 w0/(P d^3 I^2) with the bond energy w0 = f0^2/(2k).  The same
normalisation with the bond energy of the other contact families (docs/equations.rst, D10) gives the seed's
eqs 2 and 3 (section "Adhesion models"), :func:`dmt_energy_number` and :func:`capillary_energy_number`;
:func:`energy_number` picks the one of a contact model (:data:`CONTACTS`, :data:`ADHESIONS`).

The effective viscosity of a steady flow is eta = tau/gdot = mu P/gdot (:func:`viscosity`); made
dimensionless with d (rho P)^(1/2) it is mu/I (:func:`reduced_viscosity`), the form the laws give
(:meth:`rheology.law_registry.Law.viscosity`) and the DEM rows carry (``eta``, ``eta_reduced``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .domain import check_in_interval, check_nonnegative, check_positive


def inertial_number(shear_rate: ArrayLike, P: float = 1.0, d: float = 1.0, rho: float = 1.0) -> np.ndarray:
    """I = gdot d sqrt(rho/P): shear time against inertial rearrangement time.

    Parameters
    ----------
    shear_rate : array_like
        Shear rate gdot.
    P : float
        Pressure (> 0).
    d : float
        Grain diameter.
    rho : float
        Grain density.

    Returns
    -------
    numpy.ndarray
        The inertial number.

    Examples
    --------
    >>> float(inertial_number(0.1))
    0.1
    """
    check_positive("P", P)
    return np.asarray(shear_rate) * d * np.sqrt(rho / P)


def cohesion_number(f0: ArrayLike, P: float = 1.0, d: float = 1.0) -> np.ndarray:
    """C = f0/(P d^2): adhesion force against the confining force on a grain.

    Parameters
    ----------
    f0 : array_like
        Adhesion force (constant while in contact).
    P : float
        Pressure (> 0).
    d : float
        Grain diameter.

    Returns
    -------
    numpy.ndarray
        The cohesion number.
    """
    check_positive("P", P)
    return np.asarray(f0) / (P * d**2)


def softness(k: ArrayLike, P: float = 1.0, d: float = 1.0) -> np.ndarray:
    """K = P d/k: the grain deflection under the confining force, in diameters.

    Parameters
    ----------
    k : array_like
        Normal contact stiffness (> 0).
    P : float
        Pressure.
    d : float
        Grain diameter.

    Returns
    -------
    numpy.ndarray
        The softness.
    """
    check_positive("k", k)
    return P * d / np.asarray(k)


def cohesion_energy_number(I: ArrayLike, C: ArrayLike, K: ArrayLike) -> np.ndarray:
    """W = C K^(1/2)/I (seed eqs 4-5): bond energy against the kinetic energy of the flow.

    W does not depend on P: W = f0/(gdot d^(5/2) sqrt(rho k)).

    Examples
    --------
    >>> round(float(cohesion_energy_number(0.1, 10.0, 1e-2)), 12)
    10.0
    """
    I, C, K = check_positive("I", I), check_nonnegative("C", C), check_positive("K", K)
    return C * np.sqrt(K) / I


# ---- contact models (dem.contact) and their cohesion-energy numbers ----------------------------------

CONTACTS = ("hookean", "hertz")  # normal elasticity: F^e = k delta, or (4/3) E* R*^(1/2) delta^(3/2)
ADHESIONS = ("constant", "capillary")  # f0 while in contact (DMT with Hertz), or a bridge to s = d_rup
DEFAULT_MODEL = ("hookean", "constant")  # the seed's model, which tables without these columns hold
# W^DMT = DMT_PREFACTOR C^(5/6) K^(1/3)/I: (2/5^(1/2)) (3/2)^(1/3), for the mean pair R* = d/4, K = P/E*
DMT_PREFACTOR = 2.0 / math.sqrt(5.0) * 1.5 ** (1.0 / 3.0)


def dmt_energy_number(I: ArrayLike, C: ArrayLike, K: ArrayLike) -> np.ndarray:
    """W^DMT = (2/5^(1/2)) (3/2)^(1/3) C^(5/6) K^(1/3)/I = 1.0239 C^(5/6) K^(1/3)/I (seed eq. 2).

    The Hertz contact with constant adhesion f0 (DMT) of the mean pair, R* = d/4, so that
    F^e = (2/3) E* d^(1/2) delta^(3/2), sits at delta_eq/d = (3 C K/2)^(2/3) (K = P/E*) and stores
    w0 = (2/5) f0 delta_eq there, the seed's bond energy (2/5) E d^3 (C K_s)^(5/3) written with its
    modulus E = (2/3) E* and K_s = P/E = 3K/2; then W^DMT^2 = 2 w0/(P d^3 I^2), the normalisation that
    gives the Hookean W from w0 = f0^2/(2k).  The work to pull the pair apart from delta_eq, the depth of
    its potential well, is (3/5) f0 delta_eq = (3/2) w0: that choice multiplies W^DMT by (3/2)^(1/2).
    docs/equations.rst, D10.

    Examples
    --------
    >>> round(float(dmt_energy_number(0.1, 1.0, 1e-3)), 4)
    1.0239
    """
    I, C, K = check_positive("I", I), check_nonnegative("C", C), check_positive("K", K)
    return DMT_PREFACTOR * C ** (5.0 / 6.0) * K ** (1.0 / 3.0) / I


def capillary_energy_number(I: ArrayLike, C: ArrayLike, rupture: ArrayLike) -> np.ndarray:
    """W^cap = (C d_rup/d)^(1/2)/I (seed eq. 3), independent of the stiffness.

    A capillary bridge of the linear law F = f0 (1 - s/d_rup) across a gap s (dem.contact) stores
    w0 = f0 d_rup/2 between contact and rupture; W^cap^2 = 2 w0/(P d^3 I^2).  The bond's part in contact
    (f0^2/(2k) or (3/5) f0 delta_eq) is left out: it is smaller by the ratio of the overlap to d_rup.
    ``rupture`` is d_rup/d.  docs/equations.rst, D10.

    Examples
    --------
    >>> round(float(capillary_energy_number(0.1, 1.0, 0.04)), 6)
    2.0
    """
    I, C = check_positive("I", I), check_nonnegative("C", C)
    rupture = check_positive("rupture", rupture)
    return np.sqrt(C * rupture) / I


def check_model(contact: str, adhesion: str, rupture: float = 0.0) -> None:
    """Raise ValueError unless (contact, adhesion, rupture) is a contact model of dem.contact: rupture
    (d_rup/d) > 0 for a capillary bridge and 0 otherwise."""
    if contact not in CONTACTS:
        raise ValueError(f"contact = {contact!r} is not a contact law; allowed: {', '.join(CONTACTS)}")
    if adhesion not in ADHESIONS:
        raise ValueError(f"adhesion = {adhesion!r} is not an adhesion model; allowed: {', '.join(ADHESIONS)}")
    if adhesion == "capillary":
        check_in_interval("rupture", rupture, 0.0, 1.0, low_open=True, high_open=True)
    elif rupture != 0:
        raise ValueError(f"rupture = {rupture!r} is out of range; allowed: 0 with adhesion = 'constant' "
                         f"(the rupture distance is that of a capillary bridge)")


def energy_number(I: ArrayLike, C: ArrayLike, K: ArrayLike, *, contact: str = "hookean",
                  adhesion: str = "constant", rupture: ArrayLike = 0.0) -> np.ndarray:
    """The cohesion-energy number of a contact model: W (Hookean, constant f0), W^DMT (Hertz, constant
    f0) or W^cap (a capillary bridge of rupture distance d_rup = rupture d, either elasticity).

    Examples
    --------
    >>> float(energy_number(0.1, 10.0, 1e-2))
    10.0
    >>> round(float(energy_number(0.1, 1.0, 1e-3, contact="hertz")), 4)
    1.0239
    """
    reach = np.asarray(rupture, dtype=float)
    for value in {float(reach.min()), float(reach.max())}:
        check_model(contact, adhesion, value)
    if adhesion == "capillary":
        return capillary_energy_number(I, C, rupture)
    if contact == "hertz":
        return dmt_energy_number(I, C, K)
    return cohesion_energy_number(I, C, K)


def viscosity(mu: ArrayLike, P: ArrayLike, shear_rate: ArrayLike) -> np.ndarray:
    """eta = tau/gdot = mu P/gdot: the effective (shear) viscosity of a steady flow.

    Parameters
    ----------
    mu : float or array_like
        Friction coefficient tau/P.
    P : float or array_like
        Pressure (P0 = 1 in reduced units).
    shear_rate : float or array_like
        Shear rate gdot (> 0).

    Returns
    -------
    numpy.ndarray or float
        eta, in units of P t_i (rho^(1/2) P^(1/2) d in reduced units).

    Examples
    --------
    >>> float(viscosity(0.5, 1.0, 0.1))
    5.0
    """
    check_positive("shear_rate", shear_rate)
    return np.asarray(mu) * np.asarray(P) / np.asarray(shear_rate)


def reduced_viscosity(mu: ArrayLike, I: ArrayLike) -> np.ndarray:
    """eta/(d (rho P)^(1/2)) = mu/I: the viscosity made dimensionless with the pressure, since
    eta = mu P/gdot and I = gdot d (rho/P)^(1/2).

    Parameters
    ----------
    mu : float or array_like
        Friction coefficient tau/P.
    I : float or array_like
        Inertial number (> 0).

    Returns
    -------
    numpy.ndarray or float
        The reduced viscosity mu/I.

    Examples
    --------
    >>> float(reduced_viscosity(0.5, 0.1))
    5.0
    """
    check_positive("I", I)
    return np.asarray(mu, dtype=float) / np.asarray(I, dtype=float)


def inertial_time(P: float = 1.0, d: float = 1.0, rho: float = 1.0) -> float:
    """t_i = d sqrt(rho/P): time for a grain to move one diameter under the pressure force."""
    check_positive("P", P)
    return d * math.sqrt(rho / P)


def stiffness_time(k: float, d: float = 1.0, rho: float = 1.0) -> float:
    """t_k = (rho d^3/k)^(1/2): duration of an undamped collision (section 2, cylinders of height d)."""
    check_positive("k", k)
    return math.sqrt(rho * d**3 / k)


def shear_time(shear_rate: float) -> float:
    """t_gdot = 1/gdot: duration of one unit of shear strain."""
    check_positive("shear_rate", shear_rate)
    return 1.0 / shear_rate


def cohesion_time(f0: float, d: float = 1.0, rho: float = 1.0) -> float:
    """t_c = d^2 (rho/f0)^(1/2): time for a grain to move one diameter under the adhesion force."""
    check_positive("f0", f0)
    return d**2 * math.sqrt(rho / f0)


def collision_time(mass: float, k: float) -> float:
    """(m/k)^(1/2): the DEM's contact time scale for a grain of mass m (ESI "Method details").

    The integration step is dt = collision_time(mean grain mass, k)/20.
    """
    check_positive("mass", mass)
    check_positive("k", k)
    return math.sqrt(mass / k)


def dissipation_coefficient(e: float) -> float:
    """alpha(e) = -ln e / (pi^2 + ln^2 e)^(1/2) (ESI "Grain interactions").

    The damping ratio of a linear spring-dashpot contact whose normal restitution coefficient is e;
    the dashpot is xi = 2 (m_ij k)^(1/2) alpha with m_ij the reduced mass.  alpha(1) = 0.

    Parameters
    ----------
    e : float
        Normal restitution coefficient, in (0, 1].

    Returns
    -------
    float
        alpha(e), in [0, 1).

    Examples
    --------
    >>> round(dissipation_coefficient(0.5), 6)
    0.215454
    """
    check_in_interval("e", e, 0.0, 1.0, low_open=True)
    le = math.log(e)
    return -le / math.sqrt(math.pi**2 + le**2)


def grain_mass(diameter: ArrayLike, rho: float = 1.0, d: float = 1.0) -> np.ndarray:
    """Mass of a cylinder of diameter `diameter` and height d: rho (pi diameter^2/4) d."""
    return rho * np.pi * np.asarray(diameter) ** 2 / 4.0 * d


@dataclass(frozen=True)
class ContactParameters:
    """Physical parameters of a run derived from its dimensionless numbers at given P, d, rho."""

    shear_rate: float
    f0: float
    k: float


def physical_parameters(I: float, C: float, K: float, P: float = 1.0, d: float = 1.0,
                        rho: float = 1.0) -> ContactParameters:
    """(I, C, K) -> (gdot, f0, k): gdot = I/t_i, f0 = C P d^2, k = P d/K.

    Parameters
    ----------
    I, C, K : float
        Inertial number (> 0), cohesion number (>= 0), softness (> 0).
    P, d, rho : float
        Pressure, grain diameter and density (reduced units: 1).

    Returns
    -------
    ContactParameters
        shear_rate, f0 and k.

    Examples
    --------
    >>> physical_parameters(0.1, 10.0, 1e-3)
    ContactParameters(shear_rate=0.1, f0=10.0, k=1000.0)
    """
    check_positive("I", I)
    check_nonnegative("C", C)
    check_positive("K", K)
    check_positive("P", P)
    return ContactParameters(
        shear_rate=float(I) / inertial_time(P, d, rho),
        f0=float(C) * P * d**2,
        k=P * d / float(K),
    )


def dimensionless_numbers(shear_rate: float, f0: float, k: float, P: float = 1.0, d: float = 1.0,
                          rho: float = 1.0) -> tuple[float, float, float]:
    """(gdot, f0, k) -> (I, C, K), the inverse of :func:`physical_parameters`."""
    return (
        float(inertial_number(shear_rate, P, d, rho)),
        float(cohesion_number(f0, P, d)),
        float(softness(k, P, d)),
    )


# ---- dimensional runs from other codes: (gdot, P, d, rho, f0, k or E*) -> (I, C, K) --------------------

CONTACT_LAWS = ("hookean", "hertz", "dmt", "jkr")  # K = P d/k for hookean, K = P/E* for the Hertzian three


def contact_modulus(E, nu):
    """E* = E/(2 (1 - nu^2)): the contact modulus of two grains of one material (Young's modulus E,
    Poisson ratio nu), from 1/E* = (1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2 (Johnson, Contact Mechanics, eq. 4.3)."""
    check_positive("E", E)
    check_in_interval("nu", nu, -1.0, 0.5, low_open=True, high_open=True)
    return float(E) / (2.0 * (1.0 - float(nu) ** 2))


def hertz_softness(P, E_star):
    """K = P/E*: the softness of Hertzian grains (Hertz, DMT, JKR contacts), the strain P/E* under the
    confining stress (the overlap is then delta/d ~ K^(2/3)).  E* from :func:`contact_modulus`."""
    check_positive("P", P)
    check_positive("E_star", E_star)
    return float(P) / float(E_star)


def as_cylinders(P, rho, d, dimension):
    """(P, rho) in this project's convention (forces per area, masses per volume; grains of a 2D code read
    as cylinders of height d).  dimension 3: unchanged.  dimension 2: a 2D code's stress is a force per
    length and its density a mass per area (LAMMPS `dimension 2` with `density/disc`), so
    P = P_line/d and rho = rho_area/d."""
    if dimension not in (2, 3):
        raise ValueError(f"dimension = {dimension!r} is out of range; allowed: 2 or 3")
    check_positive("d", d)
    return (float(P) / d, float(rho) / d) if dimension == 2 else (float(P), float(rho))


def dimensional_numbers(shear_rate, P, *, d, rho, f0=0.0, law="hookean", k=None, E_star=None, dimension=3):
    """(I, C, K) of a run given in any consistent units, at pressure P (the measured or imposed one).

    With P and rho in the cylinder convention (:func:`as_cylinders`, for dimension = 2):

        I = gdot d (rho/P)^(1/2),   C = f0/(P d^2),
        K = P d/k (law "hookean": k the normal stiffness, a force per length)   or
        K = P/E*  (laws "hertz", "dmt", "jkr": E* the contact modulus, a stress).

    Dimension 2 in this convention gives I = gdot d (rho_area/P_line)^(1/2), C = f0/(P_line d) and
    K = P_line/k.  Returns floats (I, C, K).
    """
    if law not in CONTACT_LAWS:
        raise ValueError(f"law = {law!r} is not a contact law; allowed: {', '.join(CONTACT_LAWS)}")
    check_positive("shear_rate", shear_rate)
    check_positive("P", P)
    check_nonnegative("f0", f0)
    P3, rho3 = as_cylinders(P, rho, d, dimension)
    check_positive("rho", rho3)
    I = float(inertial_number(shear_rate, P3, d, rho3))
    C = float(cohesion_number(f0, P3, d))
    if law == "hookean":
        if k is None or E_star is not None:
            raise ValueError("a hookean contact needs the stiffness k (force per length) and no E*")
        K = float(softness(k, P3, d))
    else:
        if E_star is None or k is not None:
            raise ValueError(f"a {law} contact needs the contact modulus E* (or E and nu) and no stiffness k")
        K = hertz_softness(P3, E_star)
    return I, C, K
