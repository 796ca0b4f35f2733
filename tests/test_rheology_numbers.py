"""Dimensionless numbers, time scales and conversions (ESI section 2)."""
import math

import numpy as np
import pytest

from rheology import numbers as nb


def test_round_trip_and_time_scale_identities():
    P, d, rho = 2.5, 1.3, 0.7
    I, C, K = 0.05, 12.0, 1e-3
    phys = nb.physical_parameters(I, C, K, P=P, d=d, rho=rho)
    assert nb.dimensionless_numbers(phys.shear_rate, phys.f0, phys.k, P=P, d=d, rho=rho) == pytest.approx((I, C, K))
    t_i = nb.inertial_time(P, d, rho)
    t_k = nb.stiffness_time(phys.k, d, rho)
    t_g = nb.shear_time(phys.shear_rate)
    t_c = nb.cohesion_time(phys.f0, d, rho)
    assert I == pytest.approx(t_i / t_g)
    assert C == pytest.approx((t_i / t_c) ** 2)
    assert K == pytest.approx((t_k / t_i) ** 2)
    W = nb.cohesion_energy_number(I, C, K)
    assert W == pytest.approx(t_k * t_g / t_c**2)
    # W does not depend on P: f0/(gdot d^(5/2) sqrt(rho k))
    assert W == pytest.approx(phys.f0 / (phys.shear_rate * d**2.5 * math.sqrt(rho * phys.k)))


def test_dissipation_coefficient_gives_restitution():
    for e in (0.1, 0.5, 0.9):
        alpha = nb.dissipation_coefficient(e)
        # damped oscillator: e = exp(-pi alpha/sqrt(1 - alpha^2))
        assert math.exp(-math.pi * alpha / math.sqrt(1 - alpha**2)) == pytest.approx(e, rel=1e-12)
    assert nb.dissipation_coefficient(1.0) == 0.0
    with pytest.raises(ValueError, match=r"e = 0.0 is out of range; allowed: e in \(0.0, 1.0\]"):
        nb.dissipation_coefficient(0.0)


def test_grain_mass_and_collision_time():
    assert nb.grain_mass(1.0) == pytest.approx(math.pi / 4)
    assert nb.collision_time(nb.grain_mass(1.0), 1000.0) == pytest.approx(math.sqrt(math.pi / 4 / 1000.0))
    np.testing.assert_allclose(nb.grain_mass(np.array([0.8, 1.2])), math.pi / 4 * np.array([0.64, 1.44]))


@pytest.mark.parametrize("call,match", [
    (lambda: nb.physical_parameters(0.0, 1.0, 1e-3), "I = 0.0"),
    (lambda: nb.physical_parameters(0.1, -1.0, 1e-3), "C = -1.0"),
    (lambda: nb.physical_parameters(0.1, 1.0, -1e-3), "K = -0.001"),
    (lambda: nb.inertial_number(0.1, P=0.0), "P = 0.0"),
])
def test_bad_inputs(call, match):
    with pytest.raises(ValueError, match=match):
        call()


@pytest.mark.parametrize("call, name", [
    (lambda: nb.cohesion_energy_number(0.1, 1.0, -1e-3), "K"),
    (lambda: nb.cohesion_energy_number(0.0, 1.0, 1e-3), "I"),
    (lambda: nb.dmt_energy_number(0.1, -1.0, 1e-3), "C"),
    (lambda: nb.dmt_energy_number(0.1, 1.0, np.nan), "K"),
    (lambda: nb.capillary_energy_number(0.1, 1.0, 0.0), "rupture"),
    (lambda: nb.capillary_energy_number(-0.1, 1.0, 0.1), "I"),
])
def test_energy_numbers_refuse_values_outside_their_domain(call, name):
    # a negative softness or a zero rupture distance would give NaN or inf silently
    with pytest.raises(ValueError, match=rf"^{name} (= |contains)"):
        call()
