"""Velocity profile v_x(y) of a sheared cell, in bins of the reduced height s = y/H, and its homogeneity.

Sampling (docs/equations.rst, D4): at each sample every grain adds its mass m_i and x momentum m_i v_x,i to the
bin of s_i = y_i/H, with y in the Lees-Edwards frame [0, H).  Binning in s keeps the bins attached to the
cell while H fluctuates.  Over a window of samples the profile is the mass-weighted mean

    v_x(s_b) = sum_samples sum_{i in b} m_i v_x,i / sum_samples sum_{i in b} m_i,

plotted against y_b = s_b <H>.  Its standard error is that of a ratio estimator: with the residual series
r_t = p_t,b - v_x(s_b) m_t,b (p, m the momentum and mass of bin b in sample t), var v_x = var(mean r)/<m>^2,
and var(mean r) from block averaging (dem.stationarity.block_mean), which accounts for the correlation between
successive samples and stays defined when a bin is momentarily empty.

The homogeneity metric is the seed's eq. (1) computed by :func:`rheology.homogeneity.delta_v2`, the very
function the continuum solver uses.  Noise in the profile biases Delta v^2 upwards by about

    Delta v^2_noise = 3/(2 gdot^2 h^3) sum_b sigma_b^2 (H/n_bins),   h = H/2,

which is reported beside it: a Delta v^2 not well above its noise floor is not resolved.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from rheology.domain import check_positive
from rheology.homogeneity import delta_v2, is_homogeneous

from .stationarity import block_mean

BIN_WIDTH = 2.0  # default bin thickness (d), see default_bins


def default_bins(n_grains: int) -> int:
    """Number of bins of y/H giving bins about BIN_WIDTH = 2 d thick in a cell about N^(1/2) d tall
    (the seed's cell is as tall as wide); never fewer than 8.

    Parameters
    ----------
    n_grains : int
        The number of grains N, > 0.

    Returns
    -------
    int
        The number of bins.

    Raises
    ------
    ValueError
        n_grains not positive.
    """
    check_positive("n_grains", n_grains)
    return max(8, int(round(math.sqrt(n_grains) / BIN_WIDTH)))


def bin_momentum(y, vx, mass, height, n_bins):
    """One sample: (mass, x momentum) of each of `n_bins` equal bins of s = y/height in [0, 1).

    A y outside [0, height) is an error: the Lees-Edwards state keeps every grain inside the cell.

    Parameters
    ----------
    y : array_like
        (N,) grain heights, in [0, height), in d.
    vx : array_like
        (N,) grain x velocities.
    mass : array_like
        (N,) grain masses.
    height : float
        The cell height H, > 0.
    n_bins : int
        The number of bins.

    Returns
    -------
    bin_mass : numpy.ndarray
        (n_bins,) mass in each bin.
    bin_momentum_x : numpy.ndarray
        (n_bins,) x momentum in each bin.

    Raises
    ------
    ValueError
        A height that is not positive, or a y outside [0, height).
    """
    check_positive("height", height)
    y = np.asarray(y, dtype=float)
    if y.size and (y.min() < 0.0 or y.max() >= height):
        raise ValueError(f"y must lie in [0, height = {height:g}); got [{y.min():g}, {y.max():g}]")
    index = np.minimum((y / height * n_bins).astype(np.int64), n_bins - 1)
    mass = np.asarray(mass, dtype=float)
    bin_mass = np.bincount(index, weights=mass, minlength=n_bins)
    bin_momentum_x = np.bincount(index, weights=mass * np.asarray(vx, dtype=float), minlength=n_bins)
    return bin_mass, bin_momentum_x


@dataclass(frozen=True)
class Homogeneity:
    """Delta v^2 of a profile (seed eq. 1), its noise floor, and the seed's homogeneous flag.

    Attributes
    ----------
    delta_v2 : float
        Delta v^2 (dimensionless).
    delta_v : float
        Its square root.
    delta_v2_noise : float
        The part of delta_v2 that the profile's error bars alone would produce.
    homogeneous : bool
        delta_v <= 0.15 (rheology.homogeneity.HOMOGENEOUS_DELTA_V).
    """

    delta_v2: float  # Delta v^2 (dimensionless)
    delta_v: float  # its square root
    delta_v2_noise: float  # the part of delta_v2 that the profile's error bars alone would produce
    homogeneous: bool  # delta_v <= 0.15 (rheology.homogeneity.HOMOGENEOUS_DELTA_V)


def window_profile(bin_mass: np.ndarray, bin_momentum_x: np.ndarray, heights: np.ndarray,
                   shear_rate: float) -> tuple[pd.DataFrame, "Homogeneity"]:
    """Velocity profile over a window of samples, with errors, and its homogeneity.

    Parameters
    ----------
    bin_mass, bin_momentum_x : arrays (n_samples, n_bins)
        Per-sample mass and x momentum of each bin, as :func:`bin_momentum` returns them.
    heights : array (n_samples,)
        Cell height H of each sample.
    shear_rate : float
        Imposed mean shear rate gdot.

    Returns
    -------
    profile : pandas.DataFrame
        One row per bin: s (bin centre, y/H), y (s <H>), vx, vx_err (standard error), deviation
        (vx - gdot (y - <H>/2), the departure from the affine profile, up to a constant), mass (mean mass per
        sample in the bin).
    homogeneity : Homogeneity
        Delta v^2 of the profile, its noise floor and the homogeneous flag.

    Raises
    ------
    ValueError
        A shear rate that is not positive, arrays of mismatched shapes, fewer than 4 samples, or a bin that
        received no grain over the window.
    """
    check_positive("shear_rate", shear_rate)
    bin_mass = np.asarray(bin_mass, dtype=float)
    bin_momentum_x = np.asarray(bin_momentum_x, dtype=float)
    heights = np.asarray(heights, dtype=float)
    if bin_mass.ndim != 2 or bin_mass.shape != bin_momentum_x.shape or heights.shape != bin_mass.shape[:1]:
        raise ValueError(f"bin_mass {bin_mass.shape}, bin_momentum_x {bin_momentum_x.shape} and heights "
                         f"{heights.shape} must be (n_samples, n_bins), (n_samples, n_bins), (n_samples,)")
    n_samples, n_bins = bin_mass.shape
    if n_samples < 4:
        raise ValueError(f"the window holds {n_samples} samples; at least 4 are needed for a profile")
    total_mass = bin_mass.sum(axis=0)
    empty = np.flatnonzero(total_mass <= 0.0)
    if empty.size:
        raise ValueError(f"bins {empty.tolist()} of {n_bins} received no grain over the window; "
                         f"use fewer bins")
    vx = bin_momentum_x.sum(axis=0) / total_mass
    mean_mass = total_mass / n_samples
    residual = bin_momentum_x - vx * bin_mass
    vx_err = np.array([block_mean(residual[:, b]).error for b in range(n_bins)]) / mean_mass
    height = float(heights.mean())
    s = (np.arange(n_bins) + 0.5) / n_bins
    y = s * height
    frame = pd.DataFrame({"s": s, "y": y, "vx": vx, "vx_err": vx_err,
                          "deviation": vx - shear_rate * (y - 0.5 * height), "mass": mean_mass})
    dv2 = float(delta_v2(y, vx, shear_rate, height))
    h = 0.5 * height
    noise = float(3.0 * np.sum(vx_err**2) * (height / n_bins) / (2.0 * shear_rate**2 * h**3))
    dv = math.sqrt(dv2)
    return frame, Homogeneity(dv2, dv, noise, is_homogeneous(dv))
