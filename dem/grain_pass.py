"""The grain pass of a time step, and the set-up and hand-back of a call, for one chunk of grains.

During a call the kernel keeps the Gear values in its own structure of arrays, ``gear`` (GEAR_ROWS x N:
r0..r4 of x, of y and of the rotation), so that the corrector and predictor loops run in SIMD lanes; the
state's (N, 5, 2) and (N, 5) arrays are read at the set-up and written back at the end of the call.

Grain pass of grains lo:hi, the sub-steps (dem.substeps)

{SUBSTEPS}

in four loops:

 - CORRECT's gather: the forces of the pairs where a grain is second (force_second, in partner-CSR order)
   are subtracted from the sums of those where it is first (force_first): the same order as a gather
   through the CSR; then, only when the body force amplitude F is not 0 (a Kolmogorov flow:
   :func:`forced_grain_chunk`), m_i F sin(2 pi y_i/H) is added to the x force at the predicted, dilated
   y_i (plane shear, F = 0, runs :func:`grain_chunk`, the same code without that pass);
 - (vector) DILATE of the stored y; CORRECT's corrector of x, y and the rotation;
 - (scalar) REMAP: seam remap (y -= n H, x -= n delta, r1_x -= n U dt), x wrap, non-affine displacement
   since the build (its bounding box is the rebuild criterion) and kinetic stress about the mean shear,
   summed in grain order;
 - (vector) the next step's PREDICT, and the packed kinematics rows the pair pass reads.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from .boundary import nearest_image, wrap_into
from .gear import correct, predict
from .pair_pass import (
    KERNEL,
    KIN_MASS,
    KIN_RADIUS,
    KIN_SPIN,
    KIN_VX,
    KIN_VY,
    KIN_X,
    KIN_Y,
    PAIRS_PARTNER_FIRST,
    PAIRS_PARTNER_PAIRS,
    grains_of,
)
from .substeps import CORRECT, DILATE, PREDICT, REMAP, substep_list

if __doc__:
    __doc__ = __doc__.replace("{SUBSTEPS}", substep_list(DILATE, CORRECT, REMAP, PREDICT))

# rows of the kernel's Gear arrays: r0..r4 of x, then of y, then of the rotation
GEAR_X, GEAR_Y, GEAR_ANGLE = 0, 5, 10
GEAR_ROWS = 15
# rows of the kernel's per-grain constants: 1/mass, moment of inertia, y/H at the build
SCALE_INVERSE_MASS, SCALE_INERTIA, SCALE_BUILD = range(3)

# The tuples the grain pass reads, by slot (module globals: Numba folds them into constants, so a slot
# costs what a bare index costs; a plain tuple in the same order is read alike).
# The grains of dem.state.State: the Gear arrays (N, 5, 2) and (N, 5), radius, mass, moment of inertia and
# the positions at the pair list's build.
Grains = namedtuple("Grains", "gear_pos gear_rot radius mass inertia build_position")
(GRAINS_GEAR_POS, GRAINS_GEAR_ROT, GRAINS_RADIUS, GRAINS_MASS, GRAINS_INERTIA,
 GRAINS_BUILD_POSITION) = range(len(Grains._fields))
# The kernel's per-pair arrays: each pair's slot in the partner CSR, its second grain, and the force on
# that grain (f_x, f_y, torque) the pair pass writes into the slot.
PairSlots = namedtuple("PairSlots", "slot partner_grain force_second")
SLOTS_SLOT, SLOTS_PARTNER_GRAIN, SLOTS_FORCE_SECOND = range(len(PairSlots._fields))
# The cell as the grain pass sees it: L_x, the new height H', the Lees-Edwards offset delta, the dilation
# H'/H, the velocity jump U = gdot H', dt, gdot, the shear offset since the pair list's build, and the body
# force amplitude F (0: plane shear).
GrainCell = namedtuple("GrainCell", "width height shift dilation velocity_jump dt shear_rate build_shift body_force")
(GRAIN_CELL_WIDTH, GRAIN_CELL_HEIGHT, GRAIN_CELL_SHIFT, GRAIN_CELL_DILATION, GRAIN_CELL_VELOCITY_JUMP, GRAIN_CELL_DT,
 GRAIN_CELL_SHEAR_RATE, GRAIN_CELL_BUILD_SHIFT, GRAIN_CELL_BODY_FORCE) = range(len(GrainCell._fields))
# A chunk's row of grain sums: the kinetic stress sums xx, xy, yy, the seam momentum, the crossings, and the
# bounding box (x lo, x hi, y lo, y hi) of the non-affine displacements since the build.
GRAIN_SUM_FIELDS = ("kxx", "kxy", "kyy", "seam_momentum", "crossings", "ux_lo", "ux_hi", "uy_lo", "uy_hi")
(GRAIN_KXX, GRAIN_KXY, GRAIN_KYY, GRAIN_MOMENTUM, GRAIN_CROSSINGS, GRAIN_UX_LO, GRAIN_UX_HI, GRAIN_UY_LO,
 GRAIN_UY_HI) = range(len(GRAIN_SUM_FIELDS))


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
def set_up_chunk(lo, hi, grains, pairs, gear, kinematics, scales, pair_slots, build_height, predict_first):
    """The kernel's copies for grains lo:hi and their pairs: Gear rows (predicted if asked), kinematics
    rows, per-grain constants; the pairs' partner-CSR slots and second grains, and zeroed force_second
    slots.

    Parameters
    ----------
    lo, hi : int
        The chunk's grains lo:hi.
    grains : Grains
        The state's grain arrays (read).
    pairs : dem.pair_pass.PairList
        The pair list; its partner CSR is read.
    gear : numpy.ndarray
        (GEAR_ROWS, N) float64, the kernel's Gear rows; columns lo:hi written.
    kinematics : numpy.ndarray
        (N, KIN_WIDTH) float64, the packed kinematics rows the pair pass reads; rows lo:hi written.
    scales : numpy.ndarray
        (3, N) float64 per-grain constants (1/mass, moment of inertia, y/H at the build); columns lo:hi
        written.
    pair_slots : PairSlots
        The per-pair arrays; the slots and second grains of the chunk's partner pairs are written and
        their force_second rows zeroed.
    build_height : float
        The cell height H at the pair list's build, in d.
    predict_first : bool
        Apply the Gear predictor to the copied rows before filling the kinematics.
    """
    gp, gr, radius = grains[GRAINS_GEAR_POS], grains[GRAINS_GEAR_ROT], grains[GRAINS_RADIUS]
    mass, inertia, build_pos = grains[GRAINS_MASS], grains[GRAINS_INERTIA], grains[GRAINS_BUILD_POSITION]
    partner_first, partner_pairs = pairs[PAIRS_PARTNER_FIRST], pairs[PAIRS_PARTNER_PAIRS]
    slot, partner_grain = pair_slots[SLOTS_SLOT], pair_slots[SLOTS_PARTNER_GRAIN]
    force_second = pair_slots[SLOTS_FORCE_SECOND]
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
    """The kernel's Gear rows of grains lo:hi back into the state's arrays.

    Parameters
    ----------
    lo, hi : int
        The chunk's grains lo:hi.
    gear : numpy.ndarray
        (GEAR_ROWS, N) float64, the kernel's Gear rows (read).
    grains : Grains
        The state's grain arrays; gear_pos and gear_rot of grains lo:hi are written.
    """
    gp, gr = grains[GRAINS_GEAR_POS], grains[GRAINS_GEAR_ROT]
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
def _remap_chunk(lo, hi, grains, gear, scales, grain_cell, partial):
    """Seam remap, x wrap, non-affine displacement and kinetic stress of grains lo:hi (sub-step REMAP)."""
    mass, build_pos = grains[GRAINS_MASS], grains[GRAINS_BUILD_POSITION]
    width, height, shift = grain_cell[GRAIN_CELL_WIDTH], grain_cell[GRAIN_CELL_HEIGHT], grain_cell[GRAIN_CELL_SHIFT]
    velocity_jump, dt = grain_cell[GRAIN_CELL_VELOCITY_JUMP], grain_cell[GRAIN_CELL_DT]
    gdot, build_shift = grain_cell[GRAIN_CELL_SHEAR_RATE], grain_cell[GRAIN_CELL_BUILD_SHIFT]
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
    partial[GRAIN_KXX] = kxx
    partial[GRAIN_KXY] = kxy
    partial[GRAIN_KYY] = kyy
    partial[GRAIN_MOMENTUM] = momentum
    partial[GRAIN_CROSSINGS] = crossed
    partial[GRAIN_UX_LO] = ux_lo
    partial[GRAIN_UX_HI] = ux_hi
    partial[GRAIN_UY_LO] = uy_lo
    partial[GRAIN_UY_HI] = uy_hi


@njit(**KERNEL)
def grain_chunk(lo, hi, grains, gear, kinematics, scales, force, partner_first, partner_grain, force_second,
                grain_cell, predict_next, partial):
    """The grain pass of the module docstring for grains lo:hi, without a body force.

    Parameters
    ----------
    lo, hi : int
        The chunk's grains lo:hi.
    grains : Grains
        The state's grain arrays (mass and build positions read).
    gear : numpy.ndarray
        (GEAR_ROWS, N) float64, the kernel's Gear rows; columns lo:hi corrected, remapped (and predicted).
    kinematics : numpy.ndarray
        (N, KIN_WIDTH) float64 packed kinematics rows; rows lo:hi refilled when predict_next.
    scales : numpy.ndarray
        (3, N) float64 per-grain constants written by :func:`set_up_chunk`.
    force : numpy.ndarray
        (3, N) float64 force_first: x and y force and torque summed by the pair pass; columns lo:hi completed.
    partner_first : numpy.ndarray
        (N + 1,) partner-CSR offsets: the pairs where grain i is second are slots partner_first[i]:[i + 1].
    partner_grain : numpy.ndarray
        The second grain of each partner-CSR slot.
    force_second : numpy.ndarray
        (pairs, 3) float64, the force and torque on each pair's second grain, by partner-CSR slot.
    grain_cell : GrainCell
        The cell as the grain pass sees it (its body_force is not read).
    predict_next : bool
        Apply the next step's predictor and refill the kinematics rows.
    partial : numpy.ndarray
        The chunk's row of GRAIN_SUM_FIELDS, overwritten with its grain sums.
    """
    dt = grain_cell[GRAIN_CELL_DT]
    _add_second(lo, hi, force, partner_first, partner_grain, force_second)
    _correct_chunk(lo, hi, gear, scales, force, grain_cell[GRAIN_CELL_DILATION], 0.5 * dt * dt)
    _remap_chunk(lo, hi, grains, gear, scales, grain_cell, partial)
    if predict_next:
        _predict_chunk(lo, hi, gear)
        _fill_kinematics(lo, hi, gear, kinematics)


@njit(**KERNEL)
def forced_grain_chunk(lo, hi, grains, gear, kinematics, scales, force, partner_first, partner_grain, force_second,
                       grain_cell, predict_next, partial):
    """:func:`grain_chunk` with the Kolmogorov body force added to the x force before the corrector
    (grain_cell's body_force F); dem.timestep calls it only when F != 0, so that plane shear runs
    grain_chunk's code unchanged.

    Parameters
    ----------
    lo, hi : int
        The chunk's grains lo:hi.
    grains : Grains
        The state's grain arrays (mass and build positions read).
    gear : numpy.ndarray
        (GEAR_ROWS, N) float64, the kernel's Gear rows; columns lo:hi corrected, remapped (and predicted).
    kinematics : numpy.ndarray
        (N, KIN_WIDTH) float64 packed kinematics rows; rows lo:hi refilled when predict_next.
    scales : numpy.ndarray
        (3, N) float64 per-grain constants written by :func:`set_up_chunk`.
    force : numpy.ndarray
        (3, N) float64 force_first: x and y force and torque summed by the pair pass; columns lo:hi completed.
    partner_first : numpy.ndarray
        (N + 1,) partner-CSR offsets: the pairs where grain i is second are slots partner_first[i]:[i + 1].
    partner_grain : numpy.ndarray
        The second grain of each partner-CSR slot.
    force_second : numpy.ndarray
        (pairs, 3) float64, the force and torque on each pair's second grain, by partner-CSR slot.
    grain_cell : GrainCell
        The cell as the grain pass sees it, with the body force amplitude F (an acceleration).
    predict_next : bool
        Apply the next step's predictor and refill the kinematics rows.
    partial : numpy.ndarray
        The chunk's row of GRAIN_SUM_FIELDS, overwritten with its grain sums.
    """
    dt, dilation = grain_cell[GRAIN_CELL_DT], grain_cell[GRAIN_CELL_DILATION]
    _add_second(lo, hi, force, partner_first, partner_grain, force_second)
    _add_body_force(lo, hi, force, gear, grains[GRAINS_MASS], dilation, grain_cell[GRAIN_CELL_HEIGHT],
                    grain_cell[GRAIN_CELL_BODY_FORCE])
    _correct_chunk(lo, hi, gear, scales, force, dilation, 0.5 * dt * dt)
    _remap_chunk(lo, hi, grains, gear, scales, grain_cell, partial)
    if predict_next:
        _predict_chunk(lo, hi, gear)
        _fill_kinematics(lo, hi, gear, kinematics)
