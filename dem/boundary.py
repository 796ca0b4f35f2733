"""Lees-Edwards geometry of the cell: periodic in x (width L), sheared-periodic in y (height H, offset delta).

The image of grain j across the top is at (x_j + delta, y_j + H) and moves faster by U = gdot H in x
(docs/equations.rst, D1; Allen & Tildesley, md_lj_llle_module.py).  The box is data passed on every
call; no kernel branches on the kind of box (shear_rate = 0 is the plain periodic box).
"""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline="always")
def minimum_image(dx, dy, width, height, shift):
    """Lees-Edwards minimum image of a separation (dx, dy) = r_i - r_j.

    n = rint(dy/H); dy -= n H; dx -= n delta; dx -= rint(dx/L) L   (y first, then the x wrap).
    The image's x velocity is v_j + n U, so dv_x -= n U.

    Parameters
    ----------
    dx, dy : float
        The separation r_i - r_j, in d.
    width, height : float
        The cell's width L and height H, in d.
    shift : float
        The Lees-Edwards offset delta of the image above the top, in d.

    Returns
    -------
    dx, dy : float
        The separation to the nearest image of j, in d.
    n : int
        The number of cell heights crossed (the image is j's + n H in y).
    """
    n = math.floor(dy / height + 0.5)
    dy -= n * height
    dx -= n * shift
    dx -= math.floor(dx / width + 0.5) * width
    return dx, dy, n


@njit(cache=True, inline="always")
def nearest_image(dx, dy, width, height, shift):
    """minimum_image without its two divisions where no wrap is needed, i.e. for all pairs but the seam's.

    A wrap in y (x) is looked for only when abs(dy) > H/2 (abs(dx) > L/2), and then with minimum_image's own
    arithmetic, so the result is minimum_image's bit for bit except at abs(dy) = H/2 or abs(dx) = L/2, where the
    two images are equally near (and, the cell being >= 3 r_list wide, out of contact either way).

    Parameters
    ----------
    dx, dy : float
        The separation r_i - r_j, in d.
    width, height : float
        The cell's width L and height H, in d.
    shift : float
        The Lees-Edwards offset delta, in d.

    Returns
    -------
    dx, dy : float
        The separation to the nearest image of j, in d.
    n : int
        The number of cell heights crossed, as in minimum_image.
    """
    n = 0
    if abs(dy) > 0.5 * height:
        n = math.floor(dy / height + 0.5)
        dy -= n * height
        dx -= n * shift
    if abs(dx) > 0.5 * width:
        dx -= math.floor(dx / width + 0.5) * width
    return dx, dy, n


@njit(cache=True, inline="always")
def wrap_into(value, period):
    """(value - m period, m) with the result in [0, period), robust to the rounding of value + period.

    Parameters
    ----------
    value : float
        A coordinate, in d.
    period : float
        The period (L or H), in d; positive.

    Returns
    -------
    value : float
        The coordinate wrapped into [0, period).
    m : int
        The number of periods subtracted.
    """
    if 0.0 <= value < period:   # the grain did not leave: the arithmetic below would return (value, 0)
        return value, 0
    m = math.floor(value / period)
    value -= m * period
    if value >= period:
        value -= period
        m += 1
    elif value < 0.0:
        value += period
        m -= 1
        if value >= period:  # -tiny + period rounded up to period
            value = 0.0
    return value, m
