"""The contact law between two disks (Macaulay & Rognon 2021, ESI "Grain interactions"), in the families
of docs/equations.rst D8-D9, selected by data (``hertz``, ``inv_rupture``), not by separate code.

For a pair at centre distance r, with n the unit vector from j to i, t = (-n_y, n_x), overlap
delta = (d_i + d_j)/2 - r and the gap s = -delta::

    F   = F_N n + F_T t                                   (force on i; -F on j)
    F_N = F^e + xi d(delta)/dt - f0          in contact (delta > 0)
    F^e = k delta (Hookean: the seed)   or   k a delta, a = (R* delta)^(1/2), k = (4/3) E* (Hertz)
    xi  = 2 (m* k)^(1/2) alpha q,  q = 1 (Hookean)  or  a^(1/2) (Hertz: xi = 5^(1/2) alpha(e) (m* k_H)^(1/2)
          delta^(1/4) with k_H = k R*^(1/2) when alpha = (5^(1/2)/2) alpha(e); dem.params.ShearParams)
    F_T = -k_t s_t, |k_t s_t| <= mu_p F^e,  k_t = kt (Hookean, kt = k/2)  or  kt a (Hertz, kt = 3k/4, so
          k_t = S_n/2 with S_n = dF^e/ddelta = 2 E* a), ds_t/dt = tangential slip velocity
    R* = r_i r_j/(r_i + r_j),  m* = m_i m_j/(m_i + m_j)

and the adhesion: f0 while in contact (inv_rupture = 0; with Hertz this is DMT), or a capillary bridge
(inv_rupture = 1/s_rup > 0): formed at contact, f0 in contact, then F_N = -f0 (1 - s/s_rup) across a gap
0 < s <= s_rup with no damping and no tangential force, and gone once s > s_rup, until the next contact.
The bridge is the contact history's ``bond``: 0 apart, 1 touching, 2 bridged across a gap.

The contact point sits in the middle of the overlap, at lever arms l_i = r_i - delta/2 and
l_j = r_j - delta/2 (l_i + l_j = r, so angular momentum is conserved exactly); torques are
tau_i = -l_i F_T and tau_j = -l_j F_T.  F_N is not clipped at zero: with f0 > 0 the contact attracts
until delta returns to 0, and a binary collision restitutes exactly e (alpha is built for that).
"""
from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

APART, TOUCHING, BRIDGED = 0, 1, 2  # the bond of a pair (dem.state.State.pair_touching)

# contact_law's three arguments.  The kernel reads them by these slots (module globals: Numba folds them
# into constants, so a slot costs what a bare index costs), which also read a plain tuple in the same order.
PairInputs = namedtuple("PairInputs", "dx dy dvx dvy w_i w_j r_i r_j m_i m_j spring bond")
(PAIR_DX, PAIR_DY, PAIR_DVX, PAIR_DVY, PAIR_W_I, PAIR_W_J, PAIR_R_I, PAIR_R_J, PAIR_M_I, PAIR_M_J, PAIR_SPRING,
 PAIR_BOND) = range(len(PairInputs._fields))
ContactLaw = namedtuple("ContactLaw", "dt k kt alpha f0 mu_p")
LAW_DT, LAW_K, LAW_KT, LAW_ALPHA, LAW_F0, LAW_MU_P = range(len(ContactLaw._fields))
ContactFamily = namedtuple("ContactFamily", "hertz inv_rupture")   # dem.params.ShearParams.family
FAMILY_HERTZ, FAMILY_INV_RUPTURE = range(len(ContactFamily._fields))
# the seed's family: Hookean elasticity, constant adhesion f0 in contact
HOOKEAN_CONSTANT = ContactFamily(hertz=0.0, inv_rupture=0.0)


@njit(cache=True, inline="always")
def normal_damping(m_i, m_j, k, alpha):
    """xi = 2 (m_ij k)^(1/2) alpha with the reduced mass m_ij = m_i m_j/(m_i + m_j) (the seed's m/2).

    Parameters
    ----------
    m_i, m_j : float
        The masses of the two grains (rho d^2 units).
    k : float
        The normal stiffness, in P0.
    alpha : float
        The damping ratio (dimensionless).

    Returns
    -------
    float
        The normal damping coefficient xi.
    """
    return 2.0 * math.sqrt(m_i * m_j / (m_i + m_j) * k) * alpha


