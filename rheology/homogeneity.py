"""The homogeneity metric of a plane-shear velocity profile (Macaulay & Rognon 2021, ESI eq. 1).

    Delta v^2 = 3 / (2 gdot^2 h^3) * integral_{-h}^{h} (v(y) - gdot y - <v - gdot y>)^2 dy,   h = H/2,

with y measured from the cell centre.  The mean deviation <v - gdot y> is removed: a Lees-Edwards cell
has no fixed reference velocity, so the value must not depend on where a band sits.  A linear profile
gives 0; two rigid blocks sliding past each other give 1; a shear-rate modulation of relative amplitude
eps, gdot(y) = gdot (1 + eps cos(2 pi y/H)), gives 3 eps^2/(2 pi^2).  The flow is called homogeneous
when Delta v <= 0.15 (ESI section 1).  The DEM and the continuum solver both call this function.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .domain import check_positive

HOMOGENEOUS_DELTA_V = 0.15


def delta_v2(y: ArrayLike, v: ArrayLike, shear_rate: float, height: float) -> float:
    """Delta v^2 of a velocity profile sampled on a uniform grid covering one period of the cell.

    Parameters
    ----------
    y : array (n,)
        Sample positions, uniformly spaced with spacing height/n, covering one period of length `height`
        (bin centres, or the nodes of a periodic mesh without the repeated end node).  Any origin: the
        positions are taken relative to their midpoint.
    v : array (n,)
        Mean streamwise velocity at y.
    shear_rate : float
        Imposed mean shear rate gdot (> 0).
    height : float
        Period H of the cell (> 0).

    The integral is the midpoint (periodic trapezoid) rule, exact to the order of the sampling.
    """
    check_positive("shear_rate", shear_rate)
    check_positive("height", height)
    y = np.asarray(y, dtype=float)
    v = np.asarray(v, dtype=float)
    if y.ndim != 1 or y.shape != v.shape or y.size < 2:
        raise ValueError(f"y and v must be 1-D arrays of equal length >= 2, got shapes {y.shape} and {v.shape}")
    if not (np.isfinite(y).all() and np.isfinite(v).all()):
        raise ValueError("y and v must be finite (no NaN or inf in the profile)")
    order = np.argsort(y)
    y, v = y[order], v[order]
    n = y.size
    spacing = height / n
    if not np.allclose(np.diff(y), spacing, rtol=1e-6, atol=1e-12 * height):
        raise ValueError(
            f"y must be uniformly spaced by height/n = {spacing:g} over one period; got spacings "
            f"from {np.diff(y).min():g} to {np.diff(y).max():g}"
        )
    centre = 0.5 * (y[0] + y[-1])
    deviation = v - shear_rate * (y - centre)
    deviation -= deviation.mean()
    h = 0.5 * height
    integral = np.sum(deviation**2) * spacing
    return 3.0 * integral / (2.0 * shear_rate**2 * h**3)


def delta_v(y: ArrayLike, v: ArrayLike, shear_rate: float, height: float) -> float:
    """Delta v = sqrt(Delta v^2); see :func:`delta_v2`."""
    return float(np.sqrt(delta_v2(y, v, shear_rate, height)))


def is_homogeneous(delta_v_value: float, threshold: float = HOMOGENEOUS_DELTA_V) -> bool:
    """The seed's criterion: homogeneous when Delta v <= 0.15."""
    return bool(delta_v_value <= threshold)


def delta_v2_noise(variance: ArrayLike, shear_rate: float, height: float) -> float:
    """The bias that noise of variance var_j in each of n equal bins adds to :func:`delta_v2`:

        E[Delta v^2] - Delta v^2_true = 3/(2 gdot^2 h^3) sum_j var_j (height/n),   h = height/2,

    since Delta v^2 is a quadratic form of the profile (E[x^2] = x_true^2 + var x); the removal of the mean
    deviation lowers it by a further factor (n - 1)/n, which is kept.
    """
    check_positive("shear_rate", shear_rate)
    check_positive("height", height)
    variance = np.asarray(variance, dtype=float)
    if variance.ndim != 1 or variance.size < 2 or not np.isfinite(variance).all() or (variance < 0).any():
        raise ValueError(f"variance must be a 1-D array of >= 2 finite values >= 0, got shape {variance.shape}")
    n = variance.size
    h = 0.5 * height
    return float(3.0 * np.sum(variance) * (height / n) * (n - 1) / n / (2.0 * shear_rate**2 * h**3))
