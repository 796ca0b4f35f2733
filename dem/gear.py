"""Gear predictor-corrector, 5 values (r0..r4), for x'' = f(x, x') (Gear 1971; Allen & Tildesley 1987).

Scaled derivatives r_k = dt^k/k! d^k x/dt^k.  Predictor: the Taylor (Pascal-triangle) update

    r0 += r1 + r2 + r3 + r4,  r1 += 2 r2 + 3 r3 + 4 r4,  r2 += 3 r3 + 6 r4,  r3 += 4 r4.

Corrector: with the force evaluated at the predicted positions *and velocities*,
Delta = dt^2/2 f/m - r2^pred and r_k += c_k Delta, with

    c = (19/90, 3/4, 1, 1/2, 1/12).

Source: Allen & Tildesley, fiche F.2 (gear.f) gives (19/120, 3/4, 1, 1/2, 1/12) for forces that depend on
positions only; c0 = 19/90 is Gear's value for second-order equations whose force depends on the
velocity, as DEM contact forces do (dashpot, tangential slip) (A&T appendix E table, recalled in
shared/reference/dem.md section 3; the restitution and energy tests of this package check the choice).
The velocity-dependent forces are evaluated once per step, with the predicted velocities r1/dt.
"""
from __future__ import annotations

from numba import njit

GEAR_C0 = 19.0 / 90.0
GEAR_C1 = 3.0 / 4.0
GEAR_C3 = 1.0 / 2.0
GEAR_C4 = 1.0 / 12.0


@njit(cache=True, inline="always")
def predict(r, i, c):
    """Taylor predictor of coordinate c of grain i in a (N, 5, 2) array of scaled derivatives."""
    r0, r1, r2, r3, r4 = r[i, 0, c], r[i, 1, c], r[i, 2, c], r[i, 3, c], r[i, 4, c]
    r[i, 0, c] = r0 + r1 + r2 + r3 + r4
    r[i, 1, c] = r1 + 2.0 * r2 + 3.0 * r3 + 4.0 * r4
    r[i, 2, c] = r2 + 3.0 * r3 + 6.0 * r4
    r[i, 3, c] = r3 + 4.0 * r4


@njit(cache=True, inline="always")
def correct(r, i, c, half_dt2_acceleration):
    """Corrector r_k += c_k (dt^2/2 a - r2) of coordinate c of grain i."""
    delta = half_dt2_acceleration - r[i, 2, c]
    r[i, 0, c] += GEAR_C0 * delta
    r[i, 1, c] += GEAR_C1 * delta
    r[i, 2, c] = half_dt2_acceleration
    r[i, 3, c] += GEAR_C3 * delta
    r[i, 4, c] += GEAR_C4 * delta


@njit(cache=True, inline="always")
def predict_angle(a, i):
    """Taylor predictor of the rotation of grain i in a (N, 5) array of scaled derivatives."""
    a0, a1, a2, a3, a4 = a[i, 0], a[i, 1], a[i, 2], a[i, 3], a[i, 4]
    a[i, 0] = a0 + a1 + a2 + a3 + a4
    a[i, 1] = a1 + 2.0 * a2 + 3.0 * a3 + 4.0 * a4
    a[i, 2] = a2 + 3.0 * a3 + 6.0 * a4
    a[i, 3] = a3 + 4.0 * a4


@njit(cache=True, inline="always")
def correct_angle(a, i, half_dt2_angular_acceleration):
    """Corrector of the rotation of grain i."""
    delta = half_dt2_angular_acceleration - a[i, 2]
    a[i, 0] += GEAR_C0 * delta
    a[i, 1] += GEAR_C1 * delta
    a[i, 2] = half_dt2_angular_acceleration
    a[i, 3] += GEAR_C3 * delta
    a[i, 4] += GEAR_C4 * delta