@njit(cache=True, inline="always")
def capped_spring(spring, slip, overlap, k, kt, mu_p):
    """Tangential spring after a slip increment: ``s + ds``, capped so that ``k_t |s| <= mu_p k delta``.

    Returns ``(s, F_T)`` with ``F_T = -k_t s``.  At the cap the grains slide with ``|F_T| = mu_p F^e`` exactly.
    For Hertz the caller passes a delta for delta and kt a for kt (so that k delta is F^e, and k_t = S_n/2).

    Parameters
    ----------
    spring : float
        The tangential spring s after the last step, in d.
    slip : float
        The slip increment ds = (tangential slip velocity) dt, in d.
    overlap : float
        The overlap delta (a delta for Hertz), in d.
    k : float
        The normal stiffness, in P0.
    kt : float
        The tangential stiffness k_t (kt a for Hertz), in P0.
    mu_p : float
        The interparticle friction coefficient.

    Returns
    -------
    spring : float
        The capped spring s, in d.
    ft : float
        The tangential force F_T = -k_t s, in P0 d.
    """
    spring += slip
    cap = mu_p * k * overlap
    if kt * abs(spring) > cap:
        spring = math.copysign(cap / kt, spring)
    return spring, -kt * spring


@njit(cache=True, inline="always")
def contact_law(pair, law, family):
    """Force on i (fx, fy), tangential force F_T, lever arms, updated spring and bond of one pair, in the
    family (hertz: 0 Hookean, 1 Hertz; inv_rupture: 0 constant adhesion, 1/s_rup a capillary bridge).

    Plain tuples in the same order as the namedtuples are read alike (by the slots PAIR_*, LAW_*, FAMILY_*).
    A pair not touching drops its spring.  With hertz = 0 and inv_rupture = 0 the factors the other families
    add are exactly 1.0, so the seed's law (Hookean, constant f0 in contact) keeps its bits.

    Parameters
    ----------
    pair : PairInputs
        (dx, dy) = r_i - r_j and (dvx, dvy) = v_i - v_j at the Lees-Edwards minimum image, the angular
        velocities w_i, w_j, radii r_i, r_j, masses m_i, m_j, the tangential spring and the pair's bond after
        the last step (APART, TOUCHING, BRIDGED).
    law : ContactLaw
        (dt, k, kt, alpha, f0, mu_p): time step, normal and tangential stiffness, damping ratio, adhesion
        force and interparticle friction.
    family : ContactFamily
        (hertz, inv_rupture): 0 Hookean or 1 Hertz; 0 constant adhesion or 1/s_rup a capillary bridge.

    Returns
    -------
    bond : int
        APART, TOUCHING or BRIDGED after this step.
    fx, fy : float
        The force on i (-(fx, fy) on j), in P0 d.
    ft : float
        The tangential force F_T.
    l_i, l_j : float
        The lever arms of the contact point, in d (0 apart).
    spring : float
        The updated tangential spring, in d (0 when not touching).
    """
    dx, dy, dvx, dvy = pair[PAIR_DX], pair[PAIR_DY], pair[PAIR_DVX], pair[PAIR_DVY]
    w_i, w_j, r_i, r_j = pair[PAIR_W_I], pair[PAIR_W_J], pair[PAIR_R_I], pair[PAIR_R_J]
    m_i, m_j, spring, bond = pair[PAIR_M_I], pair[PAIR_M_J], pair[PAIR_SPRING], pair[PAIR_BOND]
    dt, k, kt, alpha = law[LAW_DT], law[LAW_K], law[LAW_KT], law[LAW_ALPHA]
    f0, mu_p = law[LAW_F0], law[LAW_MU_P]
    hertz, inv_rupture = family[FAMILY_HERTZ], family[FAMILY_INV_RUPTURE]
    rr = dx * dx + dy * dy
    reach = r_i + r_j
    touching = rr < reach * reach
    dist = math.sqrt(rr)
    inverse = 1.0 / dist        # one division for both components
    nx = dx * inverse
    ny = dy * inverse
    overlap = reach - dist
    if touching:
        overlap_rate = -(dvx * nx + dvy * ny)
        l_i = r_i - 0.5 * overlap
        l_j = r_j - 0.5 * overlap
        slip_rate = -dvx * ny + dvy * nx - (l_i * w_i + l_j * w_j)
        root = 1.0                                   # a/1: the factor of the Hookean law that Hertz adds
        quarter = 1.0
        if hertz != 0.0:
            root = math.sqrt(r_i * r_j / reach * overlap)
            quarter = math.sqrt(root)
        damping = normal_damping(m_i, m_j, k, alpha) * quarter
        fn = k * overlap * root + damping * overlap_rate - f0
        spring, ft = capped_spring(spring, slip_rate * dt, overlap * root, k, kt * root, mu_p)
        return TOUCHING, fn * nx - ft * ny, fn * ny + ft * nx, ft, l_i, l_j, spring
    stretch = -overlap * inv_rupture                 # s/s_rup
    if (inv_rupture > 0.0) & (bond != APART) & (stretch <= 1.0):
        fn = -f0 * (1.0 - stretch)
        return BRIDGED, fn * nx, fn * ny, 0.0, r_i - 0.5 * overlap, r_j - 0.5 * overlap, 0.0
    return APART, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0

