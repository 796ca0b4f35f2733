"""The time-step kernel: cell height, forces, correct, seam remap, predict, repeated until a rebuild is due.

One step costs two parallel regions: the pair pass (forces) and the grain pass (dilation, corrector,
remap, and the *next* step's predictor, fused).  Only the first step of a call runs a separate predictor
pass; the last step of a call does not predict, so between calls the state holds corrected values.

Threads: every parallel loop runs over NCHUNK fixed chunks of grains (a pair belongs to the chunk of its
first grain), and each chunk writes only its own rows of the partial-sum arrays, which are then added in
chunk order.  The arithmetic is therefore the same on any number of threads, so 1 and 2 threads agree bit
for bit (dem.md section 2.2).  Pairs not touching add nothing to any sum, so the trajectory does not depend
on which extra pairs the list holds, i.e. not on when it was rebuilt.  Forces are written per pair and
gathered per grain through the pair list's CSR (pair_first for the pairs where the grain is first,
partner_first/partner_pairs where it is second): no scatter, no race.

Arrays of the box (in/out, float64): see BOX_FIELDS.  Scalars reach the kernel as one tuple, ``consts``:
(dt, k, kt, alpha, f0, mu_p, shear_rate, inverse_eta_b, P0, skin, r_list).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .boundary import minimum_image, wrap_into
from .contact import pair_contact
from .gear import correct, correct_angle, predict, predict_angle

NCHUNK = 4
# fastmath without nnan/ninf (the kernel compares with inf): same code on any thread count, so still
# bit-identical between 1 and 2 threads
FAST_MATH = {"nsz", "arcp", "contract"}
BOX_FIELDS = ("width", "height", "height_rate", "shift", "pressure", "build_height", "build_shift", "strain",
              "seam_momentum", "crossings", "needs_rebuild", "predicted")
# accumulated over the steps of a call: stress xx, xy, yx, yy (compression positive), height, contacts, steps
SUM_FIELDS = ("sxx", "sxy", "syx", "syy", "height", "contacts", "steps")


@njit(cache=True, parallel=True, fastmath=FAST_MATH)
def run_steps(nsteps, grains, pairs, box, consts, stress, sums):
    """Advance up to nsteps steps in place; stop after a step whose end fires the rebuild criterion.

    If box[11] ("predicted") is 1 on entry the Gear arrays already hold the first step's prediction; on
    return it says whether they hold the next step's (a rebuild stopped the call before its last step).

    grains = (gear_pos (N,5,2), gear_rot (N,5), radius, mass, inertia, build_position (N,2));
    pairs = (pair_i, pair_j, pair_first, partner_first, partner_pairs, history, touching, out (P,4));
    out holds each pair's (f_x, f_y, tau_i, tau_j) and must start at zero for pairs not touching.
    stress (2,2) receives the last step's tensor.  Returns the number of steps taken.
    """
    gp, gr, radius, mass, inertia, build_pos = grains
    pair_i, pair_j, pair_first, partner_first, partner_pairs, hist, touch, out = pairs
    dt, k, kt, alpha, f0, mu_p, gdot, inv_eta, p0, skin, r_list = consts
    n = radius.size
    half_dt2 = 0.5 * dt * dt
    inv_dt = 1.0 / dt
    chunk_contact = np.zeros((NCHUNK, 5))   # sxx, sxy, syx, syy, contacts
    chunk_grain = np.zeros((NCHUNK, 9))     # kinetic sxx, sxy, syy; seam momentum; crossings; u bounding box
    width = box[0]
    height = box[1]
    shift = box[3]
    pressure = box[4]
    build_height = box[5]
    build_shift = box[6]
    if nsteps <= 0:
        return 0
    if box[11] == 0.0:
        for c in prange(NCHUNK):
            for i in range(n * c // NCHUNK, n * (c + 1) // NCHUNK):
                predict(gp, i, 0)
                predict(gp, i, 1)
                predict_angle(gr, i)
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
        for c in prange(NCHUNK):
            sxx = sxy = syx = syy = 0.0
            contacts = 0.0
            for p in range(pair_first[n * c // NCHUNK], pair_first[n * (c + 1) // NCHUNK]):
                i = pair_i[p]
                j = pair_j[p]
                dx, dy, img = minimum_image(gp[i, 0, 0] - gp[j, 0, 0], (gp[i, 0, 1] - gp[j, 0, 1]) * dilation,
                                            width, height, shift)
                reach = radius[i] + radius[j]
                if dx * dx + dy * dy >= reach * reach and touch[p] == 0:
                    continue    # still apart: out[p] and hist[p] already hold zeros
                dvx = (gp[i, 1, 0] - gp[j, 1, 0]) * inv_dt - img * velocity_jump
                dvy = (gp[i, 1, 1] - gp[j, 1, 1]) * inv_dt
                on, fx, fy, ft, li, lj, spring = pair_contact(
                    dx, dy, dvx, dvy, gr[i, 1] * inv_dt, gr[j, 1] * inv_dt, radius[i], radius[j], mass[i],
                    mass[j], hist[p], dt, k, kt, alpha, f0, mu_p)
                hist[p] = spring
                touch[p] = 1 if on else 0
                out[p, 0] = fx
                out[p, 1] = fy
                out[p, 2] = -li * ft
                out[p, 3] = -lj * ft
                if on:
                    sxx += fx * dx
                    sxy += fx * dy
                    syx += fy * dx
                    syy += fy * dy
                    contacts += 1.0
            chunk_contact[c, 0] = sxx
            chunk_contact[c, 1] = sxy
            chunk_contact[c, 2] = syx
            chunk_contact[c, 3] = syy
            chunk_contact[c, 4] = contacts
        # 4. dilation, gather, correct, seam remap, x wrap, non-affine displacement, kinetic stress,
        #    and the next step's predictor
        for c in prange(NCHUNK):
            kxx = kxy = kyy = 0.0
            ux_lo = uy_lo = np.inf
            ux_hi = uy_hi = -np.inf
            momentum = 0.0
            crossed = 0.0
            for i in range(n * c // NCHUNK, n * (c + 1) // NCHUNK):
                gp[i, 0, 1] *= dilation
                fx = fy = tq = 0.0
                for p in range(pair_first[i], pair_first[i + 1]):
                    fx += out[p, 0]
                    fy += out[p, 1]
                    tq += out[p, 2]
                for q in range(partner_first[i], partner_first[i + 1]):
                    p = partner_pairs[q]
                    fx -= out[p, 0]
                    fy -= out[p, 1]
                    tq += out[p, 3]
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
                ux, uy, _mu = minimum_image(
                    x - build_pos[i, 0] - build_shift * (build_pos[i, 1] / build_height - 0.5),
                    y - build_pos[i, 1] * height / build_height, width, height, shift)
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
            chunk_grain[c, 0] = kxx
            chunk_grain[c, 1] = kxy
            chunk_grain[c, 2] = kyy
            chunk_grain[c, 3] = momentum
            chunk_grain[c, 4] = crossed
            chunk_grain[c, 5] = ux_lo
            chunk_grain[c, 6] = ux_hi
            chunk_grain[c, 7] = uy_lo
            chunk_grain[c, 8] = uy_hi
        # 5. stress of the step (chunk order fixed), pressure for the next step, rebuild criterion
        area = width * height
        s = np.zeros(5)
        g = np.zeros(5)
        u_box = np.array([np.inf, -np.inf, np.inf, -np.inf])
        for c in range(NCHUNK):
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
        if spread + strain_since_build * r_list >= skin:
            box[10] = 1.0
            break
    box[11] = 1.0 if done < nsteps else 0.0
    box[1] = height
    box[3] = shift
    box[4] = pressure
    box[6] = build_shift
    return done
