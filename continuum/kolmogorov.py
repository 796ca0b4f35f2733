"""The Kolmogorov flow of the fluidity model: the stress fixed by a body force, the fluidity and velocity
from a law and l (docs/equations.rst, C6).

A body force f_x = F sin(2 pi y/H) per unit mass (y from the bottom of the cell, in [0, H), the DEM's frame)
fixes the stress by momentum balance, d tau/dy = -rho_b f_x, so that with P uniform

    mu(y) = tau/P = mu_m + mu_0 cos(2 pi y/H),     mu_0 = rho_b F H/(2 pi P),

mu_m the mean stress ratio (0 for the pure Kolmogorov flow, by the flow's symmetry; a cell with a mean
shear measures it).  The fluidity g >= 0 then obeys the generalised dynamic fluidity equation with the
magnitude of that stress (docs/equations.rst, C1), the shear rate having the sign of the stress:

    t0 dg/dt = l^2 g'' + (abs(mu) - mu_loc(g abs(mu))) g,     I = g abs(mu),   dv/dy = g mu.

Inertia is left out: in this flow the stress does not wait for the velocity (momentum balance fixes it at
every instant in the quasi-static limit), so the transient (:func:`solve_forced_transient`) is the
relaxation of the fluidity under the imposed stress, and the steady state (:func:`solve_forced`) its limit,
found by pseudo-transient continuation with Newton steps (as continuum.steady).  g = 0 is a solution
everywhere; the flowing state grows from a positive start where abs(mu) exceeds mu_loc(0), and spreads into
the zones below it over the creep length l/(mu_loc(0) - abs(mu))^(1/2) (Bouzid et al. 2013).

The local law (l -> 0, :func:`local_profile`) gives I(y) pointwise: the largest root of mu_loc(I) = abs(mu(y))
(the flowing branch), and I = 0 (rigid) where there is none, i.e. below the smallest stress of the rising
branch; for a law rising from I = 0, rigid exactly where abs(mu) < mu_loc(0).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from rheology.domain import check_nonnegative, check_positive

from .cell import LeesEdwardsCell
from .convergence import ConvergenceError
from .flow_curve import FlowCurve
from .forms import friction_excess, friction_excess_tangent, gradient_penalty, mass

I_SEARCH_MAX = 5.0  # inertial numbers searched for the flowing branch of the local law


def forced_stress(y, mu_0: float, period: float, mu_m: float = 0.0) -> np.ndarray:
    """mu(y) = mu_m + mu_0 cos(2 pi y/H) (y from the cell's bottom, H = period)."""
    check_positive("period", period)
    return mu_m + mu_0 * np.cos(2.0 * np.pi * np.asarray(y, dtype=float) / period)


def stress_amplitude(F: float, bulk_density: float, period: float, P: float = 1.0) -> float:
    """mu_0 = rho_b F H/(2 pi P): the peak stress ratio of the Kolmogorov flow (tau_0/P)."""
    check_nonnegative("F", F)
    check_positive("bulk_density", bulk_density)
    check_positive("period", period)
    check_positive("P", P)
    return float(bulk_density) * float(F) * float(period) / (2.0 * math.pi * float(P))


def local_profile(flow: FlowCurve, mu) -> np.ndarray:
    """I(y) of the local law: the largest root of mu_loc(I) = abs(mu) in (0, I_SEARCH_MAX], 0 where none."""
    target = np.abs(np.asarray(mu, dtype=float))
    grid = np.concatenate([[0.0], np.geomspace(1e-8, _domain_end(flow), 4000)])
    curve = flow.mu(grid)
    flat = target.ravel()
    below = curve[None, :] <= flat[:, None]
    last = grid.size - 1 - np.argmax(below[:, ::-1], axis=1)   # the last grid point at or below abs(mu)
    found = below.any(axis=1)
    if np.any(found & (last == grid.size - 1)):
        worst = float(flat[found & (last == grid.size - 1)].max())
        raise ValueError(f"abs(mu) = {worst:g} is out of range of the flow curve {flow.label}: mu_loc stays "
                         f"below it up to I = {grid[-1]:g}")
    flowing = found & ((last > 0) | (curve[0] < flat))
    j = np.where(flowing, last, 0)
    lo, hi = grid[j], grid[np.minimum(j + 1, grid.size - 1)]
    for _ in range(60):   # bisection on each bracket of the last crossing
        mid = 0.5 * (lo + hi)
        up = flow.mu(mid) <= flat
        lo, hi = np.where(up, mid, lo), np.where(up, hi, mid)
    return np.where(flowing, 0.5 * (lo + hi), 0.0).reshape(target.shape)


def _domain_end(flow: FlowCurve) -> float:
    """I_SEARCH_MAX, or the largest I below it where the law is still defined (a law such as Berger's is
    singular beyond a cohesive inertial number of 1)."""
    try:
        flow.mu(I_SEARCH_MAX)
        return I_SEARCH_MAX
    except ValueError:
        pass
    lo, hi = 1e-8, I_SEARCH_MAX
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        try:
            flow.mu(mid)
            lo = mid
        except ValueError:
            hi = mid
    return lo * (1 - 1e-9)


@dataclass(frozen=True)
class ForcedProfile:
    """A Kolmogorov profile of the fluidity model at the nodes of one period (y from the bottom, [0, H)).

    y, mu (the imposed stress ratio), I (= g abs(mu)), fluidity g, shear_rate (= g mu), v (its integral, zero
    mean); l, period; steps and iterations of the solve (0 for the local law); t (the model time reached,
    inf at steady state).
    """

    y: np.ndarray
    mu: np.ndarray
    I: np.ndarray
    fluidity: np.ndarray
    shear_rate: np.ndarray
    v: np.ndarray
    l: float
    period: float
    steps: int = 0
    iterations: int = 0
    t: float = math.inf

    def at(self, y) -> dict:
        """Fields interpolated (periodically) at positions y (DEM bin centres): v, I, shear_rate, fluidity, mu."""
        y = np.asarray(y, dtype=float) % self.period
        nodes = np.append(self.y, self.period)
        return {name: np.interp(y, nodes, np.append(values, values[0]))
                for name, values in (("v", self.v), ("I", self.I), ("shear_rate", self.shear_rate),
                                     ("fluidity", self.fluidity), ("mu", self.mu))}


def _velocity(cell, y, shear_rate):
    """v from dv/dy at the nodes (trapezoid, periodic), zero mean."""
    h = cell.spacing
    v = np.concatenate([[0.0], np.cumsum(0.5 * h * (shear_rate[1:] + shear_rate[:-1]))])
    return v - np.mean(v)


def _profile(cell, y, mu, g, l, period, steps=0, iterations=0, t=math.inf):
    rate = g * mu
    return ForcedProfile(y, mu, g * np.abs(mu), g, rate, _velocity(cell, y, rate), l, period, steps, iterations, t)


def local_forced(flow: FlowCurve, mu_0: float, period: float, *, mu_m: float = 0.0,
                 n_elements: int = 800) -> ForcedProfile:
    """The local law's Kolmogorov profile (l -> 0): I(y) pointwise from mu(y) (:func:`local_profile`)."""
    cell = LeesEdwardsCell(period, n_elements)
    y = cell.y + 0.5 * period
    mu = forced_stress(y, mu_0, period, mu_m)
    I = local_profile(flow, mu)
    g = np.where(np.abs(mu) > 0, I / np.where(np.abs(mu) > 0, np.abs(mu), 1.0), 0.0)
    return _profile(cell, y, mu, g, 0.0, period)


class _ForcedProblem:
    def __init__(self, flow, cell, mu_nodes, l, t0):
        self.flow, self.cell, self.t0 = flow, cell, t0
        self.diffusion = (l * l) * gradient_penalty.assemble(cell.basis)
        self.mass = mass.assemble(cell.basis)
        self.size_mu = cell.basis.interpolate(np.abs(mu_nodes))

    def _fields(self, g):
        gq = self.cell.basis.interpolate(g)
        Iq = np.asarray(gq) * np.asarray(self.size_mu)
        return gq, Iq

    def residual(self, g, g_old, dt):
        gq, Iq = self._fields(g)
        excess = friction_excess.assemble(self.cell.basis, mu_loc=self.flow.mu(Iq), mu=self.size_mu, I=gq)
        R = self.diffusion @ g + excess
        if math.isfinite(dt):
            R = R + (self.t0 / dt) * (self.mass @ (g - g_old))
        return R

    def size(self, R):
        return float(np.abs(R / self.cell.weights).max())

    def jacobian(self, g, dt):
        gq, Iq = self._fields(g)
        tangent = friction_excess_tangent.assemble(
            self.cell.basis, mu_loc=self.flow.mu(Iq), dmu_loc=self.flow.dmu_dI(Iq) * np.asarray(self.size_mu),
            mu=self.size_mu, I=gq)
        A = self.diffusion + tangent
        if math.isfinite(dt):
            A = A + (self.t0 / dt) * self.mass
        return sp.csc_matrix(A)


def _step(problem, g_old, dt, tol, max_newton):
    g = g_old.copy()
    for iteration in range(1, max_newton + 1):
        R = problem.residual(g, g_old, dt)
        if problem.size(R) < tol:
            return g, iteration - 1, True
        step = spsolve(problem.jacobian(g, dt), -R)
        if not np.isfinite(step).all():
            return g, iteration, False
        g = np.maximum(g + step, 0.0)
    return g, max_newton, problem.size(problem.residual(g, g_old, dt)) < tol


def _check(flow, mu_0, period, l, t0):
    check_nonnegative("mu_0", mu_0)
    check_positive("period", period)
    check_positive("l", l)
    check_positive("t0", t0)


def solve_forced_transient(flow: FlowCurve, mu_0: float, period: float, l: float, times, *, mu_m: float = 0.0,
                           g_start=None, n_elements: int = 800, t0: float = 1.0, tol: float = 1e-10,
                           max_newton: int = 20) -> list[ForcedProfile]:
    """The fluidity's relaxation under the imposed stress: the profiles at each of `times` (increasing,
    > 0), by implicit Euler with at least 20 steps between outputs.

    `g_start` (nodal values on the solver's grid, or None) defaults to the local law's fluidity plus 1e-3,
    so that the flowing zones are seeded everywhere abs(mu) exceeds mu_loc(0).
    """
    _check(flow, mu_0, period, l, t0)
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size == 0 or np.any(np.diff(times) <= 0) or times[0] <= 0:
        raise ValueError(f"times = {times!r} is out of range; allowed: increasing times > 0")
    cell = LeesEdwardsCell(period, n_elements)
    y = cell.y + 0.5 * period
    mu = forced_stress(y, mu_0, period, mu_m)
    problem = _ForcedProblem(flow, cell, mu, l, t0)
    g = _start(flow, mu, g_start, cell)
    out, t, iterations, steps = [], 0.0, 0, 0
    for target in times:
        dt = (target - t) / 20.0
        while t < target * (1 - 1e-12):
            dt = min(dt, target - t)
            g_new, used, ok = _step(problem, g, dt, tol, max_newton)
            iterations += used
            if not ok:
                dt *= 0.25
                if dt < 1e-10 * t0:
                    raise ConvergenceError(f"forced transient: the step collapsed at t = {t:g}")
                continue
            g, t, steps = g_new, t + dt, steps + 1
        out.append(_profile(cell, y, mu, g, l, period, steps, iterations, t))
    return out


def _start(flow, mu, g_start, cell):
    if g_start is not None:
        g = np.asarray(g_start, dtype=float)
        if g.shape != cell.y.shape:
            raise ValueError(f"g_start has shape {g.shape}; allowed: ({cell.y.size},), the solver's nodes")
        return np.maximum(g, 0.0)
    I = local_profile(flow, mu)
    return I / np.maximum(np.abs(mu), 1e-12) + 1e-3


def solve_forced(flow: FlowCurve, mu_0: float, period: float, l: float, *, mu_m: float = 0.0,
                 n_elements: int = 800, t0: float = 1.0, tol: float = 1e-9, max_steps: int = 400,
                 max_newton: int = 20, g_start=None) -> ForcedProfile:
    """The steady Kolmogorov profile of the fluidity model (module docstring).

    Parameters
    ----------
    flow : FlowCurve
        mu_loc(I) at the run's C and K.
    mu_0 : float
        Peak stress ratio rho_b F H/(2 pi P) (:func:`stress_amplitude`).
    period : float
        H, the cell height (d).
    l : float
        Regularisation length (> 0; :func:`local_forced` is the l -> 0 limit).
    mu_m : float
        Mean stress ratio (0: the pure Kolmogorov flow).
    n_elements, t0, tol, max_steps, max_newton, g_start
        The grid, the pseudo-time unit, the tolerance on the pointwise residual, the continuation's
        limits and its start (default: the local law's fluidity plus 1e-3).

    Returns
    -------
    ForcedProfile

    Raises
    ------
    ConvergenceError
        If the continuation does not reach tol.

    Examples
    --------
    >>> from continuum import example_flow_curve
    >>> p = solve_forced(example_flow_curve(X=0.0), 0.5, 40.0, 1.0, n_elements=200)
    >>> bool(p.I.max() > 0.1 and p.I.min() < 1e-3)
    True
    """
    _check(flow, mu_0, period, l, t0)
    cell = LeesEdwardsCell(period, n_elements)
    y = cell.y + 0.5 * period
    mu = forced_stress(y, mu_0, period, mu_m)
    problem = _ForcedProblem(flow, cell, mu, l, t0)
    g = _start(flow, mu, g_start, cell)
    dt, iterations = t0, 0
    for step in range(1, max_steps + 1):
        g_new, used, ok = _step(problem, g, dt, tol, max_newton)
        iterations += used
        if not ok:
            dt = (1e6 * t0 if math.isinf(dt) else dt) * 0.25
            if dt < 1e-8 * t0:
                raise ConvergenceError(f"forced steady solve: the pseudo-time step collapsed after {iterations} "
                                       f"Newton iterations")
            continue
        g = g_new
        if problem.size(problem.residual(g, g, math.inf)) < tol:
            return _profile(cell, y, mu, g, l, period, step, iterations)
        dt = math.inf if dt > 1e10 * t0 else dt * (10.0 if used <= 4 else 2.0)
    raise ConvergenceError(f"forced steady solve did not converge in {max_steps} pseudo-time steps")
