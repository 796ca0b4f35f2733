"""What can be read from a state between chunks of steps (no state is changed here).

Stresses are per unit area of the cell (grains are cylinders of height d), compression positive.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from .boundary import minimum_image
from .contact import BRIDGED, TOUCHING, ContactFamily, ContactLaw, PairInputs, contact_law

if TYPE_CHECKING:  # pragma: no cover
    from .params import ShearParams
    from .state import State


def positions(state: "State") -> np.ndarray:
    """(N, 2) grain centres, x in [0, L_x), y in [0, H).

    Parameters
    ----------
    state : State
        The state read (not changed).

    Returns
    -------
    numpy.ndarray
        (N, 2) a copy of the centres.
    """
    return state.gear_pos[:, 0, :].copy()


def velocities(state: "State", params: "ShearParams") -> np.ndarray:
    """(N, 2) grain velocities (including the mean shear flow).

    Parameters
    ----------
    state : State
        The state read (not changed).
    params : ShearParams
        The run's parameters (the time step dt converts the Gear velocity rows to velocities).

    Returns
    -------
    numpy.ndarray
        (N, 2) velocities (x, y).
    """
    return state.gear_pos[:, 1, :] / params.dt


def angular_velocities(state: "State", params: "ShearParams") -> np.ndarray:
    """(N,) grain angular velocities omega.

    Parameters
    ----------
    state : State
        The state read (not changed).
    params : ShearParams
        The run's parameters (the time step dt converts the Gear velocity rows to velocities).

    Returns
    -------
    numpy.ndarray
        (N,) omega.
    """
    return state.gear_rot[:, 1] / params.dt


def stress(state: "State") -> np.ndarray:
    """(2, 2) Love-Weber stress of the last step: (1/A)[sum_c f (x) l + sum_i m_i dv_i (x) dv_i].

    f is the contact force on i from j and l = r_i - r_j (Lees-Edwards branch vector); dv_i the velocity
    about the mean shear v_x = gdot (y - H/2).  sigma_yy = P; tau = -sigma_xy.

    Parameters
    ----------
    state : State
        The state read (not changed).

    Returns
    -------
    numpy.ndarray
        (2, 2) a copy of the stress tensor, in P0, compression positive.
    """
    return state.stress.copy()


def solid_fraction(state: "State") -> float:
    """phi = sum_i pi d_i^2/4 / (L_x H).

    Parameters
    ----------
    state : State
        The state read (not changed).

    Returns
    -------
    float
        The solid (area) fraction phi of the cell.
    """
    return float(np.sum(np.pi * state.diameter**2 / 4.0) / (state.width * state.height))


def coordination_number(state: "State") -> float:
    """Z = 2 (contacts)/N, contacts = pairs that overlapped in the last force pass (not the bridges).

    Parameters
    ----------
    state : State
        The state read (not changed).

    Returns
    -------
    float
        The coordination number Z.
    """
    return 2.0 * float(np.count_nonzero(state.pair_touching == TOUCHING)) / state.n_grains


def bridge_count(state: "State") -> int:
    """Capillary bridges across a gap after the last force pass (dem.contact: bond BRIDGED).

    Parameters
    ----------
    state : State
        The state read (not changed).

    Returns
    -------
    int
        The number of pairs bridged across a gap.
    """
    return int(np.count_nonzero(state.pair_touching == BRIDGED))


def momentum(state: "State", params: "ShearParams") -> np.ndarray:
    """Total momentum sum_i m_i v_i (x, y).

    Parameters
    ----------
    state : State
        The state read (not changed).
    params : ShearParams
        The run's parameters (the time step dt converts the Gear velocity rows to velocities).

    Returns
    -------
    numpy.ndarray
        (2,) the momentum (x, y), mean shear flow included.
    """
    return (state.mass[:, None] * velocities(state, params)).sum(axis=0)


def kinetic_energy(state: "State", params: "ShearParams", *, about_mean_shear: bool = True) -> float:
    """1/2 sum_i m_i abs(v_i - gdot (y_i - H/2) e_x)^2 + 1/2 sum_i I_i omega_i^2 (the mean shear removed
    unless about_mean_shear is False).

    Parameters
    ----------
    state : State
        The state read (not changed).
    params : ShearParams
        The run's parameters (the time step dt converts the Gear velocity rows to velocities).
    about_mean_shear : bool
        Subtract the mean shear flow gdot (y_i - H/2) e_x from the velocities first (default True).

    Returns
    -------
    float
        The kinetic energy, translational plus rotational.
    """
    v = velocities(state, params).copy()
    if about_mean_shear:
        v[:, 0] -= params.shear_rate * (state.gear_pos[:, 0, 1] - 0.5 * state.height)
    w = angular_velocities(state, params)
    return float(0.5 * np.sum(state.mass * (v**2).sum(axis=1)) + 0.5 * np.sum(state.inertia * w**2))


@njit(cache=True)
def pair_contact(p, gp, gr, radius, mass, pair_i, pair_j, hist, bond, box, consts):
    """The contact law of pair p at the state's positions and velocities, with its stored spring and bond
    not advanced (dt = 0 in the law): the diagnostic twin of the force pass's pair, shared by every reading
    of contact forces between chunks (this module, dem.kolmogorov).

    Parameters
    ----------
    p : int
        The pair's index in the pair list.
    gp, gr, radius, mass, pair_i, pair_j, hist, bond, box, consts
        What :func:`_pair_arguments` gathers from a state: the Gear rows of positions (N, 3, 2) and
        rotations (N, 3), the radii and masses, the pair list with its springs and bonds, the box
        (width, height, Lees-Edwards shift) and the contact constants (dt, k, kt, alpha, f0, mu_p, gdot,
        hertz, 1/rupture).

    Returns
    -------
    tuple
        (i, j, dx, dy, on, fx, fy, ft, l_i, l_j, spring): the pair, its Lees-Edwards branch vector r_i - r_j,
        and what dem.contact.contact_law returns (on is 0, TOUCHING or BRIDGED; f the force on i from j).
    """
    width, height, shift = box
    dt, k, kt, alpha, f0, mu_p, gdot, hertz, inv_rupture = consts
    law = ContactLaw(dt=0.0, k=k, kt=kt, alpha=alpha, f0=f0, mu_p=mu_p)
    family = ContactFamily(hertz=hertz, inv_rupture=inv_rupture)
    i, j = pair_i[p], pair_j[p]
    dx, dy, img = minimum_image(gp[i, 0, 0] - gp[j, 0, 0], gp[i, 0, 1] - gp[j, 0, 1], width, height, shift)
    jump = gdot * height  # the Lees-Edwards velocity jump across the seam
    dvx = (gp[i, 1, 0] - gp[j, 1, 0]) / dt - img * jump
    dvy = (gp[i, 1, 1] - gp[j, 1, 1]) / dt
    pair = PairInputs(dx=dx, dy=dy, dvx=dvx, dvy=dvy, w_i=gr[i, 1] / dt, w_j=gr[j, 1] / dt, r_i=radius[i],
                      r_j=radius[j], m_i=mass[i], m_j=mass[j], spring=hist[p], bond=bond[p])
    on, fx, fy, ft, li, lj, spring = contact_law(pair, law, family)
    return i, j, dx, dy, on, fx, fy, ft, li, lj, spring


@njit(cache=True)
def _pair_forces(gp, gr, radius, mass, pair_i, pair_j, hist, bond, box, consts):
    k, kt, hertz = consts[1], consts[2], consts[7]
    n = radius.size
    force = np.zeros((n, 3))
    elastic = 0.0
    for p in range(pair_i.size):
        i, j, dx, dy, on, fx, fy, ft, li, lj, spring = pair_contact(p, gp, gr, radius, mass, pair_i, pair_j,
                                                                    hist, bond, box, consts)
        if on == TOUCHING:
            overlap = radius[i] + radius[j] - np.sqrt(dx * dx + dy * dy)
            if hertz != 0.0:    # U = (2/5) F^e delta and k_t = kt a
                root = np.sqrt(radius[i] * radius[j] / (radius[i] + radius[j]) * overlap)
                elastic += 0.4 * k * root * overlap * overlap + 0.5 * kt * root * spring * spring
            else:
                elastic += 0.5 * k * overlap * overlap + 0.5 * kt * spring * spring
        if on != 0:
            force[i, 0] += fx
            force[i, 1] += fy
            force[i, 2] -= li * ft
            force[j, 0] -= fx
            force[j, 1] -= fy
            force[j, 2] -= lj * ft
    return force, elastic


def contact_forces(state: "State", params: "ShearParams") -> np.ndarray:
    """(N, 3) force (x, y) and torque on every grain from the pair list at the current positions and
    velocities, with the stored tangential springs (not advanced) and bonds (capillary bridges).  A
    diagnostic twin of the force pass.

    Parameters
    ----------
    state : State
        The state read (not changed).
    params : ShearParams
        The run's parameters (contact law and time step).

    Returns
    -------
    numpy.ndarray
        (N, 3) per grain: force x, force y, torque.

    Raises
    ------
    ValueError
        The state has no pair list yet (neither prepare() nor advance() has built it).
    """
    force, _ = _pair_forces(*_pair_arguments(state, params))
    return force


def elastic_energy(state: "State", params: "ShearParams") -> float:
    """sum over contacts of k delta^2/2 + k_t s^2/2 (springs capped as the force pass would); for Hertz
    (2/5) F^e delta + k_t s^2/2 with k_t = S_n/2.  Adhesion is not elastic energy and is left out.

    Parameters
    ----------
    state : State
        The state read (not changed).
    params : ShearParams
        The run's parameters (contact law and time step).

    Returns
    -------
    float
        The elastic energy stored in the contacts.

    Raises
    ------
    ValueError
        The state has no pair list yet (neither prepare() nor advance() has built it).
    """
    _, energy = _pair_forces(*_pair_arguments(state, params))
    return float(energy)


def _pair_arguments(state, params):
    if state.needs_rebuild and state.n_pairs == 0:
        raise ValueError("state has no pair list yet; prepare() or advance() builds it")
    consts = (float(params.dt), float(params.k), float(params.kt), float(params.dashpot_alpha), float(params.f0),
              float(params.mu_p), float(params.shear_rate)) + tuple(float(v) for v in params.family)
    return (state.gear_pos, state.gear_rot, 0.5 * state.diameter, state.mass, state.pair_i, state.pair_j,
            state.pair_history, state.pair_touching, (state.width, state.height, state.shift), consts)
