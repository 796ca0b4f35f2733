"""Hertz contacts (dem.contact, docs/equations.rst D8) against analytic two-grain results.

Head-on collision of two equal disks (d = 1, so R* = 1/4 and m* = m/2 = pi/8) under F = k_H delta^(3/2),
k_H = (4/3) E* R*^(1/2): energy conservation gives the undamped contact time

    t_H = 2 (delta_max/v) int_0^1 dx/(1 - x^(5/2))^(1/2) = (4/5) B(2/5, 1/2) (delta_max/v),
    delta_max = (5 m* v^2/(4 k_H))^(2/5),   i.e.  t_H = c (m*^2/(R* E*^2 v))^(1/5),  c = 2.868,

computed here from the Beta function (not from the code).  The dashpot xi = 5^(1/2) alpha(e) (m* k_H)^(1/2)
delta^(1/4) makes the scaled equation of motion free of the impact speed, so a collision restitutes the same
e at every speed; the constant 5^(1/2) is checked by an independent ODE integration (scipy).  With a constant
adhesion f0 (DMT) a pair settles at k_H delta_eq^(3/2) = f0, stores w0 = (2/5) f0 delta_eq there, and needs
the kinetic energy (3/5) f0 delta_eq (the depth of its potential well) to come apart.
"""
import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import beta

from dem import ShearParams, advance, build_pair_list, new_state
from dem.contact import ContactFamily, ContactLaw, PairInputs, contact_law
from dem.observables import elastic_energy, velocities
from rheology.numbers import dissipation_coefficient

E_STAR = 1000.0
M_STAR = math.pi / 8
R_STAR = 0.25
K_H = 4.0 / 3.0 * E_STAR * math.sqrt(R_STAR)


def hertz_time(v):
    """t_H from delta_max and the Beta-function integral (energy conservation of m* x'' = -k_H x^(3/2))."""
    delta_max = (5.0 * M_STAR * v**2 / (4.0 * K_H)) ** 0.4
    return 0.8 * beta(0.4, 0.5) * delta_max / v


def pair_params(e=0.5, f0=0.0, mu_p=0.0, dt_factor=1.0):
    params = ShearParams(n_grains=2, shear_rate=0.0, f0=f0, k=4.0 / 3.0 * E_STAR, restitution=e, mu_p=mu_p,
                         polydispersity=0.0, width=10.0, eta_b=math.inf, contact="hertz")
    return dataclasses.replace(params, dt=params.dt * dt_factor)


def collide(params, speed, phase):
    """Grains approach at `speed`; contact starts `phase` of a step after a step boundary.  Returns
    (restitution, contact time) with the contact's start and end interpolated between steps."""
    gap = (1.0 - phase) * speed * params.dt + 2.0 * speed * params.dt
    state = new_state(np.ones(2), [[3.0, 5.0], [4.0 + gap, 5.0]], [[speed / 2, 0.0], [-speed / 2, 0.0]],
                      10.0, 10.0, dt=params.dt)
    build_pair_list(state, params)
    nsteps = int(2.0 * hertz_time(speed) / params.dt) + 10
    gaps = np.empty(nsteps)
    for s in range(nsteps):
        advance(state, params, 1)
        gaps[s] = state.gear_pos[1, 0, 0] - state.gear_pos[0, 0, 0] - 1.0
    v = velocities(state, params)
    inside = np.flatnonzero(gaps < 0)
    a, b = inside[0], inside[-1]
    assert b + 1 < nsteps and gaps[b + 1] > 0                    # the collision ended within the steps
    start = a - 1 + gaps[a - 1] / (gaps[a - 1] - gaps[a])
    end = b + gaps[b] / (gaps[b] - gaps[b + 1])
    return (v[1, 0] - v[0, 0]) / speed, (end - start) * params.dt


SPEEDS = [0.01, 0.3, 3.0]      # 2.5 decades of impact speed: peak overlaps 2e-4 d to 2e-2 d
PHASES = np.linspace(0.0, 1.0, 6, endpoint=False) + 0.05


def test_the_hertz_constant_is_2_87():
    """The constant of t_H = c (m*^2/(R* E*^2 v))^(1/5) (LIGGGHTS' 'Hertz time' quotes 2.87)."""
    c = hertz_time(1.0) / (M_STAR**2 / (R_STAR * E_STAR**2)) ** 0.2
    assert c == pytest.approx(2.868, abs=5e-4)


@pytest.mark.parametrize("speed", SPEEDS)
def test_undamped_collision_time_follows_hertz(one_thread, speed):
    e, duration = collide(pair_params(e=1.0), speed, 0.3)
    assert duration / hertz_time(speed) == pytest.approx(1.0, abs=2e-3)    # measured: 1e-4
    assert e == pytest.approx(1.0, abs=2e-3)


