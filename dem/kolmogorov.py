"""The Kolmogorov flow: profiles in bins of a cell driven by the body force f_x(y) = F sin(2 pi y/H).

Momentum balance (docs/equations.rst D11).  Per unit mass every grain feels f_x = F sin(2 pi y/H), y in the
cell's own (Lees-Edwards) frame and H the current height.  In the steady state the x momentum of a slab
balances, with the stress sigma compression positive and tau = -sigma_xy,

    d tau/dy = -rho_b(y) F sin(2 pi y/H),   so   tau(y) = tau_m + tau_0 cos(2 pi y/H),
    tau_0 = rho_b F H/(2 pi)   for a uniform bulk density rho_b = phi rho,

tau_m the mean shear stress (0 in the pure Kolmogorov flow, gdot = 0).  One run therefore spans
mu = tau/P from tau_m/P to its peak.

Sampling (:func:`sample_bins`): at each sample, in n equal bins of s = y/H, the mass, x momentum, grain area
(point assignment of each centre), the body force sum_i m_i F sin(2 pi s_i), the sums of m v_y, m v_x v_y,
m v_y^2 (kinetic stress), and the contact stress of the Irving-Kirkwood bin average: each touching pair
adds f (x) l (f the force on i, l = r_i - r_j its Lees-Edwards branch vector) to the bins its branch
crosses, in proportion to the length of the branch inside each, divided by the bin area L_x H/n.  The
binned stresses add up to the cell's Love-Weber contact stress, and the bin average of the balance above
holds for them exactly in the time average (the momentum carried across a bin's faces by the grains is
the kinetic term).  The balance's prediction (:func:`balance_profile`) integrates the measured body force
of the bins, mode by mode, less the slab's mean acceleration over the window (0 in a steady state).

Profiles (:func:`forced_profile`): over a window of groups of samples, v_x = sum m v_x/sum m; the kinetic
stress about the bin's mean velocity, sigma^k_xy = <sum m v_x v_y>/A_b - v_x <sum m v_y>/A_b; tau =
-(sigma_xy + sigma_yx)/2, P = sigma_yy; phi; the shear rate dv_x/dy (centred differences, periodic);
I = abs(gdot) d (rho/P)^(1/2) (rheology.numbers.inertial_number) and mu = tau/P per bin; the errors are block
errors over the groups (dem.stationarity.block_mean).  The balance's prediction tau_balance(y) is set to the
same mean as the measured tau.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numba import njit

from rheology.domain import check_positive
from rheology.numbers import inertial_number

from .observables import _pair_arguments, pair_contact
from .stationarity import block_mean

# the per-sample bin sums of a forced run beside dem.profile's mass and x momentum (the stresses per bin area)
FORCED_FIELDS = ("area", "body", "vy_sum", "vxvy_sum", "vyvy_sum", "contact_xy", "contact_yx", "contact_yy")


def kolmogorov_amplitude(F: float, bulk_density: float, height: float) -> float:
    """tau_0 = rho_b F H/(2 pi): the amplitude of tau(y) = tau_m + tau_0 cos(2 pi y/H) (docs/equations.rst D11).

    Parameters
    ----------
    F : float
        The body force amplitude per unit mass.
    bulk_density : float
        rho_b = phi rho.
    height : float
        The cell height H, in d; > 0.

    Returns
    -------
    float
        tau_0, in P0.

    Raises
    ------
    ValueError
        A height that is not positive.

    Examples
    --------
    >>> round(kolmogorov_amplitude(0.01, 0.8, 50.0), 6)
    0.063662
    """
    check_positive("height", height)
    return float(bulk_density) * float(F) * float(height) / (2.0 * math.pi)


def mode_amplitude(y, vx, mass, height) -> float:
    """A = 2 sum_i m_i v_x,i sin(2 pi y_i/H)/sum_i m_i: the amplitude of the flow's first sine mode, the
    series a forced run's steady window is tested on.

    Parameters
    ----------
    y : array_like
        (N,) grain heights in the cell, in d.
    vx : array_like
        (N,) grain x velocities, in d/t_i.
    mass : array_like
        (N,) grain masses.
    height : float
        The cell height H, in d.

    Returns
    -------
    float
        The mode amplitude A, a velocity.
    """
    y = np.asarray(y, dtype=float)
    mass = np.asarray(mass, dtype=float)
    return float(2.0 * np.sum(mass * np.asarray(vx, dtype=float) * np.sin(2.0 * np.pi * y / height)) / mass.sum())


@njit(cache=True)
def _split(s_lo, s_hi, weight, n_bins, out, row, a):
    """Add a * weight * (fraction of [s_lo, s_hi] in bin b) to out[row, b], s periodic in [0, 1).

    The bins are walked by their integer index b = floor(s n_bins), from that of s_lo to that of s_hi, each
    taking the overlap of [s_lo, s_hi] n_bins with [b, b + 1]: a loop that always ends (stepping s from edge to
    edge would not where (b + 1)/n_bins * n_bins rounds below b + 1, e.g. b = 28 of 50 bins)."""
    u_lo, u_hi = s_lo * n_bins, s_hi * n_bins
    span = u_hi - u_lo
    first, last = math.floor(u_lo), math.floor(u_hi)
    if span <= 0.0 or first == last:
        out[row, int(first) % n_bins] += a * weight
        return
    for b in range(int(first), int(last) + 1):
        overlap = min(u_hi, b + 1.0) - max(u_lo, float(b))
        if overlap > 0.0:
            out[row, b % n_bins] += a * weight * overlap / span


@njit(cache=True)
def _binned_contact_stress(gp, gr, radius, mass, pair_i, pair_j, hist, bond, box, consts, n_bins):
    height = box[1]
    out = np.zeros((3, n_bins))
    for p in range(pair_i.size):
        _i, j, dx, dy, on, fx, fy, _ft, _li, _lj, _spring = pair_contact(p, gp, gr, radius, mass, pair_i, pair_j,
                                                                         hist, bond, box, consts)
        if on == 0:
            continue
        s_j = gp[j, 0, 1] / height
        s_i = s_j + dy / height
        s_lo, s_hi = min(s_i, s_j), max(s_i, s_j)
        _split(s_lo, s_hi, 1.0, n_bins, out, 0, fx * dy)
        _split(s_lo, s_hi, 1.0, n_bins, out, 1, fy * dx)
        _split(s_lo, s_hi, 1.0, n_bins, out, 2, fy * dy)
    return out


def sample_bins(state, params, n_bins: int) -> dict:
    """One sample of a forced run: name -> (n_bins,) for each of FORCED_FIELDS (stress-like sums divided by
    the bin area L_x H/n; module docstring), from the corrected state between steps.

    Parameters
    ----------
    state : State
        The corrected state between two steps.
    params : ShearParams
        The engine parameters (dt, the body force F and the contact law's constants).
    n_bins : int
        The number n of bins of s = y/H.

    Returns
    -------
    dict
        Name of FORCED_FIELDS -> (n_bins,) float array.
    """

    height = state.height
    y = state.gear_pos[:, 0, 1]
    v = state.gear_pos[:, 1, :] / params.dt
    index = np.minimum((y / height * n_bins).astype(np.int64), n_bins - 1)
    bin_area = state.width * height / n_bins
    m = state.mass

    def per_bin(weights):
        return np.bincount(index, weights=weights, minlength=n_bins)

    out = {"area": per_bin(np.pi * state.diameter**2 / 4.0),
           "body": per_bin(m * params.body_force * np.sin(2.0 * np.pi * y / height)) / bin_area,
           "vy_sum": per_bin(m * v[:, 1]) / bin_area,
           "vxvy_sum": per_bin(m * v[:, 0] * v[:, 1]) / bin_area,
           "vyvy_sum": per_bin(m * v[:, 1] ** 2) / bin_area}
    if state.n_pairs:
        contact = _binned_contact_stress(*_pair_arguments(state, params), n_bins) / bin_area
    else:
        contact = np.zeros((3, n_bins))
    out.update(contact_xy=contact[0], contact_yx=contact[1], contact_yy=contact[2])
    return out


def balance_profile(body, height):
    """Bin averages of tau(y) - <tau> from d tau/dy = -b(y), given the bin averages of the body force density b.

    In Fourier modes k = 1 .. n/2 - 1 of the n bins, with q = 2 pi k/H, tau_k = -b_k/(i q); bin averaging
    multiplies both tau_k and b_k by the same sinc(q H/(2n)), so the bin averages obey the same relation
    exactly for a profile without modes beyond n/2 (the mean and the Nyquist mode are set to 0).

    Parameters
    ----------
    body : array_like
        (n,) bin averages of the body force density b, in P0/d.
    height : float
        The cell height H, in d.

    Returns
    -------
    numpy.ndarray
        (n,) bin averages of tau(y) - <tau>, in P0.
    """
    body = np.asarray(body, dtype=float)
    n = body.size
    modes = np.fft.rfft(body)
    q = 2.0 * np.pi * np.arange(modes.size) / height
    tau = np.zeros_like(modes)
    tau[1:] = -modes[1:] / (1j * q[1:])
    if n % 2 == 0:
        tau[-1] = 0.0
    return np.fft.irfft(tau, n)


@dataclass(frozen=True)
class ForcedSummary:
    """What a forced run's profile gives in a few numbers.

    Attributes
    ----------
    tau_0 : float
        rho_b F <H>/(2 pi) with rho_b = <phi> rho (:func:`kolmogorov_amplitude`).
    v_peak : float
        max abs(v_x - <v_x>) over the bins.
    profile_error : float
        rms of the bins' v_x errors relative to v_peak (inf when v_peak = 0).
    balance_rms : float
        rms of tau - tau_balance over the bins.
    balance_chi2 : float
        Mean of ((tau - tau_balance)/tau_err)^2 over the bins.
    mu_max : float
        max abs(mu) over the bins.
    """

    tau_0: float           # rho_b F <H>/(2 pi) with rho_b = <phi> rho
    v_peak: float          # max abs(v_x - <v_x>) over the bins
    profile_error: float   # rms of the bins' v_x errors relative to v_peak
    balance_rms: float     # rms of tau - tau_balance over the bins
    balance_chi2: float    # mean of ((tau - tau_balance)/tau_err)^2 over the bins
    mu_max: float          # max abs(mu) over the bins


def forced_profile(groups: dict, heights: np.ndarray, width: float, body_force: float,
                   times: np.ndarray | None = None) -> tuple[pd.DataFrame, ForcedSummary]:
    """Profiles of a forced run over a window of groups of samples (module docstring).

    Parameters
    ----------
    groups : dict
        name -> (n_groups, n_bins) sums over each group's samples: ``mass``, ``momentum`` (dem.profile) and
        FORCED_FIELDS, plus ``samples`` (n_groups,) the samples per group.
    heights : array (n_groups,)
        Mean H of each group.
    width : float
        L_x.
    body_force : float
        F.
    times : array (n_groups,), optional
        Mean time of each group: the balance then includes the slab's mean acceleration (the least-squares
        slope of each bin's momentum density over the window), so that it holds in a window where the
        flow still accelerates.

    Returns
    -------
    profile : pandas.DataFrame
        One row per bin with s, y, vx, vx_err, shear_rate, phi, phi_err, tau, tau_err, P, P_err, mu, mu_err,
        I, body (the bin's body-force density rho_b f_x), acceleration (d(rho v_x)/dt, 0 without `times`),
        tau_balance (d tau/dy = -(body - acceleration)) and mass (the bin's mean mass per sample).
    summary : ForcedSummary
        The profile in a few numbers.

    Raises
    ------
    ValueError
        Fewer than 4 groups, or a bin that received no grain over the window.
    """
    mass = np.asarray(groups["mass"], dtype=float)
    n_groups, n_bins = mass.shape
    if n_groups < 4:
        raise ValueError(f"the window holds {n_groups} groups of samples; at least 4 are needed for a profile")
    total = mass.sum(axis=0)
    if np.any(total <= 0):
        raise ValueError(f"bins {np.flatnonzero(total <= 0).tolist()} of {n_bins} received no grain over the "
                         f"window; use fewer bins")
    count = np.asarray(groups["samples"], dtype=float)[:, None]
    height = float(np.mean(heights))
    dy = height / n_bins
    s = (np.arange(n_bins) + 0.5) / n_bins
    y = s * height
    momentum = np.asarray(groups["momentum"], dtype=float)
    vx = momentum.sum(axis=0) / total
    mean_mass = total / count.sum()
    vx_err = np.array([block_mean((momentum - vx * mass)[:, b] / count[:, 0]).error for b in range(n_bins)]) / mean_mass

    def mean(name):
        return np.asarray(groups[name], dtype=float) / count

    kin_xy = mean("vxvy_sum") - vx * mean("vy_sum")
    sigma_xy = mean("contact_xy") + kin_xy
    sigma_yx = mean("contact_yx") + kin_xy
    tau_series = -0.5 * (sigma_xy + sigma_yx)
    P_series = mean("contact_yy") + mean("vyvy_sum")
    bin_area = width * np.asarray(heights, dtype=float)[:, None] / n_bins
    phi_series = mean("area") / bin_area

    def stats(series):
        fits = [block_mean(series[:, b]) for b in range(n_bins)]
        return np.array([f.mean for f in fits]), np.array([f.error for f in fits])

    tau, tau_err = stats(tau_series)
    P, P_err = stats(P_series)
    phi, phi_err = stats(phi_series)
    body = mean("body").mean(axis=0)
    acceleration = np.zeros(n_bins)
    if times is not None:
        density = momentum / count / bin_area
        t = np.asarray(times, dtype=float) - np.mean(times)
        acceleration = (t @ (density - density.mean(axis=0))) / (t @ t)
    balance = balance_profile(body - acceleration, height) + tau.mean()
    gdot = (np.roll(vx, -1) - np.roll(vx, 1)) / (2.0 * dy)
    mu = tau / P
    mu_err = np.abs(mu) * np.sqrt((tau_err / np.where(tau != 0, tau, np.inf)) ** 2 + (P_err / P) ** 2)
    I = np.array([float(inertial_number(abs(g), p)) if p > 0 else math.nan for g, p in zip(gdot, P)])
    frame = pd.DataFrame({"s": s, "y": y, "vx": vx, "vx_err": vx_err, "shear_rate": gdot, "phi": phi,
                          "phi_err": phi_err, "tau": tau, "tau_err": tau_err, "P": P, "P_err": P_err, "mu": mu,
                          "mu_err": mu_err, "I": I, "body": body, "acceleration": acceleration, "tau_balance": balance,
                          "mass": mean_mass})
    v_peak = float(np.max(np.abs(vx - vx.mean())))
    residual = tau - balance
    summary = ForcedSummary(
        tau_0=kolmogorov_amplitude(body_force, float(phi.mean()), height), v_peak=v_peak,
        profile_error=float(np.sqrt(np.mean(vx_err**2)) / v_peak) if v_peak > 0 else math.inf,
        balance_rms=float(np.sqrt(np.mean(residual**2))),
        balance_chi2=float(np.mean((residual / tau_err) ** 2)), mu_max=float(np.max(np.abs(mu))))
    return frame, summary
