"""Linear stability of homogeneous plane shear in a periodic Lees-Edwards cell (docs/equations.rst, C3).

Perturbing the inertia-free fluidity model about the homogeneous state I = I_mean gives the growth rate

    s t0 = -l^2 k^2 - I_mean mu_loc'(I_mean),          k = 2 pi m / L,  m = 1, 2, ...

(the mean-shear-rate constraint removes k = 0).  The state is unstable iff the longest mode grows:

    -I_mean mu_loc'(I_mean) > l^2 (2 pi / L)^2,   i.e.   L > L_c = 2 pi l / sqrt(-I_mean mu_loc'(I_mean)),

with L the period of the cell, which is the DEM cell height H.  mu_loc' is the total slope at fixed C and K.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike

from rheology.domain import check_nonnegative, check_positive

from .flow_curve import DEFAULT_I_FLOOR, FlowCurve, flow_curve_from_law


def instability_drive(flow: FlowCurve, I_mean: ArrayLike) -> np.ndarray:
    """-I mu_loc'(I): positive where the flow curve is shear-weakening."""
    return -np.asarray(I_mean, dtype=float) * flow.dmu_dI(I_mean)


def growth_rate(flow: FlowCurve, I_mean: float, l: float, wavenumber: ArrayLike, t0: float = 1.0) -> np.ndarray:
    """s = (-l^2 k^2 - I_mean mu_loc'(I_mean))/t0 of a small perturbation of wavenumber k."""
    check_positive("I_mean", I_mean)
    check_nonnegative("l", l)
    check_positive("t0", t0)
    return (-(l * wavenumber) ** 2 + instability_drive(flow, I_mean)) / t0


def inertial_growth_rate(flow: FlowCurve, I_mean: float, l: float, wavenumber: float, t0: float = 1.0,
                         rho_b: float = 0.8) -> float:
    """Growth rate of mode k in the transient model with inertia (continuum.transient, model A).

    Linearising rho_b dw/dt = tau', I + w' = g tau, t0 dg/dt = l^2 g'' + (tau - mu_loc(g tau)) g about
    tau0 = mu_loc(I), g0 = I/tau0 gives, with a = k^2/rho_b and D = l^2 k^2 + I mu_loc'(I),

        t0 g0 s^2 + [t0 a + g0 D + I (1 - mu_loc' g0)] s + a D = 0,

    whose larger root is returned.  It is positive iff D < 0, the threshold of :func:`growth_rate`, and
    tends to growth_rate as rho_b -> 0; inertia slows the growth of long waves.
    """
    check_positive("I_mean", I_mean)
    check_positive("t0", t0)
    check_positive("rho_b", rho_b)
    check_positive("wavenumber", wavenumber)
    tau0 = float(flow.mu(I_mean))
    g0, slope = I_mean / tau0, float(flow.dmu_dI(I_mean))
    a = wavenumber**2 / rho_b
    D = (l * wavenumber) ** 2 + I_mean * slope
    A, B, C = t0 * g0, t0 * a + g0 * D + I_mean * (1.0 - slope * g0), a * D
    return float((-B + math.sqrt(B * B - 4.0 * A * C)) / (2.0 * A))


def critical_period(flow: FlowCurve, I_mean: float, l: float) -> float:
    """L_c = 2 pi l / sqrt(-I mu_loc'(I)); inf where the flow curve rises (no cell is unstable).

    Parameters
    ----------
    flow : FlowCurve
        mu_loc(I) at fixed C and K.
    I_mean : float
        The homogeneous flow's inertial number.
    l : float
        Regularisation length.

    Returns
    -------
    float
        The shortest unstable cell period.

    Examples
    --------
    >>> from continuum import example_flow_curve
    >>> round(critical_period(example_flow_curve(), 0.04, 1.0), 2)
    31.42
    """
    check_positive("I_mean", I_mean)
    check_positive("l", l)
    drive = float(instability_drive(flow, I_mean))
    return 2.0 * math.pi * l / math.sqrt(drive) if drive > 0 else math.inf


def is_unstable(flow: FlowCurve, I_mean: float, l: float, period: float) -> bool:
    """-I mu_loc'(I) > l^2 (2 pi/L)^2, with L the Lees-Edwards period (= the cell height H).

    Parameters
    ----------
    flow : FlowCurve
        mu_loc(I) at fixed C and K.
    I_mean : float
        The homogeneous flow's inertial number.
    l : float
        Regularisation length.
    period : float
        The cell period L.

    Returns
    -------
    bool
        Whether homogeneous flow is linearly unstable.
    """
    check_positive("period", period)
    check_positive("l", l)
    return bool(float(instability_drive(flow, I_mean)) > (2.0 * math.pi * l / period) ** 2)


@dataclass(frozen=True)
class BandingMap:
    """Where homogeneous flow is linearly unstable over a grid of (I, C) at fixed K.

    I, C : the grid axes; drive[i, j] = -I mu_loc'(I) at (I[i], C[j]); threshold = l^2 (2 pi/L)^2;
    unstable[i, j] = drive > threshold.  K, l, period (L = H) and law name record the inputs.
    """

    I: np.ndarray
    C: np.ndarray
    K: float
    l: float
    period: float
    law: str
    drive: np.ndarray
    threshold: float

    @property
    def unstable(self) -> np.ndarray:
        return self.drive > self.threshold


def banding_map(law, I_values, C_values, K: float, l: float, period: float,
                values: Mapping[str, float] | None = None, I_floor: float = DEFAULT_I_FLOOR) -> BandingMap:
    """Map the linearly unstable region of a `rheology.laws` law over (I, C) at fixed softness K.

    Parameters
    ----------
    law : Law
        The friction law.
    I_values, C_values : array_like
        The grid axes (I > 0, C >= 0).
    K : float
        Softness.
    l : float
        Regularisation length.
    period : float
        Cell period L (= H).
    values : mapping, optional
        Parameter values and extra inputs overriding the law's defaults.
    I_floor : float
        The law is evaluated at max(I, I_floor).

    Returns
    -------
    BandingMap
        The drive -I mu'(I) on the grid and the threshold; ``unstable`` is where the drive exceeds it.
    """
    I_values = check_positive("I", I_values).ravel()
    C_values = check_nonnegative("C", C_values).ravel()
    check_positive("K", K)
    check_positive("l", l)
    check_positive("period", period)
    drive = np.empty((I_values.size, C_values.size))
    for j, C in enumerate(C_values):
        flow = flow_curve_from_law(law, C, K, values, I_floor)
        drive[:, j] = instability_drive(flow, I_values)
    if not np.isfinite(drive).all():
        raise ValueError(f"law {law.name!r} gave a non-finite slope on the (I, C) grid")
    return BandingMap(I_values, C_values, float(K), float(l), float(period), law.name, drive,
                      (2.0 * math.pi * l / period) ** 2)
