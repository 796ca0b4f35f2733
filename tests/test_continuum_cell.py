"""Periodic wiring of the Lees-Edwards cell: manufactured periodic problems, the velocity jump, the metric."""
import math
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve
from skfem import BilinearForm, LinearForm

import continuum
from continuum.cell import LeesEdwardsCell
from continuum.forms import gradient_penalty, mass
from rheology.homogeneity import delta_v


def _helmholtz_error(n, period=20.0):
    """Max nodal error of -u'' + u = f on the periodic cell, u = cos(2 pi y/L) + 0.5 sin(4 pi y/L + 1)."""
    cell = LeesEdwardsCell(period, n)
    k1, k2 = 2 * math.pi / period, 4 * math.pi / period

    def exact(y):
        return np.cos(k1 * y) + 0.5 * np.sin(k2 * y + 1.0)

    @LinearForm
    def load(v, w):
        y = w.x[0]
        return ((1 + k1**2) * np.cos(k1 * y) + 0.5 * (1 + k2**2) * np.sin(k2 * y + 1.0)) * v

    A = gradient_penalty.assemble(cell.basis) + mass.assemble(cell.basis)
    u = spsolve(A.tocsc(), load.assemble(cell.basis))
    return np.abs(u - exact(cell.y)).max()


def test_manufactured_periodic_problem_to_1e6_with_second_order_convergence():
    errors = [_helmholtz_error(n) for n in (250, 500, 1000, 4000)]
    assert errors[-1] < 1e-6
    rate = np.polyfit(np.log([250, 500, 1000]), np.log(errors[:3]), 1)[0]
    assert -2.1 < rate < -1.9


def test_velocity_jump_and_uniform_stress_with_variable_viscosity():
    """(eta v')' = 0 with v = I y + w, w periodic: tau = eta v' = L I / int 1/eta, v jumps by I L."""
    L, I_mean, n = 30.0, 0.07, 300
    cell = LeesEdwardsCell(L, n)
    quadrature_y = np.asarray(cell.basis.global_coordinates())[0]  # (elements, points)
    midpoints = quadrature_y.mean(axis=1)
    eta_elem = 1.0 + 0.6 * np.sin(2 * math.pi * midpoints / L) + 0.3 * np.cos(6 * math.pi * midpoints / L)
    eta = np.repeat(eta_elem[:, None], quadrature_y.shape[1], axis=1)  # piecewise constant

    @BilinearForm
    def viscous(u, v, w):
        return w["eta"] * u.grad[0] * v.grad[0]

    @LinearForm
    def imposed_shear(v, w):
        return -w["eta"] * I_mean * v.grad[0]

    A = viscous.assemble(cell.basis, eta=eta)
    b = imposed_shear.assemble(cell.basis, eta=eta)
    K = sp.bmat([[A, cell.weights[:, None]], [cell.weights[None, :], None]], format="csc")
    w = spsolve(K, np.append(b, 0.0))[:-1]
    dofs = cell.basis.element_dofs
    shear = I_mean + (w[dofs[1]] - w[dofs[0]]) / cell.spacing
    exact_tau = L * I_mean / np.sum(cell.spacing / eta_elem)
    assert np.abs(eta_elem * shear - exact_tau).max() < 1e-10
    # the jump: v' summed over every element of the period, the wrapped one included, gives I L
    assert abs(np.sum(shear * cell.spacing) - I_mean * L) < 1e-10
    assert abs(cell.weights @ w) < 1e-12


def _sharp_band(cell, y0, width, I_mean):
    inside = ((cell.y - y0 + 0.5 * cell.period) % cell.period - 0.5 * cell.period)
    I = np.where(np.abs(inside) < 0.5 * width, I_mean * cell.period / width, 0.0)
    return I * I_mean / cell.mean(I)


@pytest.mark.parametrize("y0", [0.0, 7.3, -19.0, 24.9])
def test_metric_of_a_band_is_one_minus_its_fraction_wherever_it_sits(y0):
    cell = LeesEdwardsCell(50.0, 5000)
    I = _sharp_band(cell, y0, 10.0, 0.02)
    dv = delta_v(cell.y, cell.velocity(I, 0.02), 0.02, cell.period)
    assert dv == pytest.approx(1 - 10.0 / 50.0, abs=2e-3)


def test_metric_of_prescribed_profiles():
    cell = LeesEdwardsCell(40.0, 4000)
    I_mean = 0.05
    assert delta_v(cell.y, cell.velocity(np.full(cell.y.size, I_mean), I_mean), I_mean, 40.0) < 1e-12
    eps = 0.2
    sinus = I_mean * (1 + eps * np.cos(2 * math.pi * cell.y / 40.0))
    assert delta_v(cell.y, cell.velocity(sinus, I_mean), I_mean, 40.0) == pytest.approx(
        math.sqrt(3 / (2 * math.pi**2)) * eps, rel=1e-5)
    # two rigid blocks: all the shear in one element
    blocks = np.zeros(cell.y.size)
    blocks[0] = 1.0
    blocks *= I_mean / cell.mean(blocks)
    assert delta_v(cell.y, cell.velocity(blocks, I_mean), I_mean, 40.0) == pytest.approx(1.0, abs=1e-3)


def test_velocity_has_zero_mean_momentum_and_the_imposed_jump():
    cell = LeesEdwardsCell(20.0, 200)
    I = 0.03 * (1 + 0.5 * np.sin(2 * math.pi * cell.y / 20.0) ** 3)
    I *= 0.03 / cell.mean(I)
    w = cell.velocity(I, 0.03) - 0.03 * cell.y
    assert abs(cell.weights @ w) < 1e-12
    assert abs(w[-1] - (w[0] - 0.5 * cell.spacing * (I[0] + I[-1] - 0.06))) < 1e-12  # w periodic across the wrap


def test_periodicity_is_not_imposed_with_skfem_mpc():
    """skfem.mpc gives wrong periodic solutions in scikit-fem 12 (continuum.md section 3)."""
    source = "\n".join(p.read_text() for p in Path(continuum.__file__).parent.glob("*.py"))
    assert "MeshLine1DG.init_tensor" in source
    assert not re.search(r"\bmpc\s*\(|import[^\n]*\bmpc\b|\.mpc\b[^`]", source)


def test_bad_cell_sizes_raise():
    with pytest.raises(ValueError, match="period"):
        LeesEdwardsCell(-1.0, 100)
    with pytest.raises(ValueError, match="n_elements"):
        LeesEdwardsCell(10.0, 3)
