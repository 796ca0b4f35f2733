"""The time-step kernel: cell height, forces, correct, seam remap, predict, repeated until a rebuild is due.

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
the run's counter and then what is left of the other runs, so a thread stopped by the operating system
leaves its chunks to the others, while on a free machine each thread keeps working on the same grains.
Each chunk writes only its own rows of the partial-sum arrays, which are then added in chunk order, so the
arithmetic is the same on any number of threads and 1, 2, ... threads agree bit for bit (docs/equations.rst, D6).

Pairs not touching add nothing to any sum, so the trajectory does not depend on which extra pairs the list
holds, i.e. not on when it was rebuilt.  The force on a grain is summed in the order of a gather through
the pair list's CSR: first the pairs where it is the first grain (pair_first, in list order), then those
where it is the second (partner_first/partner_pairs, in list order).  The pair pass adds the first kind as
it goes (``force_first``) and writes each pair's force on its second grain into that grain's slot of the
partner CSR (``force_second``); the grain pass subtracts those slots in order: no scatter, no race.

Arrays of the box (in/out, float64): see BOX_FIELDS.  Scalars reach the kernel as one tuple, ``consts``:
(dt, k, kt, alpha, f0, mu_p, shear_rate, inverse_eta_b, P0, skin, r_list, body_force), the last the
amplitude F of the Kolmogorov body force f_x = F sin(2 pi y/H) per unit mass (0: plane shear), and the contact family as a
tuple of its own (dem.pair_pass.HOOKEAN_CONSTANT by default).  ``timers`` accumulates the
time-stamp-counter ticks of TIMER_FIELDS (dem.chunks.seconds_per_tick converts them).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .boundary import wrap_into
from .chunks import cycle_count, run_end, start_runs, take_chunk
from .grain_pass import GEAR_ROWS, forced_grain_chunk, grain_chunk, set_up_chunk, store_chunk
from .pair_pass import HOOKEAN_CONSTANT, KERNEL, KIN_WIDTH, LANE_ROWS, LANES, pair_chunk
BOX_FIELDS = ("width", "height", "height_rate", "shift", "pressure", "build_height", "build_shift", "strain",
              "seam_momentum", "crossings", "needs_rebuild", "predicted")
# the slots of box, by name (module globals: Numba folds them into constants, free at run time)
(BOX_WIDTH, BOX_HEIGHT, BOX_HEIGHT_RATE, BOX_SHIFT, BOX_PRESSURE, BOX_BUILD_HEIGHT, BOX_BUILD_SHIFT, BOX_STRAIN,
 BOX_SEAM_MOMENTUM, BOX_CROSSINGS, BOX_NEEDS_REBUILD, BOX_PREDICTED) = range(len(BOX_FIELDS))
# accumulated over the steps of a call: stress xx, xy, yx, yy (compression positive), height, contacts, steps
SUM_FIELDS = ("sxx", "sxy", "syx", "syy", "height", "contacts", "steps")
SUM_SXX, SUM_SXY, SUM_SYX, SUM_SYY, SUM_HEIGHT, SUM_CONTACTS, SUM_STEPS = range(len(SUM_FIELDS))
# time-stamp-counter ticks accumulated per sub-step (the serial step bookkeeping is in "reduction")
TIMER_FIELDS = ("set-up and hand-back", "pair pass", "grain pass", "step bookkeeping")


@njit(parallel=True, **KERNEL)
def run_steps(nsteps, grains, pairs, schedule, box, consts, results, family=HOOKEAN_CONSTANT):
    """Advance up to nsteps steps in place; stop after a step whose end fires the rebuild criterion.

    If box[BOX_PREDICTED] is 1 on entry the Gear arrays already hold the first step's prediction; on
    return it says whether they hold the next step's (a rebuild stopped the call before its last step).

    grains = (gear_pos (N,5,2), gear_rot (N,5), radius, mass, inertia, build_position (N,2));
    pairs = (pair_i, pair_j, pair_first, partner_first, partner_pairs, history, touching) of dem.state.State;
    schedule = (bounds, threads): the chunks' grain bounds (dem.chunks.chunk_bounds) and the number of
    threads that take them (the caller's numba.get_num_threads(): it changes the speed, never a bit);
    results = (stress (2,2), which receives the last step's tensor, sums (SUM_FIELDS), timers
    (TIMER_FIELDS)); family = (hertz, inv_rupture), the contact family of dem.contact.contact_law (default:
    the seed's Hookean law with constant f0).  Returns the number of steps taken.
    """
    radius = grains[2]
    pair_j, partner_first = pairs[1], pairs[3]
    stress, sums, timers = results
    dt, k, kt, alpha, f0, mu_p, gdot, inv_eta, p0, skin, r_list, body_force = consts
    law = (dt, k, kt, alpha, f0, mu_p)
    forced = body_force != 0.0   # a Kolmogorov flow: the grain pass with the body force (dem.grain_pass)
    n = radius.size
    bounds, threads = schedule
    nchunk = bounds.size - 1
    workers = max(1, min(threads, nchunk))
    inv_dt = 1.0 / dt
    # np.empty, not np.zeros: in a parallel kernel every np.zeros is a parallel region of its own
    queue = np.empty(workers, dtype=np.int64)    # each run's next chunk
    start_runs(queue, nchunk, workers)
    t_start = cycle_count(queue)
    chunk_contact = np.empty((nchunk, 5))   # sxx, sxy, syx, syy, contacts
    chunk_grain = np.empty((nchunk, 9))     # kinetic sxx, sxy, syy; seam momentum; crossings; u bounding box
    gear = np.empty((GEAR_ROWS, n))
    kinematics = np.empty((n, KIN_WIDTH))
    scales = np.empty((3, n))
    force_first = np.empty((3, n))
    slot = np.empty(pair_j.size, dtype=np.int64)
    partner_grain = np.empty(pair_j.size, dtype=np.int64)
    force_second = np.empty((pair_j.size, 3))
    pair_data = (slot, partner_grain, force_second)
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
        for turn in range(workers):
            run = (worker + turn) % workers
            c = take_chunk(queue, run)
            while c < run_end(run, nchunk, workers):
                set_up_chunk(bounds[c], bounds[c + 1], grains, pairs, gear, kinematics, scales, pair_data,
                             build_height, predict_first)
                c = take_chunk(queue, run)
    t_pair = cycle_count(queue)
    timers[0] += t_pair - t_start
    done = 0
    for step in range(nsteps):
        predict_next = step + 1 < nsteps
        # cell height from the last measured pressure, then the Lees-Edwards offset of the new cell
        height_rate = (pressure - p0) * inv_eta
        new_height = height + height_rate * dt
        dilation = new_height / height
        height = new_height
        velocity_jump = gdot * height
        shift, _turns = wrap_into(shift + velocity_jump * dt, width)
        build_shift += velocity_jump * dt
        # 3. contact forces at the predicted state, y dilated affinely on the fly; history advanced once
        pair_cell = (width, height, shift, dilation, velocity_jump, inv_dt)
        start_runs(queue, nchunk, workers)
        for worker in prange(workers):
            for turn in range(workers):
                run = (worker + turn) % workers
                c = take_chunk(queue, run)
                while c < run_end(run, nchunk, workers):
                    pair_chunk(bounds[c], bounds[c + 1], pairs, kinematics, slot, lanes[worker], lane_pair[worker],
                               force_first, force_second, pair_cell, law, chunk_contact[c], family)
                    c = take_chunk(queue, run)
        t_grain = cycle_count(queue)
        # 4. dilation, gather, correct, seam remap, x wrap, non-affine displacement, kinetic stress,
        #    and the next step's predictor
        grain_cell = (width, height, shift, dilation, velocity_jump, dt, gdot, build_shift, body_force)
        start_runs(queue, nchunk, workers)
        for worker in prange(workers):
            for turn in range(workers):
                run = (worker + turn) % workers
                c = take_chunk(queue, run)
                while c < run_end(run, nchunk, workers):
                    if forced:
                        forced_grain_chunk(bounds[c], bounds[c + 1], grains, gear, kinematics, scales, force_first,
                                           partner_first, partner_grain, force_second, grain_cell, predict_next,
                                           chunk_grain[c])
                    else:
                        grain_chunk(bounds[c], bounds[c + 1], grains, gear, kinematics, scales, force_first,
                                    partner_first, partner_grain, force_second, grain_cell, predict_next, chunk_grain[c])
                    c = take_chunk(queue, run)
        t_sum = cycle_count(queue)
        # 5. stress of the step (chunk order fixed), pressure for the next step, rebuild criterion
        area = width * height
        s_xx = s_xy = s_yx = s_yy = contacts = 0.0
        k_xx = k_xy = k_yy = momentum = crossed = 0.0
        ux_lo = uy_lo = np.inf
        ux_hi = uy_hi = -np.inf
        for c in range(nchunk):
            s_xx += chunk_contact[c, 0]
            s_xy += chunk_contact[c, 1]
            s_yx += chunk_contact[c, 2]
            s_yy += chunk_contact[c, 3]
            contacts += chunk_contact[c, 4]
            k_xx += chunk_grain[c, 0]
            k_xy += chunk_grain[c, 1]
            k_yy += chunk_grain[c, 2]
            momentum += chunk_grain[c, 3]
            crossed += chunk_grain[c, 4]
            ux_lo = min(ux_lo, chunk_grain[c, 5])
            ux_hi = max(ux_hi, chunk_grain[c, 6])
            uy_lo = min(uy_lo, chunk_grain[c, 7])
            uy_hi = max(uy_hi, chunk_grain[c, 8])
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
        timers[1] += t_grain - t_pair
        timers[2] += t_sum - t_grain
        timers[3] += t_end - t_sum
        t_pair = t_end
        if spread + strain_since_build * r_list >= skin:
            box[BOX_NEEDS_REBUILD] = 1.0
            break
    # the state's Gear arrays from the kernel's
    start_runs(queue, nchunk, workers)
    for worker in prange(workers):
        for turn in range(workers):
            run = (worker + turn) % workers
            c = take_chunk(queue, run)
            while c < run_end(run, nchunk, workers):
                store_chunk(bounds[c], bounds[c + 1], gear, grains)
                c = take_chunk(queue, run)
    timers[0] += cycle_count(queue) - t_pair
    box[BOX_PREDICTED] = 1.0 if done < nsteps else 0.0
    box[BOX_HEIGHT] = height
    box[BOX_SHIFT] = shift
    box[BOX_PRESSURE] = pressure
    box[BOX_BUILD_SHIFT] = build_shift
    return done
