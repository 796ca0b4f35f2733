"""Stress selection and band fraction of a steady banded state (docs/equations.rst, C2).

With a uniform stress mu the steady fluidity model reduces to l^2 I'' = (mu_loc(I) - mu) I, a particle in
the potential V(I) = int_0^I (mu_loc(s) - mu) s ds.  A band is a heteroclinic orbit between two plateaus
I_lo < I_hi, which exists only at the stress mu* that satisfies the weighted equal-area rule

    int_{I_lo}^{I_hi} (mu_loc(s) - mu*) s ds = 0,     mu_loc(I_hi) = mu*,                      (1.3)

with I_lo = 0 (a jammed band) when mu_loc(0) > mu*, the usual case of a shear-weakening law.  The flowing
fraction follows the lever rule f = (I_mean - I_lo)/(I_hi - I_lo), and for sharp bands (f L >> l)

    Delta v = f (1 - f) (I_hi - I_lo) / I_mean / n_bands                                   (section 0.5).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from rheology.domain import check_positive

from .flow_curve import FlowCurve


@dataclass(frozen=True)
class Spinodal:
    """The first interval I_a < I < I_b where mu_loc decreases (I_a = 0 when it decreases from I -> 0+)."""

    I_a: float
    I_b: float


@dataclass(frozen=True)
class Binodal:
    """The selected stress mu* and the two plateaus I_lo (0: jammed) and I_hi of a steady band."""

    mu: float
    I_lo: float
    I_hi: float


def spinodal(flow: FlowCurve, I_top=10.0, samples=4000) -> Spinodal | None:
    """The first shear-weakening interval of the flow curve on (0, I_top], or None if mu_loc is monotonic.

    The slope is sampled on a logarithmic grid from 10 I_floor to I_top and its sign changes are refined
    with brentq.  A curve still decreasing at I_top raises ValueError (raise I_top).
    """
    check_positive("I_top", I_top)
    grid = np.geomspace(10.0 * flow.I_floor, I_top, samples)
    slope = flow.dmu_dI(grid)
    falling = np.flatnonzero(slope < 0)
    if falling.size == 0:
        return None
    first = falling[0]
    rising_after = np.flatnonzero(slope[first:] >= 0)
    if rising_after.size == 0:
        raise ValueError(f"mu_loc still decreases at I_top = {I_top:g}; allowed: a law that rises again below I_top")
    last = first + rising_after[0]
    I_a = 0.0 if first == 0 else brentq(flow.dmu_dI, grid[first - 1], grid[first], xtol=1e-14)
    I_b = brentq(flow.dmu_dI, grid[last - 1], grid[last], xtol=1e-14)
    return Spinodal(float(I_a), float(I_b))


def equal_area_stress(flow: FlowCurve, I_top: float = 10.0) -> Binodal | None:
    """Solve the weighted equal-area rule (docs/equations.rst, C2) for mu*, I_lo and I_hi.

    Parameters
    ----------
    flow : FlowCurve
        mu_loc(I) at fixed C and K.
    I_top : float
        The largest inertial number searched for the flowing branch.

    Returns
    -------
    Binodal or None
        The selected stress and the two plateaus; None for a monotonic flow curve.

    Raises
    ------
    ValueError
        When the curve weakens but does not rise again below `I_top`.

    Examples
    --------
    >>> from continuum import example_flow_curve
    >>> b = equal_area_stress(example_flow_curve())
    >>> round(b.mu, 5), b.I_lo, round(b.I_hi, 5)
    (0.42254, 0.0, 0.09486)
    """
    spin = spinodal(flow, I_top)
    if spin is None:
        return None
    mu_top = float(flow.mu(spin.I_a))     # local maximum (or mu_loc(0+))
    mu_bottom = float(flow.mu(spin.I_b))  # local minimum

    def plateaus(mu):
        high = brentq(lambda s: flow.mu(s) - mu, spin.I_b, I_top, xtol=1e-15)
        if spin.I_a == 0.0 or flow.mu(0.0) >= mu:
            low = 0.0
        else:
            low = brentq(lambda s: flow.mu(s) - mu, flow.I_floor, spin.I_a, xtol=1e-15)
        return low, high

    def excess_area(mu):
        low, high = plateaus(mu)
        return quad(lambda s: (flow.mu(s) - mu) * s, low, high, points=[spin.I_a, spin.I_b], limit=200,
                    epsabs=1e-14)[0]

    mu_top = min(mu_top, float(flow.mu(I_top)))  # the flowing branch must reach mu below I_top
    span = mu_top - mu_bottom
    low_end, high_end = mu_bottom + 1e-12 * span, mu_top - 1e-9 * span
    if span <= 0 or excess_area(high_end) > 0:
        raise ValueError(f"no equal-area stress for {flow.label}: the flowing branch does not rise back "
                         f"to mu_loc(0) below I_top = {I_top:g}; allowed: a larger I_top")
    mu_star = brentq(excess_area, low_end, high_end, xtol=1e-14)
    low, high = plateaus(mu_star)
    return Binodal(float(mu_star), float(low), float(high))


def lever_fraction(I_mean: float, I_lo: float, I_hi: float) -> float:
    """f = (I_mean - I_lo)/(I_hi - I_lo), the flowing fraction of the cell (0 <= f <= 1 inside the binodal)."""
    return (I_mean - I_lo) / (I_hi - I_lo)


def lever_rule_delta_v(I_mean: float, I_lo: float, I_hi: float, n_bands: int = 1) -> float:
    """Delta v = f (1 - f)(I_hi - I_lo)/I_mean/n_bands for sharp plateaus; 1 - I_mean/I_hi when I_lo = 0.

    Parameters
    ----------
    I_mean : float
        Imposed mean inertial number, between the plateaus.
    I_lo, I_hi : float
        The plateaus of the binodal.
    n_bands : int
        Number of bands.

    Returns
    -------
    float
        Delta v of sharp bands.

    Examples
    --------
    >>> round(lever_rule_delta_v(0.04, 0.0, 0.09486), 4)
    0.5783
    """
    check_positive("I_mean", I_mean)
    f = lever_fraction(I_mean, I_lo, I_hi)
    if not 0.0 <= f <= 1.0:
        raise ValueError(f"I_mean = {I_mean:g} is out of range; allowed: I_lo = {I_lo:g} <= I_mean <= I_hi = {I_hi:g}")
    return f * (1.0 - f) * (I_hi - I_lo) / I_mean / n_bands
