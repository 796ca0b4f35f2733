"""Two-grain tests of the engine against the analytic linear spring-dashpot contact.

Head-on collision of two equal disks (reduced mass m/2): the overlap obeys m_ij delta'' + xi delta' + k delta = 0
while delta > 0, so the collision lasts pi/omega_d, omega_d = (k/m_ij)^(1/2) (1 - alpha^2)^(1/2), and the
relative velocity is reversed times e = exp(-alpha pi/(1 - alpha^2)^(1/2)).
"""
import dataclasses
import math

import numpy as np
import pytest

from dem import ShearParams, advance, build_pair_list, new_state
from dem.observables import velocities


def pair_params(e=0.5, f0=0.0, mu_p=0.0, dt_factor=1.0):
    params = ShearParams(n_grains=2, shear_rate=0.0, f0=f0, k=1000.0, restitution=e, mu_p=mu_p,
                         polydispersity=0.0, width=10.0, eta_b=math.inf)
    return dataclasses.replace(params, dt=params.dt * dt_factor)


def collide(params, speed, phase):
    """Grains approach at relative speed `speed`; contact starts `phase` of a step after a step boundary."""
    gap = (1.0 - phase) * speed * params.dt + 2.0 * speed * params.dt
    state = new_state(np.ones(2), [[3.0, 5.0], [4.0 + gap, 5.0]], [[speed / 2, 0.0], [-speed / 2, 0.0]],
                      10.0, 10.0, dt=params.dt)
    build_pair_list(state, params)
    m_ij = math.pi / 8
    duration = math.pi / (math.sqrt(params.k / m_ij) * math.sqrt(1.0 - params.alpha**2))
    nsteps = int(2.5 * duration / params.dt) + 10
    gaps = np.empty(nsteps)
    for s in range(nsteps):
        advance(state, params, 1)
        gaps[s] = state.gear_pos[1, 0, 0] - state.gear_pos[0, 0, 0] - 1.0
    v = velocities(state, params)
    restitution = (v[1, 0] - v[0, 0]) / speed
    inside = np.flatnonzero(gaps < 0)
    a, b = inside[0], inside[-1]
    start = a - 1 + gaps[a - 1] / (gaps[a - 1] - gaps[a])      # linear interpolation of the zero crossings
    end = b + gaps[b] / (gaps[b] - gaps[b + 1])
    return restitution, (end - start) * params.dt / duration, state


PHASES = np.linspace(0.0, 1.0, 8, endpoint=False) + 0.03


@pytest.mark.parametrize("speed", [0.01, 0.3, 3.0])
def test_restitution_is_half_over_impact_speeds(speed):
    results = np.array([collide(pair_params(), speed, ph)[:2] for ph in PHASES])
    e, duration = results[:, 0], results[:, 1]
    assert abs(e.mean() / 0.5 - 1.0) < 0.002          # averaged over where contact starts in the step
    assert np.all(np.abs(e / 0.5 - 1.0) < 0.02)        # each collision (worst case 1.6 %, see below)
    assert np.all(np.abs(duration - 1.0) < 0.002)      # contact lasts pi/omega_d


def test_restitution_error_is_first_order_in_dt():
    """The dashpot force jumps at contact onset and exit, so a single collision is first order in dt:
    at dt = t_k/20 the worst case over onset phases is ~1.6 %; at t_k/60 it must be ~3 times smaller."""
    worst = [max(abs(collide(pair_params(dt_factor=f), 0.3, ph)[0] / 0.5 - 1.0) for ph in PHASES)
             for f in (1.0, 1.0 / 3.0)]
    assert worst[0] > 1e-3                # not trivially exact (the test would not see an error)
    assert worst[1] < worst[0] / 2.5


def test_elastic_collision_conserves_energy_and_converges():
    errors = [abs(collide(pair_params(e=1.0, dt_factor=f), 0.3, 0.4)[0] - 1.0) for f in (1.0, 0.5)]
    assert errors[0] < 2e-3
    assert errors[1] < errors[0] / 2


def test_cohesive_pair_settles_at_f0_over_k():
    f0 = 2.0
    params = pair_params(e=0.5, f0=f0, mu_p=0.5)
    state = new_state(np.ones(2), [[3.0, 5.0], [3.9999, 5.0]], np.zeros((2, 2)), 10.0, 10.0, dt=params.dt)
    build_pair_list(state, params)
    advance(state, params, 4000)    # ~ 30 damping times 1/(alpha omega_0)
    overlap = 1.0 - (state.gear_pos[1, 0, 0] - state.gear_pos[0, 0, 0])
    assert overlap == pytest.approx(f0 / params.k, rel=1e-6)
    assert np.abs(velocities(state, params)).max() < 1e-8


def separates_analytically(speed, params, f0):
    """Exact linear solution with z = delta - f0/k: z'' + 2 alpha w z' + w^2 z = 0, z(0) = -f0/k,
    z'(0) = speed.  The grains separate if z comes back down to -f0/k (delta = 0) before it turns."""
    m_ij = math.pi / 8
    w = math.sqrt(params.k / m_ij)
    zeta = params.alpha
    wd = w * math.sqrt(1 - zeta**2)
    z0 = -f0 / params.k
    b = (speed + zeta * w * z0) / wd
    t = np.linspace(1e-9, 2 * math.pi / wd, 20001)
    z = np.exp(-zeta * w * t) * (z0 * np.cos(wd * t) + b * np.sin(wd * t))
    dz = np.gradient(z, t)
    turn = np.flatnonzero((dz[:-1] < 0) & (dz[1:] >= 0))[0]      # first minimum of z
    return z[: turn + 1].min() <= z0


def capture_speed(params, f0):
    lo, hi = 1e-4, 10.0
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if separates_analytically(mid, params, f0) else (mid, hi)
    return hi


@pytest.mark.parametrize("factor, sticks", [(0.95, True), (1.05, False)])
def test_cohesive_collision_sticks_below_the_capture_speed(factor, sticks):
    f0 = 1.0
    params = pair_params(e=0.5, f0=f0)
    v = factor * capture_speed(params, f0)
    gap = 2.3 * v * params.dt
    state = new_state(np.ones(2), [[3.0, 5.0], [4.0 + gap, 5.0]], [[v / 2, 0.0], [-v / 2, 0.0]], 10.0, 10.0,
                      dt=params.dt)
    build_pair_list(state, params)
    advance(state, params, 600)
    distance = state.gear_pos[1, 0, 0] - state.gear_pos[0, 0, 0]
    assert (distance < 1.0) == sticks
    if not sticks:
        assert velocities(state, params)[1, 0] - velocities(state, params)[0, 0] > 0    # flying apart
