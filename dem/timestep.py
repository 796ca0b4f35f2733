"""The time-step kernel: cell height, forces, correct, seam remap, predict, repeated until a rebuild is due.

The sub-steps (numbered in dem.substeps), by the part of a step that runs them:

{PASSES}

A call (``run_steps``) has three kinds of parallel region:

 - set-up, once: the kernel's own copies of the state for the call (dem.grain_pass.set_up_chunk): the
   Gear values as a structure of arrays, predicted if they are not yet, a packed 64-byte row of the
   predicted position, velocity, spin, radius and mass of every grain (``kinematics``, what the pair pass
   reads of a partner), per-grain constants, and per pair its slot in the partner CSR;
 - per step, two: the pair pass (dem.pair_pass: forces and contact stress) and the grain pass
   (dem.grain_pass: gather, dilation, corrector, remap, kinetic stress, and the *next* step's predictor,
   fused);
 - hand-back, once: the Gear values back into the state's arrays.

The last step of a call does not predict, so between calls the state holds corrected values.  Between the
regions of a step the serial bookkeeping adds the chunks' partial sums, sets the stress and pressure,
the next cell height and offset, and tests the rebuild criterion (dem.neighbours).

Threads: the grains are cut into fixed chunks whose bounds depend on N only (dem.chunks); a pair belongs
to the chunk of its first grain.  In each region a worker takes the chunks of its own run of chunks from
the run's counter and then what is left of the other runs (dem.chunks.chunks_taken, the one loop of all
four regions), so a thread stopped by the operating system leaves its chunks to the others, while on a
free machine each thread keeps working on the same grains.
Each chunk writes only its own rows of the partial-sum arrays, which are then added in chunk order, so the
arithmetic is the same on any number of threads and 1, 2, ... threads agree bit for bit (docs/equations.rst, D6).

Pairs not touching add nothing to any sum, so the trajectory does not depend on which extra pairs the list
holds, i.e. not on when it was rebuilt.  The force on a grain is summed in the order of a gather through
the pair list's CSR: first the pairs where it is the first grain (pair_first, in list order), then those
where it is the second (partner_first/partner_pairs, in list order).  The pair pass adds the first kind as
it goes (``force_first``) and writes each pair's force on its second grain into that grain's slot of the
partner CSR (``force_second``); the grain pass subtracts those slots in order: no scatter, no race.

Arrays of the box (in/out, float64): see BOX_FIELDS.  Scalars reach the kernel as one tuple, ``consts``
(:class:`StepConstants`, dem.plane_shear.kernel_constants), body_force the amplitude F of the Kolmogorov
body force f_x = F sin(2 pi y/H) per unit mass (0: plane shear), and the contact family as a tuple of its
own (dem.contact.ContactFamily; dem.contact.HOOKEAN_CONSTANT by default).  ``timers`` accumulates the
time-stamp-counter ticks of TIMER_FIELDS (dem.chunks.seconds_per_tick converts them).  Every tuple is read
by named slots (module globals that Numba folds into constants), so a plain tuple in the same order is
read alike.
"""
from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from .boundary import wrap_into
from .chunks import chunks_taken, cycle_count, start_runs
from .contact import HOOKEAN_CONSTANT, ContactLaw
from .grain_pass import (
    GEAR_ROWS,
    GRAIN_CROSSINGS,
    GRAIN_KXX,
    GRAIN_KXY,
    GRAIN_KYY,
    GRAIN_MOMENTUM,
    GRAIN_SUM_FIELDS,
    GRAIN_UX_HI,
    GRAIN_UX_LO,
    GRAIN_UY_HI,
    GRAIN_UY_LO,
    GRAINS_RADIUS,
    GrainCell,
    PairSlots,
    forced_grain_chunk,
    grain_chunk,
    set_up_chunk,
    store_chunk,
)
from .pair_pass import (
    CONTACT_COUNT,
    CONTACT_SUM_FIELDS,
    CONTACT_SXX,
    CONTACT_SXY,
    CONTACT_SYX,
    CONTACT_SYY,
    KERNEL,
    KIN_WIDTH,
    LANE_ROWS,
    LANES,
    PAIRS_J,
    PAIRS_PARTNER_FIRST,
    PairCell,
    pair_chunk,
)
from .substeps import CELL, CORRECT, DILATE, FORCES, PREDICT, REMAP, STRESS, substep_list

