"""The Lees-Edwards plane-shear cell as a periodic 1D finite-element mesh through its height.

One period of the DEM cell is its height H: the continuum period is L = H (the DEM's default cell is
about 100 d tall), with y in [-L/2, L/2) measured from the cell centre.  Lees-Edwards boundaries make every
field periodic in y except the velocity, which jumps by gdot L across one period (seed ESI section 1,
v_b = +-gdot H/2).  Following docs/equations.rst, C5, the velocity is written

    v(y) = I_mean y + w(y),     w periodic,                          (reduced units: gdot = I_mean)

so that v(L/2) - v(-L/2) = I_mean L holds exactly and the local shear rate is I(y) = I_mean + w'(y).
The mesh is a periodic `MeshLine1DG.init_tensor(..., periodic=[0])`; `skfem.mpc` is *not* used, since it
gives wrong periodic and jump solutions in scikit-fem 12 (as found when this module was written).
"""
from __future__ import annotations

import numpy as np
from skfem import Basis, ElementLineP0, ElementLineP1, LinearForm, MeshLine1DG

from rheology.domain import check_positive


@LinearForm
def unit_load(v, _):
    """int v dy: the weights that turn nodal values into integrals over the period."""
    return v


class LeesEdwardsCell:
    """A periodic mesh of n_elements equal P1 elements over one period L of a Lees-Edwards cell.

    Attributes: period (L = H), n_elements, spacing h = L/n, mesh, basis (P1, one dof per node, the merged
    end node at y = +L/2), basis_p0 (piecewise constant on the same quadrature), y (node positions in dof
    order: uniform, ascending, covering one period), weights (int phi_i dy).
    """

    def __init__(self, period, n_elements):
        check_positive("period", period)
        if int(n_elements) != n_elements or n_elements < 8:
            raise ValueError(f"n_elements = {n_elements} is out of range; allowed: an integer >= 8")
        self.period = float(period)
        self.n_elements = int(n_elements)
        self.spacing = self.period / self.n_elements
        nodes = np.linspace(-0.5 * self.period, 0.5 * self.period, self.n_elements + 1)
        self.mesh = MeshLine1DG.init_tensor(nodes, periodic=[0])
        self.basis = Basis(self.mesh, ElementLineP1())
        self.basis_p0 = self.basis.with_element(ElementLineP0())
        self.y = self.basis.doflocs[0].copy()
        if not np.all(np.diff(self.y) > 0):
            raise RuntimeError("periodic P1 dofs are expected in ascending order of y")
        self.weights = unit_load.assemble(self.basis)

    def mean(self, nodal: np.ndarray) -> float:
        """(1/L) int u dy of a P1 field given by its nodal values."""
        return float(self.weights @ nodal) / self.period

    def velocity(self, shear_rate_nodal: np.ndarray, mean_shear_rate: float) -> np.ndarray:
        """v = I_mean y + w at the nodes, from a P1 shear-rate field I(y) with w' = I - I_mean.

        w is the exact integral of the piecewise-linear I (the trapezoid rule between nodes), with its
        mean removed: zero total momentum in the Lees-Edwards frame, as in the DEM.
        """
        excess = np.asarray(shear_rate_nodal, dtype=float) - mean_shear_rate
        rolled = np.roll(excess, 1)  # node j-1, wrapping the period
        w = np.cumsum(0.5 * self.spacing * (excess + rolled))
        w -= self.mean(w)
        return mean_shear_rate * self.y + w