@pytest.mark.parametrize("e", [0.3, 0.5, 0.9])
def test_restitution_holds_across_impact_speeds(one_thread, e):
    """Tolerance: the mean over onset phases within 0.5 % of e, each collision within 2 %, at every speed
    (the dashpot force jumps at onset and exit, so one collision is first order in dt, as for Hooke)."""
    for speed in SPEEDS:
        found = np.array([collide(pair_params(e=e), speed, ph)[0] for ph in PHASES])
        assert abs(found.mean() / e - 1.0) < 5e-3, (speed, found)
        assert np.all(np.abs(found / e - 1.0) < 2e-2), (speed, found)


@pytest.mark.parametrize("e", [0.2, 0.5, 0.8])
def test_the_dashpot_constant_gives_e_exactly(e):
    """The ODE m* x'' = -k_H x^(3/2) - 5^(1/2) alpha(e) (m* k_H)^(1/2) x^(1/4) x', integrated to 1e-10 by
    scipy (no DEM code), restitutes e at two speeds a factor 10^3 apart; a factor 2 instead of 5^(1/2)
    (the Hookean dashpot) would not."""
    def restitution(v, factor):
        xi = factor * dissipation_coefficient(e) * math.sqrt(M_STAR * K_H)
        def rhs(t, y):
            x = max(y[0], 0.0)
            return [y[1], (-K_H * x**1.5 - xi * x**0.25 * y[1]) / M_STAR]
        def exit(t, y):
            return y[0]
        exit.terminal, exit.direction = True, -1
        out = solve_ivp(rhs, (0.0, 50.0 * hertz_time(v)), [1e-14 * v, v], events=exit, rtol=1e-11, atol=1e-16,
                        method="DOP853")
        return -out.y_events[0][0][1] / v
    for v in (0.003, 3.0):
        assert restitution(v, math.sqrt(5.0)) == pytest.approx(e, rel=1e-6)
    assert abs(restitution(0.3, 2.0) / e - 1.0) > 0.02


def test_tangential_spring_is_half_the_normal_stiffness_and_capped_at_mu_f_elastic():
    r_i, r_j = 0.5, 0.4
    reach, r_eff = r_i + r_j, r_i * r_j / (r_i + r_j)
    k, kt, mu = 4.0 / 3.0 * E_STAR, E_STAR, 0.5
    overlap = 0.004
    a = math.sqrt(r_eff * overlap)
    f_elastic = k * a * overlap                       # (4/3) E* R*^(1/2) delta^(3/2)
    s_n = 2.0 * E_STAR * a                            # dF^e/ddelta
    args = (0.0, 0.0, r_i, r_j, 1.0, 0.8)
    bond, fx, fy, ft, li, lj, s = contact_law(PairInputs(reach - overlap, 0.0, 0.0, 0.0, *args, 1e-6, 1),
                                              ContactLaw(0.0, k, kt, 0.0, 0.0, mu), ContactFamily(1.0, 0.0))
    assert bond == 1 and fx == pytest.approx(f_elastic, rel=1e-12)
    assert ft == pytest.approx(-0.5 * s_n * 1e-6, rel=1e-12)      # k_t = S_n/2 below the cap
    bond, fx, fy, ft, li, lj, s = contact_law(PairInputs(reach - overlap, 0.0, 0.0, 0.0, *args, 1.0, 1),
                                              ContactLaw(0.0, k, kt, 0.0, 0.0, mu), ContactFamily(1.0, 0.0))
    assert abs(ft) == pytest.approx(mu * f_elastic, rel=1e-12)    # sliding at mu_p F^e


def test_elastic_force_is_minus_gradient_of_hertz_energy():
    """U = (2/5) k_H delta^(5/2) with k_H = (4/3) E* R*^(1/2): F_x = -dU/dx_i by central differences."""
    r_i, r_j, h = 0.5, 0.45, 1e-7
    k_h = 4.0 / 3.0 * E_STAR * math.sqrt(r_i * r_j / (r_i + r_j))
    def energy(x):
        return 0.4 * k_h * (r_i + r_j - math.hypot(x, 0.3)) ** 2.5
    out = contact_law(PairInputs(0.85, 0.3, 0.0, 0.0, 0.0, 0.0, r_i, r_j, 1.0, 1.0, 0.0, 0),
                      ContactLaw(0.0, 4.0 / 3.0 * E_STAR, E_STAR, 0.0, 0.0, 0.5), ContactFamily(1.0, 0.0))
    assert out[1] == pytest.approx(-(energy(0.85 + h) - energy(0.85 - h)) / (2 * h), rel=1e-6)