if __doc__:
    __doc__ = __doc__.replace("{PASSES}", "\n".join(
        f" {part}:\n" + substep_list(*numbers, indent=3) for part, numbers in
        (("pair pass", (DILATE, FORCES)), ("grain pass", (DILATE, CORRECT, REMAP, PREDICT)),
         ("step bookkeeping, serial", (STRESS, CELL)))))

# The scalars of a call (dem.plane_shear.kernel_constants): the contact law's (dem.contact.ContactLaw),
# then gdot, 1/eta_b, P0, the skin, the list radius r_list (max d + skin) and the body force amplitude F.
StepConstants = namedtuple("StepConstants", ContactLaw._fields + ("shear_rate", "inverse_eta_b", "P0", "skin",
                                                                  "r_list", "body_force"))
(CONST_DT, CONST_K, CONST_KT, CONST_ALPHA, CONST_F0, CONST_MU_P, CONST_SHEAR_RATE, CONST_INVERSE_ETA_B, CONST_P0,
 CONST_SKIN, CONST_R_LIST, CONST_BODY_FORCE) = range(len(StepConstants._fields))
# schedule: the chunks' grain bounds (dem.chunks.chunk_bounds) and the number of threads that take them
Schedule = namedtuple("Schedule", "bounds threads")
SCHEDULE_BOUNDS, SCHEDULE_THREADS = range(len(Schedule._fields))
# results: the last step's stress tensor (2, 2), the sums over the call (SUM_FIELDS), the timers (TIMER_FIELDS)
StepResults = namedtuple("StepResults", "stress sums timers")
RESULTS_STRESS, RESULTS_SUMS, RESULTS_TIMERS = range(len(StepResults._fields))
BOX_FIELDS = ("width", "height", "height_rate", "shift", "pressure", "build_height", "build_shift", "strain",
              "seam_momentum", "crossings", "needs_rebuild", "predicted")
# the slots of box, by name (module globals: Numba folds them into constants, free at run time)
(BOX_WIDTH, BOX_HEIGHT, BOX_HEIGHT_RATE, BOX_SHIFT, BOX_PRESSURE, BOX_BUILD_HEIGHT, BOX_BUILD_SHIFT, BOX_STRAIN,
 BOX_SEAM_MOMENTUM, BOX_CROSSINGS, BOX_NEEDS_REBUILD, BOX_PREDICTED) = range(len(BOX_FIELDS))
# accumulated over the steps of a call: stress xx, xy, yx, yy (compression positive), height, contacts, steps
SUM_FIELDS = ("sxx", "sxy", "syx", "syy", "height", "contacts", "steps")
SUM_SXX, SUM_SXY, SUM_SYX, SUM_SYY, SUM_HEIGHT, SUM_CONTACTS, SUM_STEPS = range(len(SUM_FIELDS))
# time-stamp-counter ticks accumulated per part of a call (the serial STRESS and CELL are "step bookkeeping")
TIMER_FIELDS = ("set-up and hand-back", "pair pass", "grain pass", "step bookkeeping")
TIMER_SET_UP, TIMER_PAIR_PASS, TIMER_GRAIN_PASS, TIMER_BOOKKEEPING = range(len(TIMER_FIELDS))


