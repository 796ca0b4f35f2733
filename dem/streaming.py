"""The streaming velocity profile of the cell, put back on the affine Lees-Edwards profile when a stage starts.

The compaction stage (dem.run) shrinks the cell by up to a quarter of its height under the fast barostat,
dilating the grains' positions affinely but not their velocities (dem.plane_shear: the dilation rate is
left out of the velocities).  The walls' images then move at +-gdot H'/2 while the grains keep the profile
of the taller cell, and the mean profile departs from the affine one v_x = gdot (y - H/2) by a sawtooth of
amplitude ~ (1 - H'/H) gdot H/2.  Only momentum diffusion across the cell removes it, over a strain of
about (H I)^2 phi/(4 pi^2 mu) for the longest mode (5 strain at I = 0.1 in a cell 100 d tall, 45 at
I = 0.3), and until then it reads as a band (dem.shear_bands).

:func:`restore_affine_profile` removes the mean departure of each bin of y/H from the affine profile,
mass-weighted, from the velocities of the bin's grains: the fluctuations about the bin means, the total
momentum and the positions are unchanged.
"""
from __future__ import annotations

import numpy as np

from rheology.domain import check_positive


def restore_affine_profile(state, shear_rate, dt, n_bins) -> float:
    """Put the mean velocity profile of `state` back on v_x = gdot (y - H/2), in place; returns the
    departure removed, as the seed's Delta v of the binned profile before (ESI eq. 1, without noise
    correction).

    Parameters
    ----------
    state : State
        The state; its x velocities (Gear r1) are changed in place.
    shear_rate : float
        gdot, > 0, in 1/t_i.
    dt : float
        The time step the Gear arrays are scaled with, > 0.
    n_bins : int
        Bins of y/H, > 0.

    Returns
    -------
    float
        Delta v of the binned profile before the correction.

    Raises
    ------
    ValueError
        shear_rate, dt or n_bins not positive.
    """
    check_positive("shear_rate", shear_rate)
    check_positive("dt", dt)
    check_positive("n_bins", n_bins)
    from rheology.homogeneity import delta_v2

    n_bins = int(n_bins)
    height = float(state.height)
    y = state.gear_pos[:, 0, 1]
    vx = state.gear_pos[:, 1, 0] / dt
    index = np.minimum((y / height * n_bins).astype(np.int64), n_bins - 1)
    mass = np.bincount(index, weights=state.mass, minlength=n_bins)
    momentum = np.bincount(index, weights=state.mass * vx, minlength=n_bins)
    filled = mass > 0
    centre = (np.arange(n_bins) + 0.5) / n_bins * height
    departure = np.zeros(n_bins)
    departure[filled] = momentum[filled] / mass[filled] - shear_rate * (centre[filled] - 0.5 * height)
    departure -= np.sum(mass * departure) / np.sum(mass)  # no change of the total momentum
    before = float(np.sqrt(delta_v2(centre, shear_rate * (centre - 0.5 * height) + departure, shear_rate,
                                    height)))
    state.gear_pos[:, 1, 0] -= dt * departure[index]
    return before
