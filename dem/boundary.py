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
    Returns (dx, dy, n); the image's x velocity is v_j + n U, so dv_x -= n U.
    """
    n = math.floor(dy / height + 0.5)
    dy -= n * height
    dx -= n * shift
    dx -= math.floor(dx / width + 0.5) * width
    return dx, dy, n


@njit(cache=True, inline="always")
def wrap_into(value, period):
    """(value - m period, m) with the result in [0, period), robust to the rounding of value + period."""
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
