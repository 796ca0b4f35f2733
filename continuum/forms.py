"""Weak forms of the generalised dynamic fluidity model on a periodic cell (docs/equations.rst, C1 and C4).

Periodic test functions: every integration by parts drops its boundary terms.  Coefficients arrive
through `w`, evaluated at the quadrature points by the solvers: `mu_loc` and `dmu_loc` (the flow curve
and its slope at the local I), `mu` (the stress, a scalar or a field), `I`, `g`, `tau` (current iterate).
"""
from __future__ import annotations

from skfem import BilinearForm, LinearForm


@BilinearForm
def mass(u, v, _):
    """int u v dy."""
    return u * v


@BilinearForm
def gradient_penalty(u, v, _):
    """int u' v' dy: the l^2 g'' term of t0 dg/dt = l^2 g'' + (mu - mu_loc) g, once integrated by parts."""
    return u.grad[0] * v.grad[0]


@LinearForm
def friction_excess(v, w):
    """int (mu_loc(I) - mu) I v dy: the steady source, l^2 I'' = (mu_loc(I) - mu) I."""
    return (w["mu_loc"] - w["mu"]) * w["I"] * v


@BilinearForm
def friction_excess_tangent(u, v, w):
    """d/dI of friction_excess: int (mu_loc'(I) I + mu_loc(I) - mu) u v dy."""
    return (w["dmu_loc"] * w["I"] + w["mu_loc"] - w["mu"]) * u * v


@LinearForm
def shear_rate_load(v, w):
    """int I v dy: minus the derivative of friction_excess with respect to the scalar stress mu."""
    return w["I"] * v


@BilinearForm
def stress_divergence(u, v, _):
    """int tau v' dy with tau = u (P0) and v the velocity test function (P1), so that
    int rho_b dw/dt v + int tau v' = 0 is rho_b dw/dt = dtau/dy (linear in tau: also its own tangent)."""
    return u * v.grad[0]


@LinearForm
def kinematic_mismatch(v, w):
    """int (I_mean + w' - g tau) v dy: the shear rate equals fluidity times stress, gdot = g mu."""
    return (w["I_mean"] + w["w"].grad[0] - w["g"] * w["tau"]) * v


@BilinearForm
def velocity_gradient(u, v, _):
    """int u' v dy, with u the velocity (P1) and v the stress test function (P0)."""
    return u.grad[0] * v


@BilinearForm
def weighted_mass(u, v, w):
    """int c u v dy for a coefficient field c."""
    return w["c"] * u * v


@LinearForm
def fluidity_source(v, w):
    """int (tau - mu_loc(g tau)) g v dy: the friction-deficit source of the fluidity equation."""
    return (w["tau"] - w["mu_loc"]) * w["g"] * v
