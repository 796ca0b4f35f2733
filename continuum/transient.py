"""Start-up transients of the dynamic fluidity model with inertia (docs/equations.rst, C4, model A).

Unknowns on the periodic cell (period L = H, the DEM cell height): the velocity excess w (P1), with
v = I_mean y + w, the stress ratio tau = shear stress / P (P0) and the fluidity g >= 0 (P1):

    rho_b dw/dt = d tau/dy                                   (momentum at imposed P)
    I_mean + w' = g tau                                      (shear rate = fluidity x stress)
    t0 dg/dt    = l^2 g'' + (tau - mu_loc(g tau)) g          (generalised dynamic fluidity, I = g tau)

Implicit Euler in time and a monolithic Newton on (w, tau, g) per step, with the tangent written out
below; g is clipped at 0 after each update so a jammed band is an exact rigid state (no singular
viscosity, no NaN).  int w dy is conserved exactly (test the momentum equation with psi = 1).  The step
is controlled by the local error of implicit Euler (see solve_transient).  The run stops at t_end, or
earlier once both rates t0 abs(dg/dt) and rho_b abs(dw/dt) fall below steady_tol.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from rheology.domain import check_positive
from rheology.homogeneity import delta_v, is_homogeneous

from .cell import LeesEdwardsCell
from .convergence import ConvergenceError
from .flow_curve import FlowCurve
from .forms import (
    fluidity_source,
    gradient_penalty,
    kinematic_mismatch,
    mass,
    stress_divergence,
    velocity_gradient,
    weighted_mass,
)
from .profile import ShearProfile, bands_at_half_maximum, shear_profile
from .stability import inertial_growth_rate, instability_drive
from .steady import noise_seed


@dataclass(frozen=True)
class TransientRun:
    """The history and final state of a transient.

    Attributes
    ----------
    times, delta_v, mu, momentum, band_count : numpy.ndarray
        After each accepted step (mu = mean tau, momentum = int w dy, band_count as in
        `profile.bands_at_half_maximum`, 0 while homogeneous).
    profile : ShearProfile
        The profile at the final time.
    steps, iterations : int
        Accepted steps and Newton iterations.
    residuals : numpy.ndarray
        Newton residual max abs(R_i)/int phi_i after each iteration.
    reached_steady : bool
        Whether the run stopped on steady_tol.
    """

    times: np.ndarray
    delta_v: np.ndarray
    mu: np.ndarray
    momentum: np.ndarray
    band_count: np.ndarray
    profile: ShearProfile
    steps: int
    iterations: int
    residuals: np.ndarray
    reached_steady: bool


class _TransientProblem:
    """Residual and tangent of one implicit Euler step of model A, unknowns x = (w, tau, g), rows scaled
    by int phi_i dy so that the residual reads pointwise."""

    def __init__(self, flow, cell, I_mean, l, t0, rho_b):
        self.flow, self.cell, self.I_mean, self.t0, self.rho_b = flow, cell, I_mean, t0, rho_b
        b, b0 = cell.basis, cell.basis_p0
        self.mass = mass.assemble(b)
        self.diffusion = (l * l) * gradient_penalty.assemble(b)
        self.divergence = stress_divergence.assemble(b0, b)  # rows: w test functions, columns: tau
        self.gradient = velocity_gradient.assemble(b, b0)    # rows: tau test functions, columns: w
        self.weights_p0 = np.full(b0.N, cell.spacing)  # int chi_e dy of each P0 dof
        self.n, self.n0 = b.N, b0.N

    def split(self, x):
        return x[: self.n], x[self.n: self.n + self.n0], x[self.n + self.n0:]

    def _fields(self, w, tau, g):
        b, b0 = self.cell.basis, self.cell.basis_p0
        wq, tq, gq = b.interpolate(w), b0.interpolate(tau), b.interpolate(g)
        I = np.asarray(gq) * np.asarray(tq)
        return wq, tq, gq, self.flow.mu(I), self.flow.dmu_dI(I)

    def residual(self, x, x_old, dt):
        w, tau, g = self.split(x)
        w_old, _, g_old = self.split(x_old)
        wq, tq, gq, mu_loc, _ = self._fields(w, tau, g)
        b, b0 = self.cell.basis, self.cell.basis_p0
        R_w = (self.rho_b / dt) * (self.mass @ (w - w_old)) + self.divergence @ tau
        R_tau = kinematic_mismatch.assemble(b0, I_mean=self.I_mean, w=wq, g=gq, tau=tq)
        R_g = ((self.t0 / dt) * (self.mass @ (g - g_old)) + self.diffusion @ g
               - fluidity_source.assemble(b, tau=tq, mu_loc=mu_loc, g=gq))
        return np.concatenate([R_w / self.cell.weights, R_tau / self.weights_p0, R_g / self.cell.weights])

    def jacobian(self, x, dt):
        """Blocks (I = g tau):  [rho_b/dt M,  int dtau v',  0]
                                [int dw' chi, -int g dtau chi, -int tau dg chi]
                                [0, -int (1 - mu_loc' g) g dtau phi, t0/dt M + l^2 K - int ((tau - mu_loc) - mu_loc' tau
                                g) dg phi]"""
        w, tau, g = self.split(x)
        _, tq, gq, mu_loc, dmu = self._fields(w, tau, g)
        b, b0 = self.cell.basis, self.cell.basis_p0
        t, gv = np.asarray(tq), np.asarray(gq)
        scale = sp.diags(1.0 / np.concatenate([self.cell.weights, self.weights_p0, self.cell.weights]))
        J = sp.bmat([
            [(self.rho_b / dt) * self.mass, self.divergence, None],
            [self.gradient, -weighted_mass.assemble(b0, c=gv), -weighted_mass.assemble(b, b0, c=t)],
            [None, -weighted_mass.assemble(b0, b, c=(1.0 - dmu * gv) * gv),
             (self.t0 / dt) * self.mass + self.diffusion
             - weighted_mass.assemble(b, c=(t - mu_loc) - dmu * t * gv)],
        ], format="csc")
        return (scale @ J).tocsc()

    def shear_rate_at_nodes(self, tau, g):
        """I = g tau at the nodes, tau averaged over the two adjacent elements (>= 0 since g >= 0)."""
        dofs = self.cell.basis.element_dofs
        nodal_tau = np.zeros(self.n)
        np.add.at(nodal_tau, dofs[0], 0.5 * tau)
        np.add.at(nodal_tau, dofs[1], 0.5 * tau)
        return g * nodal_tau


def solve_transient(flow: FlowCurve, I_mean: float, period: float, l: float, *, n_elements: int = 400,
                    t_end: float = 2000.0, t0: float = 1.0, rho_b: float = 0.8, dt_initial: float = 0.2,
                    dt_max: float = 50.0, growth: float = 1.5, time_tol: float = 1e-3,
                    growth_resolution: float = 0.05, perturbation: float = 1e-3, seed: int = 0, tol: float = 1e-9,
                    steady_tol: float = 1e-9, max_newton: int = 10, max_steps: int = 20000) -> TransientRun:
    """Integrate a start-up from homogeneous shear plus seeded noise in a cell of period L = H.

    The initial state is w = 0, tau = mu_loc(I_mean), g = I_mean/tau (1 + perturbation xi) (`noise_seed`).
    Step control: the local error of implicit Euler, dt/2 abs(dx/dt(n+1) - dx/dt(n)), measured on g (scale
    I_mean/tau0) and w (scale I_mean L), is kept below time_tol; the step changes by at most `growth`
    per step, stays below dt_max, and is quartered when Newton fails.  While the flow is homogeneous
    (Delta v <= 0.15) the step also keeps s_max dt <= growth_resolution, s_max the fastest linear growth
    rate (`stability.inertial_growth_rate`), so that the growth of the tiny perturbation, which the error
    measure above cannot see, is resolved to about growth_resolution/2.

    Parameters
    ----------
    flow : FlowCurve
        mu_loc(I) at the run's C and K.
    I_mean : float
        Imposed mean shear rate (= inertial number).
    period : float
        Cell period L (= H).
    l : float
        Regularisation length.
    n_elements : int
        P1 elements over the period.
    t_end : float
        End time, in t_i.
    t0 : float
        Fluidity relaxation time.
    rho_b : float
        Bulk density phi rho (about 0.8).
    dt_initial, dt_max, growth, time_tol, growth_resolution : float
        The step control above.
    perturbation, seed : float, int
        The seeded noise of the initial state.
    tol, steady_tol : float
        Newton tolerance, and the rates below which the run counts as steady and stops.
    max_newton, max_steps : int
        Newton iterations per step and accepted steps, at most.

    Returns
    -------
    TransientRun
        The history (times, Delta v, mu, momentum, band count) and the final profile.

    Raises
    ------
    ConvergenceError
        When the step would have to drop below 1e-6 dt_initial.
    """
    for name, value in (("I_mean", I_mean), ("period", period), ("l", l), ("t_end", t_end), ("t0", t0),
                        ("rho_b", rho_b), ("dt_initial", dt_initial), ("dt_max", dt_max), ("tol", tol),
                        ("steady_tol", steady_tol), ("perturbation", perturbation), ("time_tol", time_tol),
                        ("growth_resolution", growth_resolution)):
        check_positive(name, value)
    if growth < 1.0:
        raise ValueError(f"growth = {growth} is out of range; allowed: growth >= 1")
    cell = LeesEdwardsCell(period, n_elements)
    problem = _TransientProblem(flow, cell, float(I_mean), float(l), float(t0), float(rho_b))
    tau0 = float(flow.mu(I_mean))
    x = np.concatenate([np.zeros(problem.n), np.full(problem.n0, tau0),
                        noise_seed(cell, I_mean, perturbation, seed) / tau0])
    scales = (I_mean * period, I_mean / tau0)  # of w and g
    s_max = fastest_growth_rate(flow, I_mean, period, l, t0, rho_b)
    dt_linear = growth_resolution / s_max if s_max > 0 else math.inf
    t, dt, steps, iterations = 0.0, float(dt_initial), 0, 0
    times, dvs, mus, momenta, counts, residuals = [], [], [], [], [], []
    previous_rates = None
    reached_steady = False
    while t < t_end * (1 - 1e-12) and steps < max_steps:
        dt = min(dt, t_end - t, dt_linear if not dvs or is_homogeneous(dvs[-1]) else math.inf)
        x_new, used, converged = _implicit_euler_step(problem, x, dt, tol, max_newton, residuals)
        iterations += used
        if not converged:
            dt *= 0.25
            _check_step(dt, dt_initial, t, iterations, residuals)
            continue
        w_new, tau_new, g_new = problem.split(x_new)
        w_old, _, g_old = problem.split(x)
        rates = ((w_new - w_old) / dt, (g_new - g_old) / dt)
        factor = growth
        if previous_rates is not None:
            error = 0.5 * dt * max(np.abs(r - p).max() / scale for r, p, scale in zip(rates, previous_rates, scales))
            if error > time_tol:
                dt *= max(0.2, 0.9 * math.sqrt(time_tol / error))
                _check_step(dt, dt_initial, t, iterations, residuals)
                continue
            if error > 0:
                factor = min(growth, 0.9 * math.sqrt(time_tol / error))
        previous_rates = rates
        x, t, steps = x_new, t + dt, steps + 1
        times.append(t)
        dvs.append(delta_v(cell.y, I_mean * cell.y + w_new, I_mean, period))
        banded = not is_homogeneous(dvs[-1])
        counts.append(bands_at_half_maximum(cell.y, g_new, period)[0] if banded else 0)
        mus.append(float(tau_new.mean()))
        momenta.append(float(cell.weights @ w_new))
        if max(t0 * np.abs(rates[1]).max(), rho_b * np.abs(rates[0]).max()) < steady_tol:
            reached_steady = True
            break
        dt = min(dt * max(factor, 0.2), dt_max)
    w, tau, g = problem.split(x)
    I_nodes = problem.shear_rate_at_nodes(tau, g)
    profile = shear_profile(cell.y, I_mean * cell.y + w, I_nodes, float(tau.mean()), I_mean, period, l)
    return TransientRun(np.array(times), np.array(dvs), np.array(mus), np.array(momenta), np.array(counts),
                        profile, steps, iterations, np.array(residuals), reached_steady)


def fastest_growth_rate(flow: FlowCurve, I_mean: float, period: float, l: float, t0: float, rho_b: float) -> float:
    """max over the cell's modes k = 2 pi m/L of `inertial_growth_rate` (<= 0 if none grows)."""
    drive = float(instability_drive(flow, I_mean))
    unstable_modes = int(period * math.sqrt(max(drive, 0.0)) / (2.0 * math.pi * l)) + 1
    return max(inertial_growth_rate(flow, I_mean, l, 2.0 * math.pi * m / period, t0, rho_b)
               for m in range(1, unstable_modes + 1))


def _check_step(dt, dt_initial, t, iterations, residuals):
    if dt < 1e-6 * dt_initial:
        last = residuals[-1] if residuals else float("nan")
        raise ConvergenceError(
            f"transient: Newton failed or the step collapsed, dt = {dt:.2g} t_i at t = {t:.4g} after "
            f"{iterations} iterations (last residual {last:.3g}); try more elements or a smaller dt_initial")


def _implicit_euler_step(problem, x_old, dt, tol, max_newton, residuals):
    """Newton on one implicit Euler step: returns (x, iterations, converged); g >= 0 after each update."""
    x = x_old.copy()
    g_slice = slice(problem.n + problem.n0, None)
    R = problem.residual(x, x_old, dt)
    for iteration in range(1, max_newton + 1):
        step = splu(problem.jacobian(x, dt)).solve(-R)
        if not np.isfinite(step).all():
            return x_old, iteration, False
        x = x + step
        x[g_slice] = np.maximum(x[g_slice], 0.0)
        R = problem.residual(x, x_old, dt)
        size = float(np.abs(R).max())
        residuals.append(size)
        if not math.isfinite(size):
            return x_old, iteration, False
        if size < tol:
            return x, iteration, True
    return x_old, max_newton, False
