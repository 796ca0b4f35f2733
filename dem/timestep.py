"""The time-step kernel: cell height, forces, correct, seam remap, predict, repeated until a rebuild is due.

One step costs two parallel regions: the pair pass (forces) and the grain pass (dilation, corrector,
remap, and the *next* step's predictor, fused).  Only the first step of a call runs a separate set-up
pass (predictor if needed, and the kernel's own copies of the predicted state); the last step of a call
does not predict, so between calls the state holds corrected values.

Threads: the grains are cut into fixed chunks whose bounds depend on N only (dem.chunks); a pair belongs
to the chunk of its first grain.  In each region the threads take the chunks one by one from a shared
counter, so a thread stopped by the operating system leaves its chunks to the others.  Each chunk writes
only its own rows of the partial-sum arrays, which are then added in chunk order, so the arithmetic is
the same on any number of threads and 1, 2, ... threads agree bit for bit (dem.md section 2.2).

Pairs not touching add nothing to any sum, so the trajectory does not depend on which extra pairs the list
holds, i.e. not on when it was rebuilt.  The force on a grain is summed in the same order as a gather
through the pair list's CSR would: first the pairs where it is the first grain (pair_first, in the
order of the list), then those where it is the second (partner_first/partner_pairs, in the order of the
list).  The pair pass adds the first kind as it goes (``force_first``, one row per grain) and writes each
pair's force on its second grain into that grain's slot of the partner CSR (``force_second``), so the
grain pass reads its second kind contiguously: no scatter, no race.

The pair pass reads every partner's predicted position, velocity, spin, radius and mass from one packed
row of ``kinematics`` (one cache line) that the grain pass writes after its predictor.

Arrays of the box (in/out, float64): see BOX_FIELDS.  Scalars reach the kernel as one tuple, ``consts``:
(dt, k, kt, alpha, f0, mu_p, shear_rate, inverse_eta_b, P0, skin, r_list).  ``timers`` accumulates the
time-stamp-counter ticks of TIMER_FIELDS.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .boundary import nearest_image, wrap_into
from .chunks import cycle_count, take_chunk
from .contact import pair_contact
from .gear import correct, correct_angle, predict, predict_angle

# fastmath without nnan/ninf (the kernel compares with inf): same code on any thread count, so still
# bit-identical between 1 and 2 threads
FAST_MATH = {"nsz", "arcp", "contract"}
BOX_FIELDS = ("width", "height", "height_rate", "shift", "pressure", "build_height", "build_shift", "strain",
              "seam_momentum", "crossings", "needs_rebuild", "predicted")
# accumulated over the steps of a call: stress xx, xy, yx, yy (compression positive), height, contacts, steps
SUM_FIELDS = ("sxx", "sxy", "syx", "syy", "height", "contacts", "steps")
# time-stamp-counter ticks accumulated per sub-step (the serial step bookkeeping is in "reduction")
TIMER_FIELDS = ("set-up", "pair pass", "grain pass", "reduction")
# columns of a row of the kernel's packed copy of the predicted state
KIN_X, KIN_Y, KIN_VX, KIN_VY, KIN_SPIN, KIN_RADIUS, KIN_MASS = range(7)
KIN_WIDTH = 8   # one 64-byte row per grain


@njit(cache=True, fastmath=FAST_MATH)
def _set_up_chunk(lo, hi, grains, pairs, kinematics, slot, build_fraction, build_height, predict_first):
    """Predictor (if asked), the packed rows, the build fractions and the CSR slots of chunk lo:hi."""
    gp, gr, radius, mass, _inertia, build_pos = grains
    _pair_j, _pair_first, partner_first, partner_pairs, _hist, _touch = pairs
    for i in range(lo, hi):
        if predict_first:
            predict(gp, i, 0)
            predict(gp, i, 1)
            predict_angle(gr, i)
        kinematics[i, KIN_X] = gp[i, 0, 0]
        kinematics[i, KIN_Y] = gp[i, 0, 1]
        kinematics[i, KIN_VX] = gp[i, 1, 0]
        kinematics[i, KIN_VY] = gp[i, 1, 1]
        kinematics[i, KIN_SPIN] = gr[i, 1]
        kinematics[i, KIN_RADIUS] = radius[i]
        kinematics[i, KIN_MASS] = mass[i]
        build_fraction[i] = build_pos[i, 1] / build_height
        for q in range(partner_first[i], partner_first[i + 1]):
            slot[partner_pairs[q]] = q


@njit(cache=True, fastmath=FAST_MATH)
def _pair_chunk(lo, hi, pairs, kinematics, slot, force_first, force_second, cell, law, partial):
    """Contact forces of the pairs whose first grain is in lo:hi, at the predicted state, y dilated on the
    fly; springs advanced once.  partial receives the contact stress sums and the number of contacts."""
    pair_j, pair_first, _partner_first, _partner_pairs, hist, touch = pairs
    width, height, shift, dilation, velocity_jump, inv_dt = cell
    dt, k, kt, alpha, f0, mu_p = law
    sxx = sxy = syx = syy = 0.0
    contacts = 0.0
    for i in range(lo, hi):
        xi = kinematics[i, KIN_X]
        yi = kinematics[i, KIN_Y]
        vxi = kinematics[i, KIN_VX]
        vyi = kinematics[i, KIN_VY]
        wi = kinematics[i, KIN_SPIN] * inv_dt
        ri = kinematics[i, KIN_RADIUS]
        mi = kinematics[i, KIN_MASS]
        fxi = fyi = tqi = 0.0
        for p in range(pair_first[i], pair_first[i + 1]):
            j = pair_j[p]
            dx, dy, img = nearest_image(xi - kinematics[j, KIN_X], (yi - kinematics[j, KIN_Y]) * dilation,
                                        width, height, shift)
            rj = kinematics[j, KIN_RADIUS]
            reach = ri + rj
            if dx * dx + dy * dy >= reach * reach and touch[p] == 0:
                continue    # still apart: its force_second slot and hist[p] already hold zeros
            dvx = (vxi - kinematics[j, KIN_VX]) * inv_dt - img * velocity_jump
            dvy = (vyi - kinematics[j, KIN_VY]) * inv_dt
            on, fx, fy, ft, li, lj, spring = pair_contact(
                dx, dy, dvx, dvy, wi, kinematics[j, KIN_SPIN] * inv_dt, ri, rj, mi, kinematics[j, KIN_MASS],
                hist[p], dt, k, kt, alpha, f0, mu_p)
            hist[p] = spring
            touch[p] = 1 if on else 0
            q = slot[p]
            force_second[q, 0] = fx
            force_second[q, 1] = fy
            force_second[q, 2] = -lj * ft
            fxi += fx
            fyi += fy
            tqi += -li * ft
            if on:
                sxx += fx * dx
                sxy += fx * dy
                syx += fy * dx
                syy += fy * dy
                contacts += 1.0
        force_first[i, 0] = fxi
        force_first[i, 1] = fyi
        force_first[i, 2] = tqi
    partial[0] = sxx
    partial[1] = sxy
    partial[2] = syx
    partial[3] = syy
    partial[4] = contacts


@njit(cache=True, fastmath=FAST_MATH)
def _grain_chunk(lo, hi, grains, pairs, kinematics, build_fraction, force_first, force_second, cell, predict_next,
                 partial):
    """Dilation, force gather, corrector, seam remap, x wrap, non-affine displacement, kinetic stress and the
    next step's predictor of grains lo:hi.  partial receives the kinetic stress sums xx, xy, yy, the seam
    momentum, the crossings and the bounding box of the non-affine displacements."""
    gp, gr, _radius, mass, inertia, build_pos = grains
    _pair_j, _pair_first, partner_first, _partner_pairs, _hist, _touch = pairs
    width, height, shift, dilation, velocity_jump, dt, gdot, build_shift = cell
    half_dt2 = 0.5 * dt * dt
    kxx = kxy = kyy = 0.0
    ux_lo = uy_lo = np.inf
    ux_hi = uy_hi = -np.inf
    momentum = 0.0
    crossed = 0.0
    for i in range(lo, hi):
        gp[i, 0, 1] *= dilation
        fx = force_first[i, 0]
        fy = force_first[i, 1]
        tq = force_first[i, 2]
        for q in range(partner_first[i], partner_first[i + 1]):
            fx -= force_second[q, 0]
            fy -= force_second[q, 1]
            tq += force_second[q, 2]
        correct(gp, i, 0, half_dt2 * fx / mass[i])
        correct(gp, i, 1, half_dt2 * fy / mass[i])
        correct_angle(gr, i, half_dt2 * tq / inertia[i])
        y, m = wrap_into(gp[i, 0, 1], height)
        if m != 0:
            gp[i, 0, 1] = y
            gp[i, 0, 0] -= m * shift
            gp[i, 1, 0] -= m * velocity_jump * dt
            momentum -= m * mass[i] * velocity_jump
            crossed += abs(m)
        x, _mx = wrap_into(gp[i, 0, 0], width)
        gp[i, 0, 0] = x
        ux, uy, _mu = nearest_image(x - build_pos[i, 0] - build_shift * (build_fraction[i] - 0.5),
                                    y - build_fraction[i] * height, width, height, shift)
        ux_lo = min(ux_lo, ux)
        ux_hi = max(ux_hi, ux)
        uy_lo = min(uy_lo, uy)
        uy_hi = max(uy_hi, uy)
        vx = gp[i, 1, 0] / dt - gdot * (y - 0.5 * height)
        vy = gp[i, 1, 1] / dt
        kxx += mass[i] * vx * vx
        kxy += mass[i] * vx * vy
        kyy += mass[i] * vy * vy
        if predict_next:
            predict(gp, i, 0)
            predict(gp, i, 1)
            predict_angle(gr, i)
            kinematics[i, KIN_X] = gp[i, 0, 0]
            kinematics[i, KIN_Y] = gp[i, 0, 1]
            kinematics[i, KIN_VX] = gp[i, 1, 0]
            kinematics[i, KIN_VY] = gp[i, 1, 1]
            kinematics[i, KIN_SPIN] = gr[i, 1]
    partial[0] = kxx
    partial[1] = kxy
    partial[2] = kyy
    partial[3] = momentum
    partial[4] = crossed
    partial[5] = ux_lo
    partial[6] = ux_hi
    partial[7] = uy_lo
    partial[8] = uy_hi


@njit(cache=True, parallel=True, fastmath=FAST_MATH)
def run_steps(nsteps, grains, pairs, schedule, box, consts, results):
    """Advance up to nsteps steps in place; stop after a step whose end fires the rebuild criterion.

    If box[11] ("predicted") is 1 on entry the Gear arrays already hold the first step's prediction; on
    return it says whether they hold the next step's (a rebuild stopped the call before its last step).

    grains = (gear_pos (N,5,2), gear_rot (N,5), radius, mass, inertia, build_position (N,2));
    pairs = (pair_j, pair_first, partner_first, partner_pairs, history, touching) of dem.state.State;
    schedule = (bounds, workers): the chunks' grain bounds (dem.chunks.chunk_bounds) and the number of
    threads that take them (numba.get_num_threads() of the caller: a count, not a result); results = (stress (2,2), which receives
    the last step's tensor, sums (SUM_FIELDS), timers (TIMER_FIELDS)).  Returns the number of steps taken.
    """
    gp, gr, radius, mass, inertia, build_pos = grains
    pair_j = pairs[0]
    stress, sums, timers = results
    dt, k, kt, alpha, f0, mu_p, gdot, inv_eta, p0, skin, r_list = consts
    law = (dt, k, kt, alpha, f0, mu_p)
    n = radius.size
    bounds, threads = schedule
    nchunk = bounds.size - 1
    workers = max(1, min(threads, nchunk))
    inv_dt = 1.0 / dt
    queue = np.zeros(1, dtype=np.int64)
    t_start = cycle_count(queue)
    chunk_contact = np.zeros((nchunk, 5))   # sxx, sxy, syx, syy, contacts
    chunk_grain = np.zeros((nchunk, 9))     # kinetic sxx, sxy, syy; seam momentum; crossings; u bounding box
    kinematics = np.empty((n, 8))
    build_fraction = np.empty(n)
    slot = np.empty(pair_j.size, dtype=np.int64)
    force_first = np.empty((n, 3))
    force_second = np.zeros((pair_j.size, 3))
    width = box[0]
    height = box[1]
    shift = box[3]
    pressure = box[4]
    build_height = box[5]
    build_shift = box[6]
    if nsteps <= 0:
        return 0
    predict_first = box[11] == 0.0
    for _worker in prange(workers):
        c = take_chunk(queue)
        while c < nchunk:
            _set_up_chunk(bounds[c], bounds[c + 1], grains, pairs, kinematics, slot, build_fraction, build_height,
                          predict_first)
            c = take_chunk(queue)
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
        queue[0] = 0
        for _worker in prange(workers):
            c = take_chunk(queue)
            while c < nchunk:
                _pair_chunk(bounds[c], bounds[c + 1], pairs, kinematics, slot, force_first, force_second, pair_cell,
                            law, chunk_contact[c])
                c = take_chunk(queue)
        t_grain = cycle_count(queue)
        # 4. dilation, gather, correct, seam remap, x wrap, non-affine displacement, kinetic stress,
        #    and the next step's predictor
        grain_cell = (width, height, shift, dilation, velocity_jump, dt, gdot, build_shift)
        queue[0] = 0
        for _worker in prange(workers):
            c = take_chunk(queue)
            while c < nchunk:
                _grain_chunk(bounds[c], bounds[c + 1], grains, pairs, kinematics, build_fraction, force_first,
                             force_second, grain_cell, predict_next, chunk_grain[c])
                c = take_chunk(queue)
        t_sum = cycle_count(queue)
        # 5. stress of the step (chunk order fixed), pressure for the next step, rebuild criterion
        area = width * height
        s = np.zeros(5)
        g = np.zeros(5)
        u_box = np.array([np.inf, -np.inf, np.inf, -np.inf])
        for c in range(nchunk):
            for q in range(5):
                s[q] += chunk_contact[c, q]
                g[q] += chunk_grain[c, q]
            u_box[0] = min(u_box[0], chunk_grain[c, 5])
            u_box[1] = max(u_box[1], chunk_grain[c, 6])
            u_box[2] = min(u_box[2], chunk_grain[c, 7])
            u_box[3] = max(u_box[3], chunk_grain[c, 8])
        stress[0, 0] = (s[0] + g[0]) / area
        stress[0, 1] = (s[1] + g[1]) / area
        stress[1, 0] = (s[2] + g[1]) / area
        stress[1, 1] = (s[3] + g[2]) / area
        pressure = stress[1, 1]
        sums[0] += stress[0, 0]
        sums[1] += stress[0, 1]
        sums[2] += stress[1, 0]
        sums[3] += stress[1, 1]
        sums[4] += height
        sums[5] += s[4]
        sums[6] += 1.0
        box[7] += gdot * dt
        box[8] += g[3]
        box[9] += g[4]
        box[2] = height_rate
        done += 1
        strain_since_build = abs(build_shift) / build_height + abs(height / build_height - 1.0)
        spread = math.sqrt((u_box[1] - u_box[0]) ** 2 + (u_box[3] - u_box[2]) ** 2)
        t_end = cycle_count(queue)
        timers[1] += t_grain - t_pair
        timers[2] += t_sum - t_grain
        timers[3] += t_end - t_sum
        t_pair = t_end
        if spread + strain_since_build * r_list >= skin:
            box[10] = 1.0
            break
    box[11] = 1.0 if done < nsteps else 0.0
    box[1] = height
    box[3] = shift
    box[4] = pressure
    box[6] = build_shift
    return done
