"""Gear predictor-corrector, 5 values (r0..r4), for x'' = f(x, x') (Gear 1971; Allen & Tildesley 1987).

Scaled derivatives r_k = dt^k/k! d^k x/dt^k.  Predictor: the Taylor (Pascal-triangle) update

    r0 += r1 + r2 + r3 + r4,  r1 += 2 r2 + 3 r3 + 4 r4,  r2 += 3 r3 + 6 r4,  r3 += 4 r4.

Corrector: with the force evaluated at the predicted positions *and velocities*,
Delta = dt^2/2 f/m - r2^pred and r_k += c_k Delta, with

    c = (19/90, 3/4, 1, 1/2, 1/12).

Source: Allen & Tildesley, fiche F.2 (gear.f) gives (19/120, 3/4, 1, 1/2, 1/12) for forces that depend on
positions only; c0 = 19/90 is Gear's value for second-order equations whose force depends on the
velocity, as DEM contact forces do (dashpot, tangential slip) (A&T appendix E table, recalled in
docs/equations.rst, D2; the restitution and energy tests of this package check the choice).
The velocity-dependent forces are evaluated once per step, with the predicted velocities r1/dt.

Layout: the time step works on a structure of arrays, one row of N values per scaled derivative of each
coordinate (rows first..first+4 = r0..r4), so that its predictor and corrector loops run in SIMD lanes;
dem.state keeps the (N, 5, 2) and (N, 5) arrays of the state between calls.
"""
from __future__ import annotations

from numba import njit

GEAR_C0 = 19.0 / 90.0
GEAR_C1 = 3.0 / 4.0
GEAR_C3 = 1.0 / 2.0
GEAR_C4 = 1.0 / 12.0


@njit(cache=True, inline="always")
def predict(g, first, i):
    """Taylor predictor of one coordinate of grain i: rows first..first+4 of g (rows x N) hold r0..r4.

    Parameters
    ----------
    g : numpy.ndarray
        (rows, N) float64 scaled derivatives; rows first..first+3 of column i are updated in place.
    first : int
        The row of r0 of the coordinate.
    i : int
        The grain.
    """
    r0, r1, r2, r3, r4 = g[first, i], g[first + 1, i], g[first + 2, i], g[first + 3, i], g[first + 4, i]
    g[first, i] = r0 + r1 + r2 + r3 + r4
    g[first + 1, i] = r1 + 2.0 * r2 + 3.0 * r3 + 4.0 * r4
    g[first + 2, i] = r2 + 3.0 * r3 + 6.0 * r4
    g[first + 3, i] = r3 + 4.0 * r4


@njit(cache=True, inline="always")
def correct(g, first, i, half_dt2_acceleration):
    """Corrector r_k += c_k (dt^2/2 a - r2) of one coordinate of grain i (rows as in predict).

    Parameters
    ----------
    g : numpy.ndarray
        (rows, N) float64 scaled derivatives; rows first..first+4 of column i are updated in place.
    first : int
        The row of r0 of the coordinate.
    i : int
        The grain.
    half_dt2_acceleration : float
        dt^2/2 times the acceleration at the predicted state, in d.
    """
    delta = half_dt2_acceleration - g[first + 2, i]
    g[first, i] += GEAR_C0 * delta
    g[first + 1, i] += GEAR_C1 * delta
    g[first + 2, i] = half_dt2_acceleration
    g[first + 3, i] += GEAR_C3 * delta
    g[first + 4, i] += GEAR_C4 * delta
