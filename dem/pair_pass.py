"""The pair pass of a time step: contact forces of one chunk of the pair list, in lanes the processor
computes four at a time.

For the pairs whose first grain is in the chunk, in list order:

 1. sift (scalar): the Lees-Edwards nearest image of the pair at the predicted, affinely dilated state,
    written to the next free lane of a small block (``lanes``, one row per input, structure of arrays).
    The lane is kept only if the pair touches now or touched in the last step; a pair that stays apart
    is dropped without a branch (its lane is overwritten), and it adds nothing anywhere: its
    force_second slot and its history hold zeros already.  When the block is full, or the chunk ends, the
    kept lanes receive the rest of the law's inputs (relative velocity, spins, radii, masses, spring);
 2. contact law (vector): dem.contact.contact_law on every kept lane of the block, a loop with no
    memory access but the block's rows, which LLVM's loop vectorizer turns into 4-wide SIMD code;
 3. scatter (scalar, in list order): springs and touching flags back to the pairs, the force on the
    second grain to its slot of the partner CSR (``force_second``), the force and torque on the first grain
    added to ``force_first``, and the contact stress summed.

The kept lanes are the touching pairs and those that touched before, in list order, whatever else the
list holds, so neither the blocks nor any sum depend on when the list was rebuilt; the law is the same
scalar function in every lane, so the bits do not depend on where a pair falls in a block either.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from .boundary import nearest_image
from .contact import FAMILY_HERTZ, FAMILY_INV_RUPTURE, HOOKEAN_CONSTANT, TOUCHING, contact_law

# No fastmath: with contraction into fused multiply-adds (or reciprocals for divisions) allowed, LLVM
# makes different choices for the same expression in different compilations (a function compiled afresh
# and the same function loaded from Numba's cache can give different bits), so the kernels keep IEEE
# arithmetic as written; the reciprocals worth having are written out.  numpy's error model: a division
# by zero gives inf or nan (caught by the run's blow-up checks) instead of a test and a branch before
# every division.
KERNEL = {"cache": True, "error_model": "numpy"}

# columns of a row of the kernel's packed copy of the predicted state (one 64-byte row per grain)
KIN_X, KIN_Y, KIN_VX, KIN_VY, KIN_SPIN, KIN_RADIUS, KIN_MASS = range(7)
KIN_WIDTH = 8
# rows of a block of lanes: inputs of the contact law, then its outputs
(LANE_DX, LANE_DY, LANE_DVX, LANE_DVY, LANE_WI, LANE_WJ, LANE_RI, LANE_RJ, LANE_MI, LANE_MJ, LANE_SPRING,
 LANE_FX, LANE_FY, LANE_TI, LANE_TJ, LANE_ON) = range(16)
LANE_ROWS = 16
LANES = 128     # lanes per block: the block's rows stay in the level-1 cache

# The tuples the pair pass reads, by slot (module globals: Numba folds them into constants, so a slot
# costs what a bare index costs; a plain tuple in the same order is read alike).
# The pair list of dem.state.State: pair_i, pair_j, the CSR of pairs by first grain, the partner CSR (the
# pairs where a grain is second), the tangential springs and the bonds.
PairList = namedtuple("PairList", "pair_i pair_j pair_first partner_first partner_pairs history touching")
(PAIRS_I, PAIRS_J, PAIRS_FIRST, PAIRS_PARTNER_FIRST, PAIRS_PARTNER_PAIRS, PAIRS_HISTORY,
 PAIRS_TOUCHING) = range(len(PairList._fields))
# The cell as the pair pass sees it: L_x, the new height H', the Lees-Edwards offset delta, the dilation
# H'/H, the velocity jump U = gdot H' across the seam, 1/dt.
PairCell = namedtuple("PairCell", "width height shift dilation velocity_jump inv_dt")
(PAIR_CELL_WIDTH, PAIR_CELL_HEIGHT, PAIR_CELL_SHIFT, PAIR_CELL_DILATION, PAIR_CELL_VELOCITY_JUMP,
 PAIR_CELL_INV_DT) = range(len(PairCell._fields))
# A chunk's row of contact sums: the contact stress sums xx, xy, yx, yy and the number of contacts.
CONTACT_SUM_FIELDS = ("sxx", "sxy", "syx", "syy", "contacts")
CONTACT_SXX, CONTACT_SXY, CONTACT_SYX, CONTACT_SYY, CONTACT_COUNT = range(len(CONTACT_SUM_FIELDS))


@njit(cache=True, inline="always")
def grains_of(lo, hi):
    """range(lo, hi) with an unsigned index: Numba then omits the negative-index wrap on every access
    (a test and a select each), and LLVM's vectorizer sees plain strided loops.

    Parameters
    ----------
    lo, hi : int
        The bounds, 0 <= lo <= hi.

    Returns
    -------
    range
        range(uint64(lo), uint64(hi)).
    """
    return range(np.uint64(lo), np.uint64(hi))


@njit(**KERNEL, inline="always")
def _law_on_lanes(count, lanes, law, family):
    for c in grains_of(0, count):
        pair = (lanes[LANE_DX, c], lanes[LANE_DY, c], lanes[LANE_DVX, c], lanes[LANE_DVY, c], lanes[LANE_WI, c],
                lanes[LANE_WJ, c], lanes[LANE_RI, c], lanes[LANE_RJ, c], lanes[LANE_MI, c], lanes[LANE_MJ, c],
                lanes[LANE_SPRING, c], lanes[LANE_ON, c])    # dem.contact.PairInputs: the lane rows' order
        bond, fx, fy, ft, li, lj, spring = contact_law(pair, law, family)
        lanes[LANE_FX, c] = fx
        lanes[LANE_FY, c] = fy
        lanes[LANE_TI, c] = -li * ft
        lanes[LANE_TJ, c] = -lj * ft
        lanes[LANE_SPRING, c] = spring
        lanes[LANE_ON, c] = bond


@njit(**KERNEL)
def _contact_lanes(count, lanes, law, family=HOOKEAN_CONSTANT):
    """The contact law on lanes 0:count (vectorized by LLVM: no branch survives if-conversion).

    law = dem.contact.ContactLaw (dt, k, kt, alpha, f0, mu_p); family = dem.contact.ContactFamily (hertz,
    inv_rupture).  LANE_ON holds each pair's bond of the last step on entry and its new bond on return.
    The seed's family is passed on as constants, so that its loop is compiled without the other families'
    branches (the same law, the same bits: the families' extra factors are exactly 1.0 there)."""
    if family[FAMILY_HERTZ] == 0.0 and family[FAMILY_INV_RUPTURE] == 0.0:
        _law_on_lanes(count, lanes, law, (0.0, 0.0))
    else:
        _law_on_lanes(count, lanes, law, family)


@njit(**KERNEL)
def _scatter_lanes(count, lanes, lane_pair, pairs, slot, force_first, force_second, sums):
    """Lanes 0:count back to their pairs and grains, in list order; returns the updated contact sums
    (in the order of CONTACT_SUM_FIELDS)."""
    pair_i, hist, touch = pairs[PAIRS_I], pairs[PAIRS_HISTORY], pairs[PAIRS_TOUCHING]
    sxx, sxy, syx, syy, contacts = sums
    for c in grains_of(0, count):
        p = np.uint64(lane_pair[c])
        i = np.uint64(pair_i[p])
        fx = lanes[LANE_FX, c]
        fy = lanes[LANE_FY, c]
        hist[p] = lanes[LANE_SPRING, c]
        q = slot[p]
        force_second[q, 0] = fx
        force_second[q, 1] = fy
        force_second[q, 2] = lanes[LANE_TJ, c]
        force_first[0, i] += fx
        force_first[1, i] += fy
        force_first[2, i] += lanes[LANE_TI, c]
        bond = lanes[LANE_ON, c]
        touch[p] = np.uint8(bond)
        if bond != 0.0:       # touching, or bridged across a gap (a force, but not a contact)
            dx = lanes[LANE_DX, c]
            dy = lanes[LANE_DY, c]
            sxx += fx * dx
            sxy += fx * dy
            syx += fy * dx
            syy += fy * dy
            contacts += 1.0 if bond == TOUCHING else 0.0
    return sxx, sxy, syx, syy, contacts


@njit(**KERNEL)
def _gather_lanes(count, lanes, lane_pair, pairs, kinematics, velocity_jump, inv_dt):
    """The rest of the law's inputs for the kept lanes 0:count (their image number waits in LANE_DVX)."""
    pair_i, pair_j, hist, touch = pairs[PAIRS_I], pairs[PAIRS_J], pairs[PAIRS_HISTORY], pairs[PAIRS_TOUCHING]
    for c in grains_of(0, count):
        p = np.uint64(lane_pair[c])
        i = np.uint64(pair_i[p])
        j = np.uint64(pair_j[p])
        image = lanes[LANE_DVX, c]
        lanes[LANE_DVX, c] = (kinematics[i, KIN_VX] - kinematics[j, KIN_VX]) * inv_dt - image * velocity_jump
        lanes[LANE_DVY, c] = (kinematics[i, KIN_VY] - kinematics[j, KIN_VY]) * inv_dt
        lanes[LANE_WI, c] = kinematics[i, KIN_SPIN] * inv_dt
        lanes[LANE_WJ, c] = kinematics[j, KIN_SPIN] * inv_dt
        lanes[LANE_RI, c] = kinematics[i, KIN_RADIUS]
        lanes[LANE_RJ, c] = kinematics[j, KIN_RADIUS]
        lanes[LANE_MI, c] = kinematics[i, KIN_MASS]
        lanes[LANE_MJ, c] = kinematics[j, KIN_MASS]
        lanes[LANE_SPRING, c] = hist[p]
        lanes[LANE_ON, c] = touch[p]


@njit(**KERNEL)
def pair_chunk(lo, hi, pairs, kinematics, slot, lanes, lane_pair, force_first, force_second, pair_cell, law,
               partial, family=HOOKEAN_CONSTANT):
    """Contact forces of the pairs whose first grain is in lo:hi; springs and bonds advanced once.

    Parameters
    ----------
    lo, hi : int
        The chunk's grains lo:hi.
    pairs : PairList
        The pair list; its springs (history) and bonds (touching) of the chunk's pairs are advanced.
    kinematics : numpy.ndarray
        (N, KIN_WIDTH) float64 packed predicted kinematics rows (dem.grain_pass).
    slot : numpy.ndarray
        Each pair's slot in the partner CSR.
    lanes : numpy.ndarray
        (LANE_ROWS, LANES) float64 scratch block of lanes.
    lane_pair : numpy.ndarray
        (LANES,) scratch: the pair of each lane.
    force_first : numpy.ndarray
        (3, N) float64 (f_x, f_y, torque); columns lo:hi overwritten with the forces on the first grains.
    force_second : numpy.ndarray
        (pairs, 3) float64; the force on each touching pair's second grain written to its partner-CSR slot.
    pair_cell : PairCell
        The cell as the pair pass sees it.
    law : dem.contact.ContactLaw
        The contact law's constants.
    partial : numpy.ndarray
        The chunk's row of CONTACT_SUM_FIELDS, overwritten with its contact stress sums and contacts.
    family : dem.contact.ContactFamily
        The contact family (default Hookean with constant adhesion).
    """
    pair_i, pair_j, pair_first, touch = pairs[PAIRS_I], pairs[PAIRS_J], pairs[PAIRS_FIRST], pairs[PAIRS_TOUCHING]
    width, height, shift = pair_cell[PAIR_CELL_WIDTH], pair_cell[PAIR_CELL_HEIGHT], pair_cell[PAIR_CELL_SHIFT]
    dilation, velocity_jump = pair_cell[PAIR_CELL_DILATION], pair_cell[PAIR_CELL_VELOCITY_JUMP]
    inv_dt = pair_cell[PAIR_CELL_INV_DT]
    for i in grains_of(lo, hi):
        force_first[0, i] = 0.0
        force_first[1, i] = 0.0
        force_first[2, i] = 0.0
    sums = (0.0, 0.0, 0.0, 0.0, 0.0)     # CONTACT_SUM_FIELDS
    kept = 0
    for p in grains_of(pair_first[lo], pair_first[hi]):
        i = np.uint64(pair_i[p])
        j = np.uint64(pair_j[p])
        dx, dy, img = nearest_image(kinematics[i, KIN_X] - kinematics[j, KIN_X],
                                    (kinematics[i, KIN_Y] - kinematics[j, KIN_Y]) * dilation, width, height, shift)
        reach = kinematics[i, KIN_RADIUS] + kinematics[j, KIN_RADIUS]
        lane = np.uint64(kept)
        lanes[LANE_DX, lane] = dx
        lanes[LANE_DY, lane] = dy
        lanes[LANE_DVX, lane] = img
        lane_pair[lane] = p
        kept += (dx * dx + dy * dy < reach * reach) | (touch[p] != 0)
        if kept == LANES:
            _gather_lanes(kept, lanes, lane_pair, pairs, kinematics, velocity_jump, inv_dt)
            _contact_lanes(kept, lanes, law, family)
            sums = _scatter_lanes(kept, lanes, lane_pair, pairs, slot, force_first, force_second, sums)
            kept = 0
    _gather_lanes(kept, lanes, lane_pair, pairs, kinematics, velocity_jump, inv_dt)
    _contact_lanes(kept, lanes, law, family)
    sums = _scatter_lanes(kept, lanes, lane_pair, pairs, slot, force_first, force_second, sums)
    for q in range(len(CONTACT_SUM_FIELDS)):
        partial[q] = sums[q]
