"""Initial placement: grains without contact, at random, on a jittered triangular lattice (seeded).

Lattice spacing a >= 1.02 d_max; rows a sqrt(3)/2 apart (an even number of rows, so the lattice is
periodic across the seam at delta = 0).  Each grain takes a random site and a random displacement of
length <= 0.45 (a - d_i), so two neighbours at distance a stay apart by at least (d_i + d_j)/2:
a - 0.45 (a - d_i) - 0.45 (a - d_j) > (d_i + d_j)/2.  The solid fraction is about 0.6 for the default
polydispersity p = 0.2 (0.59 at N = 2000, 0.60 at N = 10^4: the mean grain area over the area of a
site, a^2 sqrt(3)/2) and about 0.8 for equal disks (p = 0).
"""
from __future__ import annotations

import math

import numpy as np

LATTICE_GAP = 1.02   # lattice spacing / largest diameter
JITTER = 0.45        # displacement bound / (a - d_i)


def random_diameters(rng: np.random.Generator, n: int, polydispersity: float) -> np.ndarray:
    """Diameters uniform in [1 - p, 1 + p] (mean d = 1).

    Parameters
    ----------
    rng : numpy.random.Generator
        The seeded generator.
    n : int
        The number of grains.
    polydispersity : float
        p, in [0, 1).

    Returns
    -------
    numpy.ndarray
        (n,) diameters, in d.
    """
    return rng.uniform(1.0 - polydispersity, 1.0 + polydispersity, size=n)


def lattice_placement(rng: np.random.Generator, diameter: np.ndarray, width: float) -> tuple[np.ndarray, float]:
    """Positions (N, 2) and cell height H of a random non-overlapping placement in a cell of the given width.

    Parameters
    ----------
    rng : numpy.random.Generator
        The seeded generator.
    diameter : numpy.ndarray
        (N,) grain diameters, in d.
    width : float
        The cell width L, in d; at least 3 lattice sites of 1.02 d_max.

    Returns
    -------
    position : numpy.ndarray
        (N, 2) positions, x in [0, L), in d.
    height : float
        The cell height H (an even number of lattice rows), in d.

    Raises
    ------
    ValueError
        A width below 3 lattice sites.
    """
    n = diameter.size
    a_min = LATTICE_GAP * diameter.max()
    columns = int(width // a_min)
    if columns < 3:
        raise ValueError(f"width = {width:g} is out of range; allowed: width >= {3 * a_min:g} (3 lattice sites)")
    a = width / columns
    row_gap = a * math.sqrt(3.0) / 2.0
    rows = math.ceil(n / columns)
    rows += rows % 2
    sites = np.sort(rng.permutation(rows * columns)[:n])   # grains numbered row by row: memory follows space
    row, col = np.divmod(sites, columns)
    x = (col + 0.5 * (row % 2)) * a
    y = (row + 0.5) * row_gap
    radius = JITTER * (a - diameter) * np.sqrt(rng.uniform(0.0, 1.0, size=n))
    angle = rng.uniform(0.0, 2.0 * math.pi, size=n)
    position = np.column_stack((np.mod(x + radius * np.cos(angle), width), y + radius * np.sin(angle)))
    return position, rows * row_gap
