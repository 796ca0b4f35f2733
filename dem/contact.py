"""The contact law between two disks (Macaulay & Rognon 2021, ESI "Grain interactions").

For an overlap delta = (d_i + d_j)/2 - r > 0, with n the unit vector from j to i and t = (-n_y, n_x):

    F   = F_N n + F_T t                        (force on i; -F on j)
    F_N = k delta + xi d(delta)/dt - f0,       xi = 2 (m_ij k)^(1/2) alpha(e),  m_ij = m_i m_j/(m_i + m_j)
    F_T = -k_t s,  |k_t s| <= mu_p k delta,    k_t = k/2,  ds/dt = tangential slip velocity at the contact

The contact point sits in the middle of the overlap, at lever arms l_i = d_i/2 - delta/2 and
l_j = d_j/2 - delta/2 (l_i + l_j = r, so angular momentum is conserved exactly); torques are
tau_i = -l_i F_T and tau_j = -l_j F_T.  F_N is not clipped at zero: with f0 > 0 the contact attracts
until delta returns to 0, and a binary collision restitutes exactly e (alpha is built for that).
"""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline="always")
def normal_damping(m_i, m_j, k, alpha):
    """xi = 2 (m_ij k)^(1/2) alpha with the reduced mass m_ij = m_i m_j/(m_i + m_j) (the seed's m/2)."""
    return 2.0 * math.sqrt(m_i * m_j / (m_i + m_j) * k) * alpha


@njit(cache=True, inline="always")
def normal_force(overlap, overlap_rate, k, damping, f0):
    """F_N = k delta + xi d(delta)/dt - f0: elastic repulsion, viscous dissipation, constant cohesion."""
    return k * overlap + damping * overlap_rate - f0


@njit(cache=True, inline="always")
def capped_spring(spring, slip, overlap, k, kt, mu_p):
    """Tangential spring after a slip increment: s + ds, capped so that k_t |s| <= mu_p k delta.

    Returns (s, F_T) with F_T = -k_t s.  At the cap the grains slide with |F_T| = mu_p F^e exactly.
    """
    spring += slip
    cap = mu_p * k * overlap
    if kt * abs(spring) > cap:
        spring = math.copysign(cap / kt, spring)
    return spring, -kt * spring


@njit(cache=True, inline="always")
def pair_contact(dx, dy, dvx, dvy, w_i, w_j, r_i, r_j, m_i, m_j, spring, dt, k, kt, alpha, f0, mu_p):
    """Force on i (fx, fy), tangential force F_T, lever arms and the updated spring of one pair.

    (dx, dy) = r_i - r_j and (dvx, dvy) = v_i - v_j at the Lees-Edwards minimum image; w = angular
    velocities; r = radii; m = masses.  Returns (touching, fx, fy, ft, l_i, l_j, spring); a pair not in
    contact returns zeros and drops its history (spring = 0).
    """
    return damped_contact(dx, dy, dvx, dvy, w_i, w_j, r_i, r_j, normal_damping(m_i, m_j, k, alpha), spring, dt, k,
                          kt, f0, mu_p)


@njit(cache=True, inline="always")
def damped_contact(dx, dy, dvx, dvy, w_i, w_j, r_i, r_j, damping, spring, dt, k, kt, f0, mu_p):
    """pair_contact with the pair's damping coefficient xi = normal_damping(m_i, m_j, k, alpha) given,
    so that a caller that meets the same pair many times computes its square root once."""
    rr = dx * dx + dy * dy
    reach = r_i + r_j
    if rr >= reach * reach:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    dist = math.sqrt(rr)
    inverse = 1.0 / dist        # one division for both components
    nx = dx * inverse
    ny = dy * inverse
    overlap = reach - dist
    overlap_rate = -(dvx * nx + dvy * ny)
    l_i = r_i - 0.5 * overlap
    l_j = r_j - 0.5 * overlap
    slip_rate = -dvx * ny + dvy * nx - (l_i * w_i + l_j * w_j)
    fn = normal_force(overlap, overlap_rate, k, damping, f0)
    spring, ft = capped_spring(spring, slip_rate * dt, overlap, k, kt, mu_p)
    return True, fn * nx - ft * ny, fn * ny + ft * nx, ft, l_i, l_j, spring
