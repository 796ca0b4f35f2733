"""A steady or instantaneous shear profile of the Lees-Edwards cell and its band statistics.

Delta v^2 is computed by `rheology.homogeneity.delta_v2`, the same function the DEM uses (seed ESI eq. 1,
mean velocity removed, period L = H).  Bands are the intervals of the period where the shear rate is above
half-way between its minimum and maximum (full width at half maximum, crossings linearly interpolated);
they are counted only when the profile is not homogeneous by the seed's criterion (Delta v > 0.15).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rheology.homogeneity import delta_v2, is_homogeneous


@dataclass(frozen=True)
class ShearProfile:
    """Fields at the nodes of one period and the scalars derived from them (reduced units d = rho = P = 1).

    y : node positions over one period [-L/2, L/2) shifted to ascending order (L = H, the cell height)
    v : streamwise velocity, v = I_mean y + w, zero mean momentum
    I : local inertial number (= local shear rate)
    fluidity : g = I / mu (docs/equations.rst, C1), >= 0
    mu : the stress ratio tau/P selected by the solver (uniform at steady state; its mean in a transient)
    I_mean : imposed mean shear rate;  period : L;  l : regularisation length
    delta_v2, delta_v : the homogeneity metric;  banded : Delta v > 0.15
    band_count, band_width : number of bands and their mean width at half maximum (0 if not banded)
    """

    y: np.ndarray
    v: np.ndarray
    I: np.ndarray
    fluidity: np.ndarray
    mu: float
    I_mean: float
    period: float
    l: float
    delta_v2: float
    delta_v: float
    banded: bool
    band_count: int
    band_width: float

    def to_dict(self) -> dict:
        """Plain data (lists and floats) for JSON output."""
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}


def bands_at_half_maximum(y: np.ndarray, I: np.ndarray, period: float) -> tuple[int, float]:
    """(count, mean width) of the periodic intervals where I > (min I + max I)/2."""
    level = 0.5 * (I.min() + I.max())
    above = I > level
    if above.all() or not above.any():
        return 0, 0.0
    h = period / I.size
    # upward crossings j-1 -> j and downward crossings, located by linear interpolation
    prev = np.roll(I, 1)
    up = np.flatnonzero(above & ~np.roll(above, 1))
    down = np.flatnonzero(~above & np.roll(above, 1))
    y_up = y[up] - h + h * (level - prev[up]) / (I[up] - prev[up])
    y_down = y[down] - h + h * (level - prev[down]) / (I[down] - prev[down])
    widths = (np.sort(y_down)[:, None] - np.sort(y_up)[None, :]) % period
    width = widths.min(axis=0)  # each band from its upward crossing to the next downward one
    return int(up.size), float(width.mean())


def shear_profile(y: np.ndarray, v: np.ndarray, I: np.ndarray, mu: float, I_mean: float, period: float,
                  l: float) -> ShearProfile:
    """Build a ShearProfile; Delta v^2 from `rheology.homogeneity.delta_v2`."""
    I = np.asarray(I, dtype=float)
    if not (np.isfinite(I).all() and np.isfinite(v).all()):
        raise ValueError("the solver produced a non-finite profile (NaN or inf in I or v)")
    dv2 = float(delta_v2(y, v, I_mean, period))
    dv = float(np.sqrt(dv2))
    banded = not is_homogeneous(dv)
    count, width = bands_at_half_maximum(np.asarray(y), I, period) if banded else (0, 0.0)
    fluidity = np.maximum(I, 0.0) / mu
    return ShearProfile(np.asarray(y, dtype=float), np.asarray(v, dtype=float), I, fluidity, float(mu),
                        float(I_mean), float(period), float(l), dv2, dv, banded, count, width)