def dmt_pair(f0, e=0.5, distance=0.9999):
    params = pair_params(e=e, f0=f0, mu_p=0.5)
    state = new_state(np.ones(2), [[3.0, 5.0], [3.0 + distance, 5.0]], np.zeros((2, 2)), 10.0, 10.0, dt=params.dt)
    build_pair_list(state, params)
    return params, state


def test_dmt_pair_settles_where_the_elastic_force_equals_f0(one_thread):
    f0 = 2.0
    params, state = dmt_pair(f0)
    advance(state, params, 6000)
    overlap = 1.0 - (state.gear_pos[1, 0, 0] - state.gear_pos[0, 0, 0])
    delta_eq = (f0 / K_H) ** (2.0 / 3.0)
    assert overlap == pytest.approx(delta_eq, rel=1e-6)
    assert np.abs(velocities(state, params)).max() < 1e-8
    # the energy stored there is the seed's w0 = (2/5) f0 delta_eq (rheology.numbers.dmt_energy_number)
    assert elastic_energy(state, params) == pytest.approx(0.4 * f0 * delta_eq, rel=1e-5)


@pytest.mark.parametrize("factor, apart", [(0.97, False), (1.03, True)])
def test_dmt_pair_needs_the_work_three_fifths_f0_delta_eq_to_come_apart(one_thread, factor, apart):
    """Undamped (e = 1) from rest at delta_eq, pulled apart with relative speed v: it separates only when
    m* v^2/2 exceeds the work (3/5) f0 delta_eq = (3/2) w0 against the bond."""
    f0 = 2.0
    delta_eq = (f0 / K_H) ** (2.0 / 3.0)
    params, state = dmt_pair(f0, e=1.0, distance=1.0 - delta_eq)
    v = factor * math.sqrt(2.0 * 0.6 * f0 * delta_eq / M_STAR)
    state.gear_pos[0, 1, 0], state.gear_pos[1, 1, 0] = -0.5 * v * params.dt, 0.5 * v * params.dt
    advance(state, params, 3000)
    assert (state.gear_pos[1, 0, 0] - state.gear_pos[0, 0, 0] > 1.0) == apart


@pytest.mark.parametrize("family", [(0.0, 0.0), (1.0, 0.0), (1.0, 10.0), (0.0, 10.0)])
def test_the_contact_lanes_give_the_scalar_law_bit_for_bit_in_every_family(family):
    """Vectorized lanes and one pair alone compute the same function in every family, and the seed's
    family (passed on as constants) gives the bits of the general code with hertz = inv_rupture = 0."""
    from dem.pair_pass import LANE_ON, LANE_ROWS, LANE_SPRING, LANES, _contact_lanes

    rng = np.random.default_rng(4)
    law = (1e-3, 1333.0, 1000.0, 0.24, 0.5, 0.5)      # dt, k, kt, alpha, f0, mu_p
    lanes = np.zeros((LANE_ROWS, LANES))
    count = LANES - 5
    angle = rng.uniform(0, 2 * np.pi, count)
    dist = rng.uniform(0.85, 1.05, count)              # touching, bridged or apart
    lanes[0, :count] = dist * np.cos(angle)
    lanes[1, :count] = dist * np.sin(angle)
    for row in range(2, 6):
        lanes[row, :count] = rng.normal(size=count)
    lanes[6:8, :count] = rng.uniform(0.45, 0.5, (2, count))
    lanes[8:10, :count] = rng.uniform(0.5, 1.5, (2, count))
    lanes[LANE_SPRING, :count] = rng.normal(size=count) * 1e-3
    lanes[LANE_ON, :count] = rng.integers(0, 3, count)
    inputs = lanes.copy()
    _contact_lanes(count, lanes, law, family)
    for c in range(count):
        alone = np.zeros((LANE_ROWS, LANES))
        alone[:, 0] = inputs[:, c]
        _contact_lanes(1, alone, law, family)
        assert np.array_equal(alone[LANE_SPRING:, 0], lanes[LANE_SPRING:, c]), c
        out = contact_law(PairInputs(*inputs[:LANE_SPRING + 1, c], inputs[LANE_ON, c]), law, family)
        assert out[0] == lanes[LANE_ON, c] and out[1] == lanes[LANE_SPRING + 1, c], c
    bonds = set(lanes[LANE_ON, :count])
    assert bonds == ({0.0, 1.0, 2.0} if family[1] else {0.0, 1.0})
    if family == (0.0, 0.0):
        seed = inputs.copy()
        _contact_lanes(count, seed, law)                 # the default: the seed's law
        assert np.array_equal(seed, lanes)
