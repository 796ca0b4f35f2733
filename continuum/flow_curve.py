"""The local flow curve mu_loc(I) that the continuum solver sees: a friction law at fixed C and K.

At imposed pressure P the cohesion number C and the softness K are fixed along the cell, so the only
field the friction depends on is the inertial number I(y) (reduced units d = rho = P = 1, so I is the
local shear rate).  For Macaulay's law (seed eqs 4-5) with X = C K^(1/2),

    mu_loc(I) = mu_d(I) (1 + b X / (I + I_1)),

and its *total* derivative at fixed P is the slope that decides stability (docs/equations.rst, C3).

The laws of `rheology.laws` raise for I <= 0, but a jammed band has I -> 0.  All six laws have finite
limits at I -> 0+, so the flow curve is evaluated at max(I, I_floor) and its slope is 0 below the floor,
which keeps the Newton tangent consistent with the floored function.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike

from rheology.domain import check_nonnegative, check_positive

DEFAULT_I_FLOOR = 1e-12


@dataclass(frozen=True)
class FlowCurve:
    """mu_loc(I) and its total slope dmu_loc/dI at fixed C and K.

    friction : vectorised callable I -> mu_loc(I), called only with I >= I_floor.
    slope : vectorised callable I -> dmu_loc/dI, called only with I >= I_floor.
    I_floor : the inertial number at which a jammed region (I -> 0) evaluates the law (> 0).
    label : a description for reports and plots.
    """

    friction: Callable
    slope: Callable
    I_floor: float = DEFAULT_I_FLOOR
    label: str = ""

    def __post_init__(self):
        check_positive("I_floor", self.I_floor)

    def mu(self, I: ArrayLike) -> np.ndarray:
        """mu_loc(max(I, I_floor))."""
        return np.asarray(self.friction(np.maximum(np.asarray(I, dtype=float), self.I_floor)), dtype=float)

    def dmu_dI(self, I: ArrayLike) -> np.ndarray:
        """dmu_loc/dI at I, and 0 where I <= I_floor (the floored curve is flat there)."""
        I = np.asarray(I, dtype=float)
        slope = np.asarray(self.slope(np.maximum(I, self.I_floor)), dtype=float)
        return np.where(I > self.I_floor, slope, 0.0)


def flow_curve_from_law(law, C, K, values: Mapping[str, float] | None = None,
                        I_floor: float = DEFAULT_I_FLOOR) -> FlowCurve:
    """The flow curve of a `rheology.laws` law at fixed cohesion number C and softness K.

    Parameters
    ----------
    law : Law
        The friction law.
    C, K : float
        Cohesion number (>= 0) and softness (> 0).
    values : mapping, optional
        Parameter overrides and extra inputs (phi for gu, alpha for mandal); missing ones take the law's
        defaults.  A name that is neither a parameter nor an extra input raises ValueError.
    I_floor : float
        The law is evaluated at max(I, I_floor) in jammed regions.

    Returns
    -------
    FlowCurve
        mu_loc(I) and its total slope at fixed C and K.
    """
    check_nonnegative("C", C)
    check_positive("K", K)
    values = dict(values or {})
    allowed = tuple(law.parameters) + tuple(law.extra_inputs)
    for name, value in values.items():
        if name not in allowed:
            raise ValueError(f"{name!r} is not a parameter or input of law {law.name!r}; allowed: {', '.join(allowed)}")
        values[name] = float(np.asarray(value))
    C, K = float(C), float(K)

    def friction(I):
        return law.mu(I, C, K, **values)

    def slope(I):
        return law.dmu_dI(I, C, K, **values)

    shown = ", ".join(f"{k}={v:g}" for k, v in values.items())
    label = f"{law.name}(C={C:g}, K={K:g}{', ' + shown if shown else ''})"
    return FlowCurve(friction, slope, I_floor, label)


def example_flow_curve(mu_s=0.26, b=1.0, X=0.02, I_1=0.01, I_floor=DEFAULT_I_FLOOR) -> FlowCurve:
    """The shear-weakening example of docs/equations.rst, C2: mu_loc(I) = (mu_s + I)(1 + b X/(I + I_1)).

    A Macaulay-type curve with mu_d(I) = mu_s + I.  With the defaults mu_loc(0) = 0.78, the minimum sits at
    I_min = 0.0607 and the weighted equal-area stress is mu* = 0.42254 (I_hi = 0.09486).
    """
    for name, value in (("mu_s", mu_s), ("X", X), ("I_1", I_1)):
        check_positive(name, value)
    check_nonnegative("b", b)

    def friction(I):
        return (mu_s + I) * (1.0 + b * X / (I + I_1))

    def slope(I):
        return (1.0 + b * X / (I + I_1)) - (mu_s + I) * b * X / (I + I_1) ** 2

    return FlowCurve(friction, slope, I_floor, f"example(mu_s={mu_s:g}, b={b:g}, X={X:g}, I_1={I_1:g})")


def flow_curve_from_points(I, mu, *, label: str = "", I_floor: float = DEFAULT_I_FLOOR) -> FlowCurve:
    """A measured flow curve, no law: mu(I) interpolated through points (I_i, mu_i) of one (C, K) series.

    The interpolant is the monotone piecewise-cubic Hermite (PCHIP, Fritsch & Carlson 1980) of mu in
    x = ln I: it passes through every point, keeps each interval's monotonicity (no overshoot, so a rise or a
    fall between two points is the data's own), and its slope is dmu/dI = (dmu/dx)/I.  Outside the measured
    range [I_1, I_n] the curve is held flat at its end values (slope 0 beyond them; at I_1 and I_n the
    interpolant's one-sided slope): nothing is known there, and a flat continuation neither weakens nor
    stiffens the flow.

    Parameters
    ----------
    I : array_like
        Inertial numbers (> 0, at least two distinct values; replicas must be averaged first).
    mu : array_like
        The measured friction at each I (finite).
    label : str
        A description for reports.
    I_floor : float
        The curve is evaluated at max(I, I_floor) in jammed regions.

    Returns
    -------
    FlowCurve
        mu(I) and its slope.

    Examples
    --------
    >>> flow = flow_curve_from_points([0.01, 0.1, 1.0], [0.6, 0.5, 0.7])
    >>> float(flow.mu(0.1)), float(flow.dmu_dI(1e-4)), float(flow.mu(5.0))
    (0.5, 0.0, 0.7)
    """
    from scipy.interpolate import PchipInterpolator

    I = check_positive("I", I).ravel()
    mu = np.asarray(mu, dtype=float).ravel()
    if mu.shape != I.shape:
        raise ValueError(f"I and mu must have the same length, got {I.size} and {mu.size}")
    if not np.isfinite(mu).all():
        raise ValueError("mu must be finite at every point of the flow curve")
    order = np.argsort(I)
    I, mu = I[order], mu[order]
    if I.size < 2 or np.any(np.diff(I) <= 0):
        raise ValueError(f"a measured flow curve needs at least two distinct inertial numbers, each once; got "
                         f"I = {', '.join(f'{v:g}' for v in I)} (average replicas first)")
    x = np.log(I)
    curve = PchipInterpolator(x, mu, extrapolate=False)
    dcurve = curve.derivative()
    lo, hi = x[0], x[-1]

    def friction(values):
        xs = np.log(np.asarray(values, dtype=float))
        return np.where(xs <= lo, mu[0], np.where(xs >= hi, mu[-1], curve(np.clip(xs, lo, hi))))

    def slope(values):
        values = np.asarray(values, dtype=float)
        xs = np.log(values)
        inside = (xs >= lo) & (xs <= hi)  # the end points keep the interpolant's one-sided slope
        return np.where(inside, dcurve(np.clip(xs, lo, hi)) / values, 0.0)

    return FlowCurve(friction, slope, I_floor, label or f"measured({I.size} points, I = {I[0]:g}-{I[-1]:g})")
