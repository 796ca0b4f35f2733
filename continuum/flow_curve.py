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
