"""Parameters of a plane-shear DEM run, derived from the dimensionless numbers (I, C, K).

Reduced units: mean diameter d = 1, grain density rho = 1, imposed pressure P0 = 1 (ESI "Method details").
The physical parameters come from :func:`rheology.numbers.physical_parameters`:

    gdot = I / t_i,   f0 = C P0 d^2,   k = P0 d / K,   t_i = d (rho/P0)^(1/2) = 1,

and the integration and barostat constants from the seed:

    dt = t_k / 20,  t_k = (m/k)^(1/2) with m the mean grain mass   (ESI "Method details"),
    eta_b = 20 P0 t_i / d                                          (ESI "Method details"),
    k_t = k / 2 (tangential spring), xi = 2 (m_ij k)^(1/2) alpha(e) (ESI "Grain interactions").

The other contact families of dem.contact (docs/equations.rst D8-D9) are chosen by ``contact`` and
``adhesion``.  Hertz: K = P0/E*, so E* = P0/K and the kernel's k = (4/3) E* (F^e = k a delta with
a = (R* delta)^(1/2)), k_t = S_n/2 = E* a (kt = 3k/4), the dashpot xi = 5^(1/2) alpha(e) (m* k R*^(1/2))^(1/2)
delta^(1/4) (dashpot_alpha = (5^(1/2)/2) alpha(e)) and dt = t_k/20 with t_k = (m/S_n)^(1/2) from the
tangent stiffness S_n = dF^e/ddelta of the mean pair (R* = d/4) at the force F_ref = P0 d^2 + f0 of a
contact that carries the pressure and holds its bond (for the Hookean law S_n = k at any force).  A
capillary bridge reaches to d_rup = ``rupture`` d, and the pair list's skin covers it (skin > d_rup;
by default max(DEFAULT_SKIN, 2 d_rup)): a bridge forms at a contact, which the list holds, and a pair
bridged at a rebuild has a gap <= d_rup < skin, so the rebuilt list holds it again (dem.neighbours counts
a bridged pair missing from a rebuilt list as a lost contact).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from rheology.domain import check_in_interval, check_nonnegative, check_positive
from rheology.numbers import check_model, collision_time, dissipation_coefficient, inertial_time, physical_parameters

# The seed's cell: 10^4 grains in a cell 100 d wide, about as tall as wide: width = this * sqrt(N) d.
WIDTH_PER_ROOT_N = 1.0
# Default Verlet skin (in d): the list holds pairs with gap < skin; see dem.neighbours.
DEFAULT_SKIN = 0.3
# The seed's grains and cell (ESI "Method details"), written once: RunInputs, run_shear, the command line
# and the campaign specs take their defaults from here.
DEFAULT_N = 10000  # grains
DEFAULT_RESTITUTION = 0.5  # e, normal restitution coefficient of a binary collision
DEFAULT_MU_P = 0.5  # grain friction coefficient
DEFAULT_POLYDISPERSITY = 0.2  # diameters uniform in [1 - p, 1 + p] d
HERTZ_REDUCED_RADIUS = 0.25  # R* of the mean pair (d = 1), for the time step and the numbers of Hertz contacts


def mean_grain_mass(polydispersity: float, rho: float = 1.0, d: float = 1.0) -> float:
    """Mean mass of cylinders (height d) whose diameters are uniform in [d(1-p), d(1+p)].

    <m> = rho pi/4 <d_i^2> d with <d_i^2> = d^2 (1 + p^2/3) for the uniform distribution.

    Parameters
    ----------
    polydispersity : float
        p: diameters uniform in [d(1 - p), d(1 + p)].
    rho : float
        Grain density.
    d : float
        Mean diameter (and the cylinders' height).

    Returns
    -------
    float
        The mean grain mass <m>, in rho d^3.
    """
    return rho * math.pi / 4.0 * d**2 * (1.0 + polydispersity**2 / 3.0) * d


def hertz_modulus(K: float, P0: float = 1.0) -> float:
    """E* = P0/K: the contact modulus of Hertz grains of softness K (rheology.numbers.hertz_softness).

    Parameters
    ----------
    K : float
        Softness, > 0.
    P0 : float
        The imposed pressure.

    Returns
    -------
    float
        E*, in the units of P0.

    Raises
    ------
    ValueError
        K not positive.
    """
    check_positive("K", K)
    return P0 / K


@dataclass(frozen=True)
class ShearParams:
    """Everything a run needs besides its state; built by :meth:`from_numbers` in normal use.

    Direct construction is for tests (e.g. shear_rate = 0, eta_b = inf for a fixed cell).

    Attributes
    ----------
    n_grains : int
        N, the number of disks, >= 1.
    shear_rate : float
        gdot, the imposed mean shear rate (1/t_i), >= 0; 0 means no Lees-Edwards shift.
    f0 : float
        Cohesion force, constant while in contact (P0 d), >= 0.
    k : float
        Normal elastic constant, > 0: stiffness (Hookean, P0), or (4/3) E* (Hertz, P0/d).
    restitution : float
        e, the normal restitution coefficient of a binary collision, in (0, 1].
    mu_p : float
        Grain friction coefficient, abs(F_T) <= mu_p F^e; >= 0.
    polydispersity : float
        p: diameters uniform in [1 - p, 1 + p] d, p in [0, 1).
    seed : int
        Seed of the placement (the dynamics has no randomness).
    width : float
        L_x, the periodic cell width (d), at least 3 :attr:`list_range`.
    dt : float or None
        Time step (t_i), > 0; None gives t_k/20 (:attr:`collision_time`).
    eta_b : float
        Barostat viscosity (P0 t_i/d), > 0; math.inf gives a fixed height.
    P0 : float
        Imposed normal stress sigma_yy, > 0.
    skin : float
        Verlet skin (d), > rupture.
    I, C, K : float
        Inertial number, cohesion number and softness the run was built from (provenance only).
    contact : str
        Normal elasticity: ``hookean`` (F^e = k delta) or ``hertz`` (F^e = k a delta).
    adhesion : str
        ``constant`` (f0 while in contact) or ``capillary`` (a bridge to d_rup).
    rupture : float
        d_rup (d), the reach of a capillary bridge; 0 for constant adhesion.
    body_force : float
        F >= 0: the Kolmogorov body force f_x = F sin(2 pi y/H) per unit mass (P0/(rho d)); 0: none.

    Raises
    ------
    ValueError
        A field out of its range, naming it, its value and the range.
    """

    n_grains: int                 # N, number of disks
    shear_rate: float             # gdot, imposed mean shear rate (1/t_i); 0 means no Lees-Edwards shift
    f0: float                     # cohesion force, constant while in contact (P0 d)
    k: float                      # normal elastic constant: stiffness (Hookean, P0), or (4/3) E* (Hertz, P0/d)
    restitution: float = DEFAULT_RESTITUTION  # e, normal restitution coefficient of a binary collision, in (0, 1]
    mu_p: float = DEFAULT_MU_P    # grain friction coefficient, |F_T| <= mu_p k delta
    polydispersity: float = DEFAULT_POLYDISPERSITY  # p: diameters uniform in [1-p, 1+p] (d)
    seed: int = 0                 # seed of the placement (the dynamics has no randomness)
    width: float = 100.0          # L_x, cell width (d), periodic
    dt: float | None = None       # time step (t_i); None means t_k/20 from the mean grain mass
    eta_b: float = 20.0           # barostat viscosity (P0 t_i / d); math.inf gives a fixed height
    P0: float = 1.0               # imposed normal stress sigma_yy
    skin: float = DEFAULT_SKIN    # Verlet skin (d)
    I: float = math.nan           # inertial number the run was built from (provenance only)
    C: float = math.nan           # cohesion number (provenance only)
    K: float = math.nan           # softness (provenance only)
    contact: str = "hookean"      # normal elasticity: "hookean" (F^e = k delta) or "hertz" (F^e = k a delta)
    adhesion: str = "constant"    # "constant" (f0 while in contact) or "capillary" (a bridge to d_rup)
    rupture: float = 0.0          # d_rup (d), the reach of a capillary bridge; 0 for constant adhesion
    body_force: float = 0.0       # F: the Kolmogorov body force f_x = F sin(2 pi y/H) per unit mass; 0: none

    def __post_init__(self):
        if int(self.n_grains) != self.n_grains or self.n_grains < 1:
            raise ValueError(f"n_grains = {self.n_grains!r} is out of range; allowed: an integer >= 1")
        check_nonnegative("shear_rate", self.shear_rate)
        check_nonnegative("f0", self.f0)
        check_positive("k", self.k)
        check_in_interval("restitution", self.restitution, 0.0, 1.0, low_open=True)
        check_nonnegative("mu_p", self.mu_p)
        check_in_interval("polydispersity", self.polydispersity, 0.0, 1.0, high_open=True)
        check_positive("width", self.width)
        if self.dt is not None:
            check_positive("dt", self.dt)
        if not self.eta_b > 0:
            raise ValueError(f"eta_b = {self.eta_b!r} is out of range; allowed: eta_b > 0 (inf = fixed height)")
        check_positive("P0", self.P0)
        check_nonnegative("body_force", self.body_force)
        check_positive("skin", self.skin)
        check_model(self.contact, self.adhesion, self.rupture)
        if not self.rupture < self.skin:
            raise ValueError(f"skin = {self.skin!r} is out of range; allowed: skin > rupture = {self.rupture!r} "
                             f"(the pair list must hold every capillary bridge)")
        if self.dt is None:
            object.__setattr__(self, "dt", self.collision_time / 20.0)
        object.__setattr__(self, "n_grains", int(self.n_grains))
        if self.list_range * 3 > self.width:
            raise ValueError(
                f"width = {self.width} is out of range; allowed: width >= 3 (d_max + skin) = {3 * self.list_range}"
            )

    @classmethod
    def from_numbers(cls, I: float, C: float, K: float, *, N: int = DEFAULT_N, e: float = DEFAULT_RESTITUTION,
                     mu_p: float = DEFAULT_MU_P, seed: int = 0, polydispersity: float = DEFAULT_POLYDISPERSITY,
                     skin: float | None = None, width: float | None = None, contact: str = "hookean",
                     adhesion: str = "constant", rupture: float = 0.0, body_force: float = 0.0) -> "ShearParams":
        """The seed's run at inertial number I, cohesion number C and softness K (P0 = d = rho = 1).

        With a body force (``body_force`` F > 0, a Kolmogorov flow) I may be 0: no mean shear (gdot = 0,
        no Lees-Edwards offset), the pure Kolmogorov flow.

        gdot, f0, k from rheology.numbers.physical_parameters (Hertz: k = (4/3) E*, E* = P0/K);
        eta_b = 20 P0 t_i/d; dt = t_k/20 (:attr:`collision_time`); width sqrt(N) d unless given (100 d
        for N = 10^4).

        Parameters
        ----------
        I, C, K : float
            Inertial number (> 0), cohesion number (>= 0), softness (> 0).
        N : int
            Number of grains.
        e : float
            Normal restitution coefficient, in (0, 1].
        mu_p : float
            Grain friction coefficient.
        seed : int
            Seed of the placement.
        polydispersity : float
            Diameters uniform in [1 - p, 1 + p] d.
        skin : float, optional
            Verlet skin, in d (default max(DEFAULT_SKIN, 2 rupture): it must exceed d_rup).
        width : float, optional
            Cell width in d (default sqrt(N) d).
        contact, adhesion : str
            The contact family (rheology.numbers.CONTACTS, ADHESIONS).
        rupture : float
            d_rup/d of a capillary bridge (0 for constant adhesion).
        body_force : float
            Amplitude F >= 0 of the body force f_x(y) = F sin(2 pi y/H) per unit mass (docs/equations.rst
            D11), in P0/(rho d); 0 for plane shear.

        Returns
        -------
        ShearParams
            The engine's parameters.

        Examples
        --------
        >>> p = ShearParams.from_numbers(0.1, 10.0, 1e-3, N=400)
        >>> p.shear_rate, p.f0, p.k, p.width
        (0.1, 10.0, 1000.0, 20.0)
        """
        check_nonnegative("body_force", body_force)
        if I == 0 and body_force > 0:   # the pure Kolmogorov flow: f0 and k do not depend on I
            phys = dataclasses.replace(physical_parameters(1.0, C, K), shear_rate=0.0)
        else:
            phys = physical_parameters(I, C, K)
        check_positive("N", N)
        check_model(contact, adhesion, rupture)
        if width is None:
            width = WIDTH_PER_ROOT_N * math.sqrt(N)
        if skin is None:
            skin = max(DEFAULT_SKIN, 2.0 * rupture)
        k = phys.k if contact == "hookean" else 4.0 / 3.0 * hertz_modulus(K)
        return cls(n_grains=N, shear_rate=phys.shear_rate, f0=phys.f0, k=k, restitution=e, mu_p=mu_p,
                   polydispersity=polydispersity, seed=seed, width=width, eta_b=20.0 * inertial_time(),
                   skin=skin, I=float(I), C=float(C), K=float(K), contact=contact, adhesion=adhesion,
                   rupture=float(rupture), body_force=float(body_force))

    @property
    def kt(self):
        """Tangential spring stiffness k_t = k/2 (ESI "Grain interactions": F^f = min(k delta/2, mu_p F^e));
        for Hertz the coefficient 3k/4 = E* of a in k_t = E* a = S_n/2 (dem.contact)."""
        return 0.5 * self.k if self.contact == "hookean" else 0.75 * self.k

    @property
    def alpha(self):
        """Dissipation coefficient alpha(e) = -ln e/(pi^2 + ln^2 e)^(1/2)."""
        return dissipation_coefficient(self.restitution)

    @property
    def dashpot_alpha(self):
        """The kernel's alpha in xi = 2 (m* k)^(1/2) alpha q (dem.contact): alpha(e) for the Hookean law;
        (5^(1/2)/2) alpha(e) for Hertz, so that xi = 5^(1/2) alpha(e) (m* k_H)^(1/2) delta^(1/4), the
        dashpot whose binary collisions restitute e at every impact speed (docs/equations.rst, D8)."""
        return self.alpha if self.contact == "hookean" else 0.5 * math.sqrt(5.0) * self.alpha

    @property
    def modulus(self):
        """E* = 3k/4 of a Hertz contact (NaN for the Hookean law)."""
        return 0.75 * self.k if self.contact == "hertz" else math.nan

    @property
    def family(self):
        """(hertz, inv_rupture): the kernel's selection of the contact family (dem.contact.contact_law)."""
        return (1.0 if self.contact == "hertz" else 0.0, 1.0 / self.rupture if self.adhesion == "capillary" else 0.0)

    @property
    def reference_stiffness(self):
        """S_n = dF^e/ddelta of the mean pair at F_ref = P0 d^2 + f0: k (Hookean), or
        (3/2) (k R*^(1/2))^(2/3) F_ref^(1/3) with R* = d/4 (Hertz)."""
        if self.contact == "hookean":
            return self.k
        return 1.5 * (self.k * math.sqrt(HERTZ_REDUCED_RADIUS)) ** (2.0 / 3.0) * (self.P0 + self.f0) ** (1.0 / 3.0)

    @property
    def collision_time(self):
        """t_k = (<m>/S_n)^(1/2) for the mean grain mass, S_n the :attr:`reference_stiffness` (k for the
        seed's Hookean law)."""
        return collision_time(mean_grain_mass(self.polydispersity), self.reference_stiffness)

    @property
    def list_range(self):
        """r_list = d_max + skin: the largest centre distance a listed pair can have at build time."""
        return (1.0 + self.polydispersity) + self.skin

    @property
    def inverse_eta_b(self):
        """1/eta_b (0 for a fixed height)."""
        return 0.0 if math.isinf(self.eta_b) else 1.0 / self.eta_b
