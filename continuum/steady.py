"""Steady states of the inertia-free fluidity model in a Lees-Edwards cell (docs/equations.rst, C4, model B).

At steady state, inertia-free, the stress mu is one scalar and g = I/mu, so the fluidity equation
t0 dg/dt = l^2 g'' + (mu - mu_loc(I)) g becomes, for the periodic shear rate I(y) with imposed mean,

    l^2 I'' = (mu_loc(I) - mu) I,        (1/L) int I dy = I_mean,                            (5.B)

with mu the Lagrange multiplier of the mean-shear-rate constraint.  Weak form, for all periodic phi:

    int l^2 I' phi' + int (mu_loc(I) - mu) I phi (+ int t0 (I - I_old)/dt phi) = 0,   int I = L I_mean.

It is solved by pseudo-transient continuation: implicit Euler steps in a pseudo-time, each solved by
Newton on (I, mu), with dt growing as the steps converge; dt -> inf is Newton on (5.B) itself.  Starting
points: "band" (a tanh band at the equal-area plateaus, of lever-rule width), "noise" (the homogeneous
state plus a seeded perturbation, followed in time like a DEM start-up; dt is then kept below 1/(2 s) of
the fastest growing mode while the flow is near homogeneous, so that implicit Euler cannot damp the
instability), or "auto" (band if the homogeneous state is linearly unstable, noise otherwise; if the band
seed collapses to the unstable homogeneous root or does not converge, the noise start is run after it,
and `SteadyState.start` says so).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from rheology.domain import check_positive

from .cell import LeesEdwardsCell
from .convergence import ConvergenceError
from .flow_curve import FlowCurve
from .forms import friction_excess, friction_excess_tangent, gradient_penalty, mass, shear_rate_load
from .profile import ShearProfile, shear_profile
from .selection import Binodal, equal_area_stress, lever_fraction
from .stability import critical_period, growth_rate

logger = logging.getLogger(__name__)

STARTS = ("auto", "band", "noise")
DEFAULT_LENGTH = 0.5  # l = A d with A = 0.5 (docs/equations.rst, C1: A = 0.48 for glass beads, 0.5 in the NGF sandbox)
MIN_ELEMENTS, MAX_ELEMENTS = 400, 20000


@dataclass(frozen=True)
class SteadyState:
    """A converged steady state: its profile and how the solve got there.

    profile : the ShearProfile (profile.mu is the selected stress)
    iterations : Newton iterations in total;  residuals : steady residual max|R_i|/int phi_i after each
    pseudo_steps : implicit-Euler pseudo-time steps;  start : the starting point actually used
    binodal : the equal-area prediction (None for a monotonic flow curve)
    critical_period : L_c of the homogeneous state;  unstable : L > L_c
    """

    profile: ShearProfile
    iterations: int
    residuals: np.ndarray
    pseudo_steps: int
    start: str
    binodal: Binodal | None
    critical_period: float
    unstable: bool


class _SteadyProblem:
    """Residual and Jacobian of (5.B) on one cell; matrices that do not change are assembled once."""

    def __init__(self, flow, cell, I_mean, l, t0):
        self.flow, self.cell, self.I_mean, self.t0 = flow, cell, I_mean, t0
        self.diffusion = (l * l) * gradient_penalty.assemble(cell.basis)
        self.mass = mass.assemble(cell.basis)

    def residual(self, I, mu, I_old=None, dt=math.inf):
        """(R, c): the nodal residual of the fluidity equation and the constraint mismatch."""
        R, c, _steady = self.residual_and_steady(I, mu, I_old, dt)
        return R, c

    def residual_and_steady(self, I, mu, I_old=None, dt=math.inf):
        """(R, c, s): the residual of the implicit Euler step, and s = max|R_i|/int phi_i of the steady
        equations (dt = inf) at the same (I, mu), from one assembly of the friction term."""
        Iq = self.cell.basis.interpolate(I)
        source = friction_excess.assemble(self.cell.basis, mu_loc=self.flow.mu(np.asarray(Iq)), mu=mu, I=Iq)
        R = self.diffusion @ I + source
        c = self.cell.mean(I) - self.I_mean
        steady = self.size(R, c)
        if math.isfinite(dt):
            R = R + (self.t0 / dt) * (self.mass @ (I - I_old))
        return R, c, steady

    def size(self, R, c):
        """max |R_i| / int phi_i (a pointwise residual of l^2 I'' - (mu_loc - mu) I) and |c|."""
        return max(float(np.abs(R / self.cell.weights).max()), abs(c))

    def jacobian(self, I, mu, dt=math.inf):
        """[[l^2 K + M[mu_loc'(I) I + mu_loc(I) - mu] (+ t0/dt M), -int I phi], [int phi / L, 0]]."""
        Iq = self.cell.basis.interpolate(I)
        I_values = np.asarray(Iq)
        tangent = friction_excess_tangent.assemble(self.cell.basis, mu_loc=self.flow.mu(I_values),
                                                   dmu_loc=self.flow.dmu_dI(I_values), mu=mu, I=Iq)
        A = self.diffusion + tangent
        if math.isfinite(dt):
            A = A + (self.t0 / dt) * self.mass
        column = -shear_rate_load.assemble(self.cell.basis, I=Iq)
        return self._bordered(A, column)

    def _bordered(self, A, column):
        """The (n + 1)-square CSC matrix [[A, column], [int phi / L, 0]], built from A's COO entries and
        the border in the order scipy.sparse.bmat concatenates them (so the same matrix, entry for entry)."""
        A = A.tocoo()
        n = A.shape[0]
        row = self.cell.weights / self.cell.period
        down, across = np.flatnonzero(column), np.flatnonzero(row)  # bmat stores no zeros of the border
        rows = np.concatenate([A.row, down, np.full(across.size, n)])
        cols = np.concatenate([A.col, np.full(down.size, n), across])
        data = np.concatenate([A.data, column[down], row[across]])
        return sp.csc_matrix((data, (rows, cols)), shape=(n + 1, n + 1))


def _newton(problem, I, mu, I_old, dt, tol, max_newton, residuals):
    """Newton on one implicit Euler step (dt = inf: the steady equations).  I >= 0 after each update.

    Returns (I, mu, iterations, converged); appends the steady residual after each iteration (so that,
    converged, residuals[-1] is the steady residual of the returned state).
    """
    R, c = problem.residual(I, mu, I_old, dt)
    for iteration in range(1, max_newton + 1):
        step = spsolve(problem.jacobian(I, mu, dt), -np.append(R, c))
        if not np.isfinite(step).all():
            return I, mu, iteration, False
        I = np.maximum(I + step[:-1], 0.0)
        mu = mu + step[-1]
        R, c, steady = problem.residual_and_steady(I, mu, I_old, dt)
        residuals.append(steady)
        if problem.size(R, c) < tol:
            return I, mu, iteration, True
    return I, mu, max_newton, False


def mesh_spacing_bound(flow: FlowCurve, binodal: Binodal | None, l: float) -> float:
    """h_max = min(l, l/sqrt(mu_loc(0) - mu*), l/sqrt(I_hi mu_loc'(I_hi)))/5 (docs/equations.rst, C4).

    Five elements across the narrowest of the regularisation length, the solid creep length and the
    flowing-side interface width; just l/5 for a monotonic flow curve.
    """
    check_positive("l", l)
    lengths = [l]
    if binodal is not None:
        lengths.append(l / math.sqrt(max(float(flow.mu(0.0)) - binodal.mu, 1e-300)))
        lengths.append(l / math.sqrt(max(float(binodal.I_hi * flow.dmu_dI(binodal.I_hi)), 1e-300)))
    return min(lengths) / 5.0


def element_count(flow: FlowCurve, period: float, l: float, binodal: Binodal | None = None) -> int:
    """P1 elements over one period so that h <= mesh_spacing_bound, within [MIN_ELEMENTS, MAX_ELEMENTS].

    `binodal` defaults to the equal-area prediction of `flow` (None where the rule is not available).
    """
    check_positive("period", period)
    if binodal is None:
        try:
            binodal = equal_area_stress(flow)
        except ValueError:  # monotonic law, or the search left the law's domain: bound by l alone
            binodal = None
    return min(max(MIN_ELEMENTS, math.ceil(period / mesh_spacing_bound(flow, binodal, l))), MAX_ELEMENTS)


def band_seed(cell: LeesEdwardsCell, flow: FlowCurve, binodal: Binodal, I_mean: float, l: float,
              centre: float = 0.0) -> np.ndarray:
    """One tanh band of width f L at I_hi, centred at y = centre, on I_lo elsewhere (lever rule, rule 1.3)."""
    f = lever_fraction(I_mean, binodal.I_lo, binodal.I_hi)
    if not 0.0 < f < 1.0:
        raise ValueError(f"I = {I_mean:g} is out of range for a band; allowed: the binodal "
                         f"{binodal.I_lo:g} < I < {binodal.I_hi:g} of this flow curve")
    slope = max(float(binodal.I_hi * flow.dmu_dI(binodal.I_hi)), 1e-12)
    width = max(l / math.sqrt(slope), 2.0 * cell.spacing)
    half = 0.5 * f * cell.period
    y = (cell.y - centre + 0.5 * cell.period) % cell.period - 0.5 * cell.period  # periodic distance
    shape = 0.5 * (np.tanh((y + half) / width) - np.tanh((y - half) / width))
    return binodal.I_lo + (binodal.I_hi - binodal.I_lo) * shape


def noise_seed(cell: LeesEdwardsCell, I_mean: float, perturbation: float, seed: int) -> np.ndarray:
    """I_mean (1 + perturbation xi), xi uniform in [-1, 1) from numpy's default_rng(seed), mean kept."""
    xi = np.random.default_rng(seed).uniform(-1.0, 1.0, cell.y.size)
    xi -= xi.mean()
    return I_mean * (1.0 + perturbation * xi)


def solve_steady(flow: FlowCurve, I_mean: float, period: float, l: float, *, n_elements: int = 800,
                 start: str = "auto", t0: float = 1.0, tol: float = 1e-10, max_steps: int = 2000,
                 max_newton: int = 12, perturbation: float = 1e-3, seed: int = 0,
                 band_centre: float = 0.0) -> SteadyState:
    """Steady shear profile of the Lees-Edwards cell of period L = `period` (= the cell height H).

    Parameters
    ----------
    flow : FlowCurve
        The local flow curve mu_loc(I) at the run's C and K.
    I_mean : float
        Imposed mean inertial number.
    period : float
        The cell period L (= the DEM cell height H), in d.
    l : float
        Regularisation length (= A d).
    n_elements : int
        P1 elements over one period.
    start : {"auto", "band", "noise"}
        The starting point (module docstring).
    t0 : float
        Fluidity relaxation time (the pseudo-time unit).
    tol : float
        Tolerance on the pointwise steady residual.
    max_steps, max_newton : int
        Pseudo-time steps, and Newton iterations per step, at most.
    perturbation, seed : float, int
        The seeded noise of the "noise" start.
    band_centre : float
        Where the "band" start puts its band (the band position is a neutral mode).

    Returns
    -------
    SteadyState
        The profile and how the solve got there.

    Raises
    ------
    ConvergenceError
        If max_steps pseudo-time steps do not reach tol, or dt collapses.

    Examples
    --------
    >>> from continuum import example_flow_curve
    >>> state = solve_steady(example_flow_curve(), 0.04, 80.0, 1.0, n_elements=800)
    >>> state.profile.banded, round(state.profile.mu, 3)
    (True, 0.423)
    """
    check_positive("I_mean", I_mean)
    check_positive("period", period)
    check_positive("l", l)
    check_positive("t0", t0)
    check_positive("tol", tol)
    check_positive("perturbation", perturbation)
    if start not in STARTS:
        raise ValueError(f"start = {start!r} is not allowed; allowed: {', '.join(STARTS)}")
    I_mean, period, l = float(I_mean), float(period), float(l)
    cell = LeesEdwardsCell(period, n_elements)
    try:
        binodal = equal_area_stress(flow)
        no_band = f"{flow.label} is monotonic" if binodal is None else ""
    except ValueError as exc:  # weakening, but no coexisting flowing branch below I_top
        binodal, no_band = None, str(exc)
    L_c = critical_period(flow, I_mean, l)
    unstable = period > L_c
    requested = start
    if start == "auto":
        start = "band" if unstable and binodal is not None else "noise"
    problem = _SteadyProblem(flow, cell, I_mean, l, t0)
    residuals: list[float] = []
    steps = iterations = 0
    if start == "band":
        if binodal is None:
            raise ValueError(f"start = 'band' needs a shear-weakening flow curve with a binodal; {no_band}")
        seed_profile = band_seed(cell, flow, binodal, I_mean, l, band_centre)
        try:
            I, mu, steps, iterations = _continuation(problem, seed_profile, binodal.mu, math.inf, 10.0 * t0,
                                                     tol, max_steps, max_newton, residuals)
        except ConvergenceError:
            if requested != "auto":
                raise
            logger.info("steady solve of %s at I = %g: the band start did not converge; starting from noise",
                        flow.label, I_mean)
            start = "noise"  # auto: follow the instability from noise instead
        else:
            if unstable and (I.max() - I.min()) / I_mean < 1e-6:  # fell on the unstable homogeneous root
                logger.info("steady solve of %s at I = %g: the band start fell on the unstable homogeneous "
                            "root; starting from noise", flow.label, I_mean)
                start = "noise"
    if start == "noise":
        fastest = float(growth_rate(flow, I_mean, l, 2.0 * math.pi / period, t0))
        dt_cap = 0.5 / fastest if fastest > 0 else math.inf
        I, mu, more_steps, more_iterations = _continuation(
            problem, noise_seed(cell, I_mean, perturbation, seed), float(flow.mu(I_mean)), dt_cap,
            min(t0, dt_cap), tol, max_steps, max_newton, residuals)
        steps, iterations = steps + more_steps, iterations + more_iterations
    profile = shear_profile(cell.y, cell.velocity(I, I_mean), I, mu, I_mean, period, l)
    return SteadyState(profile, iterations, np.array(residuals), steps, start, binodal, L_c, unstable)


def _continuation(problem, I, mu, dt_cap, dt, tol, max_steps, max_newton, residuals):
    """Pseudo-transient continuation from (I, mu): returns (I, mu, steps, Newton iterations).

    dt_cap applies while the flow is near homogeneous (max I - min I < I_mean); dt grows x10 after a step
    of <= 3 Newton iterations, x2 otherwise, becomes inf (plain Newton) past 1e12 t0, and is quartered
    when Newton fails.
    """
    iterations = 0
    for step in range(1, max_steps + 1):
        near_homogeneous = (I.max() - I.min()) < problem.I_mean
        dt = min(dt, dt_cap if near_homogeneous else math.inf)
        if dt > 1e12 * problem.t0:
            dt = math.inf
        I_new, mu_new, used, converged = _newton(problem, I, mu, I, dt, tol, max_newton, residuals)
        iterations += used
        if not converged:
            if math.isinf(dt):
                dt = 1e6 * problem.t0
            dt *= 0.25
            if dt < 1e-8 * problem.t0:
                raise ConvergenceError(
                    f"steady solve: pseudo-time step collapsed to {dt:.2g} t0 after {iterations} Newton "
                    f"iterations (last residual {residuals[-1] if residuals else float('nan'):.3g}); "
                    "try more elements or the 'noise' start")
            continue
        I, mu = I_new, mu_new
        if residuals[-1] < tol:  # the steady residual of (I, mu), appended by _newton
            return I, mu, step, iterations
        dt = dt * (10.0 if used <= 3 else 2.0) if math.isfinite(dt) else dt
    raise ConvergenceError(
        f"steady solve did not converge in {max_steps} pseudo-time steps ({iterations} Newton iterations, "
        f"last residual {residuals[-1]:.3g} > tol = {tol:g}); raise max_steps or try another start")
