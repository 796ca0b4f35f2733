"""Verlet pair list across the Lees-Edwards seam, built from cell lists, with contact history carried over.

A pair (i < j) is listed when its gap r - (d_i + d_j)/2 is below the skin.  The cells have sides
>= r_list = d_max + skin; grain i searches the rows above and below its own, and for a row reached across
the top (bottom) the x range is taken from coordinates shifted by -delta (+delta):
x_j in [x_i - m delta - r_list, x_i - m delta + r_list] (docs/equations.rst, D5).  With at least 3 cells
per direction no cell is visited twice, so no pair is listed twice.  The list is sorted by key i N + j; the
tangential history moves to the new list by a merge on keys, and every touching pair missing from the new
list is counted as a lost contact (it must stay 0: a lost contact means the skin or the seam is wrong).

The search runs once over copies of the positions and radii in cell order (the counting sort's), so the
<= 3 cells a grain searches in a row are one or two contiguous runs of memory; each grain's partners go to
a row of PARTNER_CAPACITY slots, and the search is made again with wider rows in the rare case a grain has
more.  Distances use dem.boundary.nearest_image, which skips its divisions away from the seam.

Rebuild criterion (docs/equations.rst, D5): a pair absent from the list had
gap > skin at the build.  Since then each grain moved by the affine map of the cell (x shifted by
Delta delta (y/H_b - 1/2), y scaled by H/H_b) plus a non-affine part u_i (Lees-Edwards minimum image).
A pair distance r changes by at most |u_i - u_j| + (|gamma| + |eps|) r, with gamma = Delta delta/H_b the
strain and eps = H/H_b - 1 the dilation since the build; |u_i - u_j| is bounded by the diagonal s of the
bounding box of all u (blind to a uniform drift of the cell).  The gap grows faster with r than that bound,
so the closest call is r = r_list = d_max + skin, hence: rebuild when s + (|gamma| + |eps|) r_list >= skin.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .boundary import nearest_image

# partners j > i a grain can have before the list is made again with room for all: the disks of the
# default polydispersity have at most 8 within the skin
PARTNER_CAPACITY = 12


@njit(cache=True)
def _cell_order(pos, width, height, ncx, ncy):
    """Counting sort of the grains into ncx x ncy cells: (cell_start (ncx ncy + 1), order (N))."""
    n = pos.shape[0]
    cell = np.empty(n, dtype=np.int64)
    count = np.zeros(ncx * ncy + 1, dtype=np.int64)
    for i in range(n):
        cx = min(int(pos[i, 0] / width * ncx), ncx - 1)
        cy = min(int(pos[i, 1] / height * ncy), ncy - 1)
        cell[i] = cy * ncx + cx
        count[cell[i] + 1] += 1
    for c in range(ncx * ncy):
        count[c + 1] += count[c]
    fill = count[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return count, order


@njit(cache=True, inline="always", error_model="numpy")
def _scan(first, last, i, xi, yi, ri, xs, ys, rs, ids, box, skin, partners, found):
    """Add the grains first:last (cell order) within the skin of grain i and numbered above it to i's row
    of partners (kept sorted by j; only the first partners.shape[1] are stored); returns the new count."""
    width, height, shift = box
    for q in range(first, last):
        j = ids[q]
        dx, dy, _m = nearest_image(xi - xs[q], yi - ys[q], width, height, shift)
        reach = ri + rs[q] + skin
        if (dx * dx + dy * dy < reach * reach) & (j > i):    # one branch, seldom taken
            if found < partners.shape[1]:
                at = found
                while at > 0 and partners[i, at - 1] > j:
                    partners[i, at] = partners[i, at - 1]
                    at -= 1
                partners[i, at] = j
            found += 1
    return found


@njit(cache=True, parallel=True, error_model="numpy")
def _list_pairs(xs, ys, rs, ids, box, skin, r_list, ncx, ncy, cell_start, partners, count):
    """The partners j > i of every grain i, at most partners.shape[1] of them, sorted, in partners[i];
    count[i] receives their number (all of them, also those that did not fit).

    xs, ys, rs, ids: positions, radii and grain numbers in cell order (the counting sort's), so that the
    grains of a cell, and of the cells next to it in its row, lie together in memory: the <= 3 cells a
    grain searches in a row are one or two contiguous runs.
    """
    n = xs.size
    width, height, shift = box
    wx = width / ncx
    for k in prange(n):
        i = ids[k]
        xi, yi, ri = xs[k], ys[k], rs[k]
        cy = min(int(yi / height * ncy), ncy - 1)
        found = 0
        for drow in range(-1, 2):
            row = cy + drow
            image = 0
            if row < 0:
                row += ncy
                image = -1
            elif row >= ncy:
                row -= ncy
                image = 1
            xc = xi - image * shift
            lo = int(math.floor((xc - r_list) / wx))
            hi = int(math.floor((xc + r_list) / wx))    # hi - lo <= 2 < ncx: no cell twice
            turns = lo // ncx                           # cells lo.. hi of the periodic row, lo in [0, ncx)
            lo -= turns * ncx
            hi -= turns * ncx
            base = row * ncx
            found = _scan(cell_start[base + lo], cell_start[base + min(hi, ncx - 1) + 1], i, xi, yi, ri, xs, ys, rs,
                          ids, box, skin, partners, found)
            if hi >= ncx:   # the run wraps around the periodic x boundary
                found = _scan(cell_start[base], cell_start[base + hi - ncx + 1], i, xi, yi, ri, xs, ys, rs, ids,
                              box, skin, partners, found)
        count[i] = found


@njit(cache=True)
def _compact(partners, count, first):
    """The rows of partners as one list: (pair_i, pair_j) sorted by i, then j; first = CSR offsets."""
    n = count.size
    pair_i = np.empty(first[n], dtype=np.int32)
    pair_j = np.empty(first[n], dtype=np.int32)
    for i in range(n):
        for m in range(count[i]):
            pair_i[first[i] + m] = i
            pair_j[first[i] + m] = partners[i, m]
    return pair_i, pair_j


@njit(cache=True)
def _carry_history(old_i, old_j, old_hist, old_touch, new_i, new_j, n):
    """Merge on keys i N + j: (history, touching, lost) for the new list."""
    hist = np.zeros(new_i.size)
    touch = np.zeros(new_i.size, dtype=np.uint8)
    lost = 0
    q = 0
    for p in range(old_i.size):
        key = old_i[p] * np.int64(n) + old_j[p]
        while q < new_i.size and new_i[q] * np.int64(n) + new_j[q] < key:
            q += 1
        if q < new_i.size and new_i[q] * np.int64(n) + new_j[q] == key:
            hist[q] = old_hist[p]
            touch[q] = old_touch[p]
        elif old_touch[p]:
            lost += 1
    return hist, touch, lost


@njit(cache=True)
def _partners(pair_j, n):
    """CSR of the pairs by their second grain: (partner_first (N+1), partner_pairs (P))."""
    first = np.zeros(n + 1, dtype=np.int64)
    for p in range(pair_j.size):
        first[pair_j[p] + 1] += 1
    for i in range(n):
        first[i + 1] += first[i]
    fill = first[:-1].copy()
    pairs = np.empty(pair_j.size, dtype=np.int64)
    for p in range(pair_j.size):
        pairs[fill[pair_j[p]]] = p
        fill[pair_j[p]] += 1
    return first, pairs


def grid_shape(width, height, r_list):
    """Cells per direction, each side >= r_list; at least 3 each or the stencil would repeat a cell.

    Parameters
    ----------
    width, height : float
        The cell's width L and height H, in d.
    r_list : float
        The pair-list range (largest diameter plus the skin), in d.

    Returns
    -------
    ncx, ncy : int
        The number of grid cells in x and in y, each >= 3.

    Raises
    ------
    ValueError
        A width or height below 3 r_list.
    """
    ncx, ncy = int(width // r_list), int(height // r_list)
    if ncx < 3 or ncy < 3:
        raise ValueError(
            f"cell {width:g} x {height:g} is out of range for the pair list; allowed: width and height "
            f">= 3 r_list = {3 * r_list:g} (use more grains or a smaller skin)"
        )
    return ncx, ncy


def binning_positions(state):
    """(N, 2) grain positions mapped into [0, L) x [0, H) by the Lees-Edwards wrap (y -= n H, x -= n delta).

    The state itself may hold positions a predictor step outside the cell (a rebuild in the middle of a
    call); the copy is only for the cells, distances use the minimum image either way.

    Parameters
    ----------
    state : State
        The state (positions, cell size and Lees-Edwards offset read).

    Returns
    -------
    numpy.ndarray
        (N, 2) float64 positions in [0, L) x [0, H).
    """
    x, y = state.gear_pos[:, 0, 0], state.gear_pos[:, 0, 1]
    turns = np.floor(y / state.height)
    y = y - turns * state.height
    x = np.mod(x - turns * state.shift, state.width)
    below_h, below_l = np.nextafter(state.height, 0.0), np.nextafter(state.width, 0.0)
    return np.column_stack((np.clip(x, 0.0, below_l), np.clip(y, 0.0, below_h)))


def build_pair_list(state, params):
    """Rebuild the pair list of ``state`` in place, carrying the contact history over by pair key.

    Parameters
    ----------
    state : State
        The state; its pair list, partner CSR, build positions and counters are replaced.
    params : ShearParams
        The engine parameters (the skin read).

    Returns
    -------
    int
        The contacts lost: touching or bridged pairs missing from the new list (must be 0).

    Raises
    ------
    ValueError
        Non-finite positions or velocities (the run blew up), or a cell too small for the grid.
    """
    n = state.n_grains
    if not np.isfinite(state.gear_pos[:, :2, :]).all():
        raise ValueError(f"non-finite grain positions or velocities at step {state.step}: the run blew up "
                         "(time step too large for the overlaps, or a bad initial state)")
    radius = 0.5 * state.diameter
    r_list = 2.0 * radius.max() + params.skin
    ncx, ncy = grid_shape(state.width, state.height, r_list)
    box = (state.width, state.height, state.shift)
    pos = binning_positions(state)
    cell_start, order = _cell_order(pos, state.width, state.height, ncx, ncy)
    xs, ys, rs = pos[order, 0], pos[order, 1], radius[order]
    count = np.empty(n, dtype=np.int64)
    partners = np.empty((n, PARTNER_CAPACITY), dtype=np.int32)
    _list_pairs(xs, ys, rs, order, box, params.skin, r_list, ncx, ncy, cell_start, partners, count)
    if n and count.max() > PARTNER_CAPACITY:     # a crowded grain (tiny grains among large ones): again
        partners = np.empty((n, int(count.max())), dtype=np.int32)
        _list_pairs(xs, ys, rs, order, box, params.skin, r_list, ncx, ncy, cell_start, partners, count)
    offset = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(count, out=offset[1:])
    new_i, new_j = _compact(partners, count, offset)
    hist, touch, lost = _carry_history(state.pair_i, state.pair_j, state.pair_history, state.pair_touching,
                                       new_i, new_j, n)
    state.pair_i, state.pair_j = new_i, new_j
    state.pair_history, state.pair_touching = hist, touch
    state.pair_first = offset
    state.partner_first, state.partner_pairs = _partners(new_j, n)
    state.build_position = state.gear_pos[:, 0, :].copy()
    state.build_height = state.height
    state.build_shift = 0.0
    state.needs_rebuild = False
    state.rebuilds += 1
    state.lost_contacts += int(lost)
    return int(lost)
