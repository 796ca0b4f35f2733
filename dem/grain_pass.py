"""The grain pass of a time step, and the set-up and hand-back of a call, for one chunk of grains.

During a call the kernel keeps the Gear values in its own structure of arrays, ``gear`` (GEAR_ROWS x N:
r0..r4 of x, of y and of the rotation), so that the corrector and predictor loops run in SIMD lanes; the
state's (N, 5, 2) and (N, 5) arrays are read at the set-up and written back at the end of the call.

Grain pass of grains lo:hi (sub-steps 4-5 and the next step's 2, dem.plane_shear):

 1. the forces of the pairs where a grain is second (force_second, in partner-CSR order) are subtracted
    from the sums of those where it is first (force_first): the same order as a gather through the CSR;
    then, only when the body force amplitude F is not 0 (a Kolmogorov flow: :func:`forced_grain_chunk`),
    m_i F sin(2 pi y_i/H) is added to the x force at the predicted, dilated y_i (plane shear, F = 0, runs
    :func:`grain_chunk`, the same code without that pass);
 2. (vector) affine dilation of y; corrector of x, y and the rotation;
 3. (scalar) seam remap (y -= n H, x -= n delta, r1_x -= n U dt), x wrap, non-affine displacement since the
    build (its bounding box is the rebuild criterion) and kinetic stress about the mean shear, summed in
    grain order;
 4. (vector) the next step's predictor, and the packed kinematics rows the pair pass reads.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .boundary import nearest_image, wrap_into
from .gear import correct, predict
from .pair_pass import KERNEL, KIN_MASS, KIN_RADIUS, KIN_SPIN, KIN_VX, KIN_VY, KIN_X, KIN_Y, grains_of

# rows of the kernel's Gear arrays: r0..r4 of x, then of y, then of the rotation
GEAR_X, GEAR_Y, GEAR_ANGLE = 0, 5, 10
GEAR_ROWS = 15
# rows of the kernel's per-grain constants: 1/mass, moment of inertia, y/H at the build
SCALE_INVERSE_MASS, SCALE_INERTIA, SCALE_BUILD = range(3)


@njit(**KERNEL)
def _fill_kinematics(lo, hi, gear, kinematics):
    for i in grains_of(lo, hi):
        kinematics[i, KIN_X] = gear[GEAR_X, i]
        kinematics[i, KIN_Y] = gear[GEAR_Y, i]
        kinematics[i, KIN_VX] = gear[GEAR_X + 1, i]
        kinematics[i, KIN_VY] = gear[GEAR_Y + 1, i]
        kinematics[i, KIN_SPIN] = gear[GEAR_ANGLE + 1, i]


@njit(**KERNEL)
def _predict_chunk(lo, hi, gear):
    for i in grains_of(lo, hi):
        predict(gear, GEAR_X, i)
        predict(gear, GEAR_Y, i)
        predict(gear, GEAR_ANGLE, i)


@njit(**KERNEL)
def set_up_chunk(lo, hi, grains, pairs, gear, kinematics, scales, pair_data, build_height, predict_first):
    """The kernel's copies for grains lo:hi and their pairs: Gear rows (predicted if asked), kinematics
    rows, per-grain constants; the pairs' partner-CSR slots and second grains, and zeroed force_second
    slots.  pair_data = (slot, partner_grain, force_second)."""
    gp, gr, radius, mass, inertia, build_pos = grains
    _pair_i, _pair_j, _pair_first, partner_first, partner_pairs, _hist, _touch = pairs
    slot, partner_grain, force_second = pair_data
    for i in grains_of(lo, hi):
        for order in range(5):
            gear[GEAR_X + order, i] = gp[i, order, 0]
            gear[GEAR_Y + order, i] = gp[i, order, 1]
            gear[GEAR_ANGLE + order, i] = gr[i, order]
        kinematics[i, KIN_RADIUS] = radius[i]
        kinematics[i, KIN_MASS] = mass[i]
        scales[SCALE_INVERSE_MASS, i] = 1.0 / mass[i]
        scales[SCALE_INERTIA, i] = inertia[i]
        scales[SCALE_BUILD, i] = build_pos[i, 1] / build_height
    for q in grains_of(partner_first[lo], partner_first[hi]):
        slot[partner_pairs[q]] = q
        force_second[q, 0] = 0.0
        force_second[q, 1] = 0.0
        force_second[q, 2] = 0.0
    for i in grains_of(lo, hi):
        for q in grains_of(partner_first[i], partner_first[i + 1]):
            partner_grain[q] = i
    if predict_first:
        _predict_chunk(lo, hi, gear)
    _fill_kinematics(lo, hi, gear, kinematics)


@njit(**KERNEL)
def store_chunk(lo, hi, gear, grains):
    """The kernel's Gear rows of grains lo:hi back into the state's arrays."""
    gp, gr = grains[0], grains[1]
    for i in range(lo, hi):
        for order in range(5):
            gp[i, order, 0] = gear[GEAR_X + order, i]
            gp[i, order, 1] = gear[GEAR_Y + order, i]
            gr[i, order] = gear[GEAR_ANGLE + order, i]


@njit(**KERNEL)
def _correct_chunk(lo, hi, gear, scales, force, dilation, half_dt2):
    # one loop per coordinate: with all three in one loop LLVM gives up proving the rows apart
    for i in grains_of(lo, hi):
        correct(gear, GEAR_X, i, half_dt2 * force[0, i] * scales[SCALE_INVERSE_MASS, i])
    for i in grains_of(lo, hi):
        gear[GEAR_Y, i] *= dilation
        correct(gear, GEAR_Y, i, half_dt2 * force[1, i] * scales[SCALE_INVERSE_MASS, i])
    for i in grains_of(lo, hi):
        correct(gear, GEAR_ANGLE, i, half_dt2 * force[2, i] / scales[SCALE_INERTIA, i])


@njit(**KERNEL)
def _add_second(lo, hi, force, partner_first, partner_grain, force_second):
    """force (3 x N) of grains lo:hi: the pairs where a grain is second subtracted, in CSR order."""
    for q in grains_of(partner_first[lo], partner_first[hi]):
        j = np.uint64(partner_grain[q])
        force[0, j] -= force_second[q, 0]
        force[1, j] -= force_second[q, 1]
        force[2, j] += force_second[q, 2]


@njit(**KERNEL)
def _add_body_force(lo, hi, force, gear, mass, dilation, height, body_force):
    """force[0] of grains lo:hi plus the Kolmogorov body force m_i F sin(2 pi y_i/H) (docs/equations.rst D11),
    y_i the predicted y dilated to the new height H (the y the pair pass saw; the sine is periodic, so a
    grain not yet remapped into [0, H) feels the force of its image)."""
    wavenumber = 2.0 * np.pi / height
    for i in grains_of(lo, hi):
        force[0, i] += mass[i] * body_force * np.sin(wavenumber * (gear[GEAR_Y, i] * dilation))


@njit(**KERNEL)
def _remap_chunk(lo, hi, grains, gear, scales, cell, partial):
    """Seam remap, x wrap, non-affine displacement and kinetic stress of grains lo:hi (sub-step 3)."""
    _gp, _gr, _radius, mass, _inertia, build_pos = grains
    width, height, shift, dilation, velocity_jump, dt, gdot, build_shift, _body_force = cell
    inv_dt = 1.0 / dt
    kxx = kxy = kyy = 0.0
    ux_lo = uy_lo = np.inf
    ux_hi = uy_hi = -np.inf
    momentum = 0.0
    crossed = 0.0
    for i in grains_of(lo, hi):
        y, m = wrap_into(gear[GEAR_Y, i], height)
        if m != 0:
            gear[GEAR_Y, i] = y
            gear[GEAR_X, i] -= m * shift
            gear[GEAR_X + 1, i] -= m * velocity_jump * dt
            momentum -= m * mass[i] * velocity_jump
            crossed += abs(m)
        x, _mx = wrap_into(gear[GEAR_X, i], width)
        gear[GEAR_X, i] = x
        ux, uy, _mu = nearest_image(x - build_pos[i, 0] - build_shift * (scales[SCALE_BUILD, i] - 0.5),
                                    y - scales[SCALE_BUILD, i] * height, width, height, shift)
        ux_lo = min(ux_lo, ux)
        ux_hi = max(ux_hi, ux)
        uy_lo = min(uy_lo, uy)
        uy_hi = max(uy_hi, uy)
        vx = gear[GEAR_X + 1, i] * inv_dt - gdot * (y - 0.5 * height)
        vy = gear[GEAR_Y + 1, i] * inv_dt
        kxx += mass[i] * vx * vx
        kxy += mass[i] * vx * vy
        kyy += mass[i] * vy * vy
    partial[0] = kxx
    partial[1] = kxy
    partial[2] = kyy
    partial[3] = momentum
    partial[4] = crossed
    partial[5] = ux_lo
    partial[6] = ux_hi
    partial[7] = uy_lo
    partial[8] = uy_hi


@njit(**KERNEL)
def grain_chunk(lo, hi, grains, gear, kinematics, scales, force, partner_first, partner_grain, force_second, cell,
                predict_next, partial):
    """Sub-steps 1-4 of the module docstring for grains lo:hi.  cell = (L_x, H, delta, dilation, U, dt, gdot,
    shear offset since the build, body force amplitude F).  partial receives the kinetic stress sums xx, xy, yy, the seam momentum,
    the crossings and the bounding box (x lo, x hi, y lo, y hi) of the non-affine displacements."""
    _add_second(lo, hi, force, partner_first, partner_grain, force_second)
    _correct_chunk(lo, hi, gear, scales, force, cell[3], 0.5 * cell[5] * cell[5])
    _remap_chunk(lo, hi, grains, gear, scales, cell, partial)
    if predict_next:
        _predict_chunk(lo, hi, gear)
        _fill_kinematics(lo, hi, gear, kinematics)


@njit(**KERNEL)
def forced_grain_chunk(lo, hi, grains, gear, kinematics, scales, force, partner_first, partner_grain, force_second,
                       cell, predict_next, partial):
    """:func:`grain_chunk` with the Kolmogorov body force added to the x force before the corrector (cell[8] =
    F); dem.timestep calls it only when F != 0, so that plane shear runs grain_chunk's code unchanged."""
    _add_second(lo, hi, force, partner_first, partner_grain, force_second)
    _add_body_force(lo, hi, force, gear, grains[3], cell[3], cell[1], cell[8])
    _correct_chunk(lo, hi, gear, scales, force, cell[3], 0.5 * cell[5] * cell[5])
    _remap_chunk(lo, hi, grains, gear, scales, cell, partial)
    if predict_next:
        _predict_chunk(lo, hi, gear)
        _fill_kinematics(lo, hi, gear, kinematics)