@njit(parallel=True, **KERNEL)
def run_steps(nsteps, grains, pairs, schedule, box, consts, results, family=HOOKEAN_CONSTANT):
    """Advance up to nsteps steps in place; stop after a step whose end fires the rebuild criterion.

    If box[BOX_PREDICTED] is 1 on entry the Gear arrays already hold the first step's prediction; on
    return it says whether they hold the next step's (a rebuild stopped the call before its last step).

    Parameters
    ----------
    nsteps : int
        The most steps to take.
    grains : dem.grain_pass.Grains
        gear_pos (N, 5, 2), gear_rot (N, 5), radius, mass, inertia, build_position (N, 2); the Gear arrays
        are advanced in place.
    pairs : dem.pair_pass.PairList
        The pair list of dem.state.State; springs and bonds advanced in place.
    schedule : Schedule
        The chunks' grain bounds and the number of threads (the caller's numba.get_num_threads(): it
        changes the speed, never a bit).
    box : numpy.ndarray
        float64 array in the order of BOX_FIELDS: the cell and the call's flags, read and written in place.
    consts : StepConstants
        The scalars of the call.
    results : StepResults
        stress receives the last step's tensor; sums (SUM_FIELDS) and timers (TIMER_FIELDS, in ticks) are
        added to.
    family : dem.contact.ContactFamily
        The contact family (default: the seed's Hookean law with constant f0).

    Returns
    -------
    int
        The number of steps taken.
    """
    radius = grains[GRAINS_RADIUS]
    pair_j, partner_first = pairs[PAIRS_J], pairs[PAIRS_PARTNER_FIRST]
    stress, sums, timers = results[RESULTS_STRESS], results[RESULTS_SUMS], results[RESULTS_TIMERS]
    dt, gdot, inv_eta, p0 = consts[CONST_DT], consts[CONST_SHEAR_RATE], consts[CONST_INVERSE_ETA_B], consts[CONST_P0]
    skin, r_list, body_force = consts[CONST_SKIN], consts[CONST_R_LIST], consts[CONST_BODY_FORCE]
    law = ContactLaw(dt=dt, k=consts[CONST_K], kt=consts[CONST_KT], alpha=consts[CONST_ALPHA], f0=consts[CONST_F0],
                     mu_p=consts[CONST_MU_P])
    forced = body_force != 0.0   # a Kolmogorov flow: the grain pass with the body force (dem.grain_pass)
    n = radius.size
    bounds, threads = schedule[SCHEDULE_BOUNDS], schedule[SCHEDULE_THREADS]
    nchunk = bounds.size - 1
    workers = max(1, min(threads, nchunk))
    inv_dt = 1.0 / dt
    # np.empty, not np.zeros: in a parallel kernel every np.zeros is a parallel region of its own
    queue = np.empty(workers, dtype=np.int64)    # each run's next chunk
    start_runs(queue, nchunk, workers)
    t_start = cycle_count(queue)
    chunk_contact = np.empty((nchunk, len(CONTACT_SUM_FIELDS)))   # a row per chunk, by CONTACT_*
    chunk_grain = np.empty((nchunk, len(GRAIN_SUM_FIELDS)))       # a row per chunk, by GRAIN_*
    gear = np.empty((GEAR_ROWS, n))
    kinematics = np.empty((n, KIN_WIDTH))
    scales = np.empty((3, n))
    force_first = np.empty((3, n))
    slot = np.empty(pair_j.size, dtype=np.int64)
    partner_grain = np.empty(pair_j.size, dtype=np.int64)
    force_second = np.empty((pair_j.size, 3))
    pair_slots = PairSlots(slot=slot, partner_grain=partner_grain, force_second=force_second)
    lanes = np.empty((workers, LANE_ROWS, LANES))
    lane_pair = np.empty((workers, LANES), dtype=np.int64)
    width = box[BOX_WIDTH]
    height = box[BOX_HEIGHT]
    shift = box[BOX_SHIFT]
    pressure = box[BOX_PRESSURE]
    build_height = box[BOX_BUILD_HEIGHT]
    build_shift = box[BOX_BUILD_SHIFT]
    if nsteps <= 0:
        return 0
    predict_first = box[BOX_PREDICTED] == 0.0
    start_runs(queue, nchunk, workers)
    for worker in prange(workers):
        for c in chunks_taken(queue, worker, nchunk, workers):
            set_up_chunk(bounds[c], bounds[c + 1], grains, pairs, gear, kinematics, scales, pair_slots,
                         build_height, predict_first)
    t_pair = cycle_count(queue)
    timers[TIMER_SET_UP] += t_pair - t_start
    done = 0
    for step in range(nsteps):
        predict_next = step + 1 < nsteps
        # CELL: the height from the last measured pressure, then the Lees-Edwards offset of the new cell
        height_rate = (pressure - p0) * inv_eta
        new_height = height + height_rate * dt
        dilation = new_height / height
        height = new_height
        velocity_jump = gdot * height
        shift, _turns = wrap_into(shift + velocity_jump * dt, width)
        build_shift += velocity_jump * dt
        # the pair pass: FORCES at the predicted state, y dilated (DILATE) on the fly; history advanced once
        pair_cell = PairCell(width=width, height=height, shift=shift, dilation=dilation, velocity_jump=velocity_jump,
                             inv_dt=inv_dt)
        start_runs(queue, nchunk, workers)
        for worker in prange(workers):
            for c in chunks_taken(queue, worker, nchunk, workers):
                pair_chunk(bounds[c], bounds[c + 1], pairs, kinematics, slot, lanes[worker], lane_pair[worker],
                           force_first, force_second, pair_cell, law, chunk_contact[c], family)
        t_grain = cycle_count(queue)
        # the grain pass: DILATE, CORRECT (gather, body force, corrector), REMAP (seam remap, x wrap,
        # non-affine displacement, kinetic stress), and the next step's PREDICT
        grain_cell = GrainCell(width=width, height=height, shift=shift, dilation=dilation,
                               velocity_jump=velocity_jump, dt=dt, shear_rate=gdot, build_shift=build_shift,
                               body_force=body_force)
        start_runs(queue, nchunk, workers)
        for worker in prange(workers):
            for c in chunks_taken(queue, worker, nchunk, workers):
                if forced:
                    forced_grain_chunk(bounds[c], bounds[c + 1], grains, gear, kinematics, scales, force_first,
                                       partner_first, partner_grain, force_second, grain_cell, predict_next,
                                       chunk_grain[c])
                else:
                    grain_chunk(bounds[c], bounds[c + 1], grains, gear, kinematics, scales, force_first,
                                partner_first, partner_grain, force_second, grain_cell, predict_next, chunk_grain[c])
        t_sum = cycle_count(queue)
        # STRESS: the step's tensor (chunk order fixed), the pressure for the next step, rebuild criterion
        area = width * height
        s_xx = s_xy = s_yx = s_yy = contacts = 0.0
        k_xx = k_xy = k_yy = momentum = crossed = 0.0
        ux_lo = uy_lo = np.inf
        ux_hi = uy_hi = -np.inf
        for c in range(nchunk):
            s_xx += chunk_contact[c, CONTACT_SXX]
            s_xy += chunk_contact[c, CONTACT_SXY]
            s_yx += chunk_contact[c, CONTACT_SYX]
            s_yy += chunk_contact[c, CONTACT_SYY]
            contacts += chunk_contact[c, CONTACT_COUNT]
            k_xx += chunk_grain[c, GRAIN_KXX]
            k_xy += chunk_grain[c, GRAIN_KXY]
            k_yy += chunk_grain[c, GRAIN_KYY]
            momentum += chunk_grain[c, GRAIN_MOMENTUM]
            crossed += chunk_grain[c, GRAIN_CROSSINGS]
            ux_lo = min(ux_lo, chunk_grain[c, GRAIN_UX_LO])
            ux_hi = max(ux_hi, chunk_grain[c, GRAIN_UX_HI])
            uy_lo = min(uy_lo, chunk_grain[c, GRAIN_UY_LO])
            uy_hi = max(uy_hi, chunk_grain[c, GRAIN_UY_HI])
        stress[0, 0] = (s_xx + k_xx) / area
        stress[0, 1] = (s_xy + k_xy) / area
        stress[1, 0] = (s_yx + k_xy) / area
        stress[1, 1] = (s_yy + k_yy) / area
        pressure = stress[1, 1]
        sums[SUM_SXX] += stress[0, 0]
        sums[SUM_SXY] += stress[0, 1]
        sums[SUM_SYX] += stress[1, 0]
        sums[SUM_SYY] += stress[1, 1]
        sums[SUM_HEIGHT] += height
        sums[SUM_CONTACTS] += contacts
        sums[SUM_STEPS] += 1.0
        box[BOX_STRAIN] += gdot * dt
        box[BOX_SEAM_MOMENTUM] += momentum
        box[BOX_CROSSINGS] += crossed
        box[BOX_HEIGHT_RATE] = height_rate
        done += 1
        strain_since_build = abs(build_shift) / build_height + abs(height / build_height - 1.0)
        spread = math.sqrt((ux_hi - ux_lo) ** 2 + (uy_hi - uy_lo) ** 2)
        t_end = cycle_count(queue)
        timers[TIMER_PAIR_PASS] += t_grain - t_pair
        timers[TIMER_GRAIN_PASS] += t_sum - t_grain
        timers[TIMER_BOOKKEEPING] += t_end - t_sum
        t_pair = t_end
        if spread + strain_since_build * r_list >= skin:
            box[BOX_NEEDS_REBUILD] = 1.0
            break
    # the state's Gear arrays from the kernel's
    start_runs(queue, nchunk, workers)
    for worker in prange(workers):
        for c in chunks_taken(queue, worker, nchunk, workers):
            store_chunk(bounds[c], bounds[c + 1], gear, grains)
    timers[TIMER_SET_UP] += cycle_count(queue) - t_pair
    box[BOX_PREDICTED] = 1.0 if done < nsteps else 0.0
    box[BOX_HEIGHT] = height
    box[BOX_SHIFT] = shift
    box[BOX_PRESSURE] = pressure
    box[BOX_BUILD_SHIFT] = build_shift
    return done
