"""The seed's pair contact law (dem.contact.contact_law, Hookean with constant f0: the family the kernel calls
by default) against hand values: sliding cap, action = reaction, elastic loops."""
import math

import numpy as np
import pytest

from dem.contact import APART, HOOKEAN_CONSTANT, ContactLaw, PairInputs, capped_spring, contact_law

K, KT, ALPHA, F0, MU = 1000.0, 500.0, 0.2, 0.0, 0.5


def contact(dx, dy, dvx=0.0, dvy=0.0, w_i=0.0, w_j=0.0, r_i=0.5, r_j=0.45, spring=0.0, dt=1e-3, f0=F0, mu=MU):
    pair = PairInputs(dx=dx, dy=dy, dvx=dvx, dvy=dvy, w_i=w_i, w_j=w_j, r_i=r_i, r_j=r_j, m_i=0.7, m_j=0.6,
                      spring=spring, bond=APART)
    return contact_law(pair, ContactLaw(dt=dt, k=K, kt=KT, alpha=ALPHA, f0=f0, mu_p=mu), HOOKEAN_CONSTANT)


def test_normal_force_by_hand():
    # overlap 0.01 along x, approaching at 0.2: F_N = k delta + xi * 0.2 - f0
    on, fx, fy, ft, li, lj, s = contact(0.94, 0.0, dvx=-0.2, f0=0.3)
    xi = 2.0 * math.sqrt(0.7 * 0.6 / 1.3 * K) * ALPHA
    assert on and fy == 0.0 and ft == 0.0
    assert fx == pytest.approx(K * 0.01 + xi * 0.2 - 0.3, rel=1e-12)
    assert (li, lj) == pytest.approx((0.5 - 0.005, 0.45 - 0.005))


def test_no_contact_drops_history():
    on, fx, fy, ft, li, lj, s = contact(0.96, 0.0, spring=0.01)
    assert not on and s == 0.0 and fx == fy == 0.0


def test_sliding_at_exactly_mu_k_delta():
    rng = np.random.default_rng(1)
    for _ in range(50):
        angle = rng.uniform(0, 2 * math.pi)
        dist = rng.uniform(0.9, 0.949)
        on, fx, fy, ft, li, lj, s = contact(dist * math.cos(angle), dist * math.sin(angle),
                                            dvx=rng.normal() * 5, dvy=rng.normal() * 5, spring=rng.normal() * 0.1,
                                            dt=0.1)
        overlap = 0.95 - dist
        assert abs(ft) == pytest.approx(MU * K * overlap, rel=1e-12)
        assert abs(KT * s) == pytest.approx(MU * K * overlap, rel=1e-12)


def test_below_the_cap_the_spring_is_elastic():
    # a back-and-forth slip returns the spring to zero: no work is dissipated below the cap
    s = 0.0
    for slip in [1e-4] * 10 + [-1e-4] * 10:
        s, ft = capped_spring(s, slip, 0.01, K, KT, MU)
    assert s == pytest.approx(0.0, abs=1e-15)
    # a loop that reaches the cap dissipates: the spring does not come back
    s = 0.0
    for slip in [1e-3] * 20 + [-1e-3] * 20:
        s, ft = capped_spring(s, slip, 0.01, K, KT, MU)
    assert s < -1e-3


def test_action_reaction_and_torques():
    """Force on j is -F; torques tau_i = -l_i F_T, tau_j = -l_j F_T with l_i + l_j = r, so the angular
    momentum about any point is conserved: (r_i - r_j) x F + tau_i + tau_j = 0."""
    rng = np.random.default_rng(2)
    for _ in range(50):
        angle = rng.uniform(0, 2 * math.pi)
        dist = rng.uniform(0.9, 0.949)
        dx, dy = dist * math.cos(angle), dist * math.sin(angle)
        on, fx, fy, ft, li, lj, s = contact(dx, dy, dvx=rng.normal(), dvy=rng.normal(), w_i=rng.normal(),
                                            w_j=rng.normal(), spring=rng.normal() * 1e-4)
        tau_i, tau_j = -li * ft, -lj * ft
        assert li + lj == pytest.approx(dist, rel=1e-12)
        assert tau_i / li == pytest.approx(tau_j / lj, rel=1e-12)
        assert dx * fy - dy * fx + tau_i + tau_j == pytest.approx(0.0, abs=1e-12 * (abs(fx) + abs(fy)))
        # the tangential part is along t = (-n_y, n_x)
        nx, ny = dx / dist, dy / dist
        assert -fx * ny + fy * nx == pytest.approx(ft, rel=1e-10, abs=1e-12)


def test_slip_rate_includes_rotation():
    # grain i above j (n = +y, t = -x), both spinning counter-clockwise: the contact points slip by
    # -(l_i w_i + l_j w_j) along t, so the spring grows by that times dt
    on, fx, fy, ft, li, lj, s = contact(0.0, 0.94, w_i=2.0, w_j=1.0, dt=1e-3, mu=10.0)
    assert s == pytest.approx(-(li * 2.0 + lj * 1.0) * 1e-3, rel=1e-12)
    assert ft == pytest.approx(-KT * s, rel=1e-12)


def test_elastic_normal_force_is_minus_gradient_of_energy():
    # U = k delta^2/2, delta = r_i + r_j - r: F_x = -dU/dx_i, by central differences
    h = 1e-7
    def energy(x):
        return 0.5 * K * (0.95 - math.hypot(x, 0.3)) ** 2
    on, fx, fy, ft, li, lj, s = contact(0.85, 0.3, dt=0.0)
    assert fx == pytest.approx(-(energy(0.85 + h) - energy(0.85 - h)) / (2 * h), rel=1e-6)
