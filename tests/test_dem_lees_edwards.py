"""Lees-Edwards pair list and force pass against a brute-force O(N^2) twin that tries every image.

The twin finds the nearest image of j among (x_j + m delta + q L, y_j + m H), m in {-1, 0, 1}, q in
{-2..2}, and applies the seed's contact law written out again here, so it shares no code with dem/.
"""
import dataclasses
import math

import numpy as np
import pytest

import dem
from dem import ShearParams, advance, build_pair_list, new_state
from dem.contact import BRIDGED, TOUCHING
from dem.observables import contact_forces, momentum


def brute_force(state, params, slip_dt=0.0, with_stress=False):
    """(N, 3) forces and torques from every overlapping pair, history looked up by (i, j); with_stress
    also returns the contact sum of f (x) l (f on i, l = r_i - r_j at the nearest image)."""
    x = state.gear_pos[:, 0, :]
    v = state.gear_pos[:, 1, :] / params.dt
    w = state.gear_rot[:, 1] / params.dt
    radius, mass = state.diameter / 2, state.mass
    length, height, shift = state.width, state.height, state.shift
    jump = params.shear_rate * height
    history = {(i, j): s for i, j, s in zip(state.pair_i, state.pair_j, state.pair_history)}
    images = [(m, q) for m in (-1, 0, 1) for q in range(-2, 3)]
    out = np.zeros((state.n_grains, 3))
    contact_stress = np.zeros((2, 2))
    for i in range(state.n_grains - 1):
        j = np.arange(i + 1, state.n_grains)
        dxs = np.stack([x[i, 0] - (x[j, 0] + m * shift + q * length) for m, q in images])
        dys = np.stack([x[i, 1] - (x[j, 1] + m * height) for m, q in images])
        best = np.argmin(dxs**2 + dys**2, axis=0)
        cols = np.arange(j.size)
        dx, dy = dxs[best, cols], dys[best, cols]
        img = np.array([images[b][0] for b in best])
        dist = np.hypot(dx, dy)
        for c in np.flatnonzero(dist < radius[i] + radius[j]):
            jj = j[c]
            n = np.array([dx[c], dy[c]]) / dist[c]
            t = np.array([-n[1], n[0]])
            overlap = radius[i] + radius[jj] - dist[c]
            dv = v[i] - v[jj] - np.array([img[c] * jump, 0.0])
            arm_i, arm_j = radius[i] - overlap / 2, radius[jj] - overlap / 2
            slip = dv @ t - arm_i * w[i] - arm_j * w[jj]
            damping = 2 * math.sqrt(mass[i] * mass[jj] / (mass[i] + mass[jj]) * params.k) * params.alpha
            normal = params.k * overlap + damping * (-(dv @ n)) - params.f0
            spring = history.get((i, jj), 0.0) + slip * slip_dt
            spring = np.clip(spring, -params.mu_p * params.k * overlap / params.kt,
                             params.mu_p * params.k * overlap / params.kt)
            force = normal * n - params.kt * spring * t
            out[i, :2] += force
            out[jj, :2] -= force
            contact_stress += np.outer(force, [dx[c], dy[c]])
            lever_i, lever_j = -arm_i * n, arm_j * n       # centre -> contact point
            out[i, 2] += lever_i[0] * force[1] - lever_i[1] * force[0]
            out[jj, 2] -= lever_j[0] * force[1] - lever_j[1] * force[0]
    return (out, contact_stress) if with_stress else out


def dense_sheared(seed=3, n=300, steps=6000, eta_b=0.5, I=0.1, C=0.0):
    params = ShearParams.from_numbers(I, C, 1e-3, N=n, seed=seed)
    quick = dataclasses.replace(params, eta_b=eta_b)
    state = dem.prepare(quick)
    advance(state, quick, steps)
    return state, quick


@pytest.fixture(scope="module")
def sheared():
    state, params = dense_sheared(C=0.5)   # cohesive, so that f0 enters the comparison
    assert dem.observables.coordination_number(state) > 1.0
    return state, params


def scale_of(forces):
    return np.abs(forces).max()


def test_list_forces_equal_brute_force_at_random_shifts(sheared):
    rng = np.random.default_rng(5)
    for shift in rng.uniform(0.0, sheared[0].width, 4):
        state = sheared[0].copy()
        state.shift = float(shift)
        build_pair_list(state, sheared[1])
        mine, twin = contact_forces(state, sheared[1]), brute_force(state, sheared[1])
        assert np.abs(mine - twin).max() < 1e-10 * scale_of(twin)
        assert np.count_nonzero(np.abs(twin[:, :2]).sum(axis=1)) > state.n_grains / 2


def test_step_forces_equal_brute_force_at_the_predicted_state(sheared):
    """One real time step: its corrected r2 = dt^2/2 F/m must hold the twin's force at the predicted,
    dilated state with the springs advanced by one slip increment."""
    state, params = sheared[0].copy(), sheared[1]
    advance(state, params, 37)
    predicted = state.copy()
    pascal = np.array([[math.comb(c, r) for c in range(5)] for r in range(5)], dtype=float)
    predicted.gear_pos = np.einsum("rc,ncx->nrx", pascal, state.gear_pos)
    predicted.gear_rot = state.gear_rot @ pascal.T
    new_height = state.height + params.dt * (state.pressure - params.P0) / params.eta_b
    predicted.gear_pos[:, 0, 1] *= new_height / state.height
    predicted.height = new_height
    predicted.shift = (state.shift + params.shear_rate * new_height * params.dt) % state.width
    twin, contact_stress = brute_force(predicted, params, slip_dt=params.dt, with_stress=True)
    assert not state.needs_rebuild
    advance(state, params, 1)
    half_dt2 = 0.5 * params.dt**2
    force = state.gear_pos[:, 2, :] / half_dt2 * state.mass[:, None]
    torque = state.gear_rot[:, 2] / half_dt2 * state.inertia
    assert np.abs(force - twin[:, :2]).max() < 1e-8 * scale_of(twin)
    assert np.abs(torque - twin[:, 2]).max() < 1e-8 * scale_of(twin)
    # Love-Weber stress of the step: contact part at the predicted state, kinetic part from the corrected
    # velocities about the mean shear, over the new cell area
    v = state.gear_pos[:, 1, :] / params.dt
    v[:, 0] -= params.shear_rate * (state.gear_pos[:, 0, 1] - state.height / 2)
    kinetic = np.einsum("n,na,nb->ab", state.mass, v, v)
    expected = (contact_stress + kinetic) / (state.width * state.height)
    assert state.height == pytest.approx(new_height, rel=1e-14)
    assert np.abs(state.stress - expected).max() < 1e-9 * np.abs(expected).max()
    assert state.pressure == state.stress[1, 1]


def test_list_is_complete_and_has_no_duplicates(sheared):
    state, params = sheared[0].copy(), sheared[1]
    state.shift = 0.37 * state.width
    build_pair_list(state, params)
    keys = state.pair_i.astype(np.int64) * state.n_grains + state.pair_j
    assert np.all(state.pair_i < state.pair_j)
    assert np.all(np.diff(keys) > 0)             # sorted and unique
    # every pair with gap < skin is listed, and only those (nearest image, brute force)
    gap = surface_gaps(state)
    i, j = np.nonzero(np.triu(gap < params.skin, k=1))
    assert np.array_equal(np.sort(i.astype(np.int64) * state.n_grains + j), keys)
    # the CSR views list every pair once from each side
    assert np.array_equal(np.sort(state.partner_pairs), np.arange(state.n_pairs))
    assert np.array_equal(np.diff(state.pair_first), np.bincount(state.pair_i, minlength=state.n_grains))


BONDS = [("hookean", TOUCHING), ("capillary", BRIDGED)]   # a contact's spring, a capillary bridge


@pytest.mark.parametrize("kind, bond", BONDS, ids=["contact", "bridge"])
def test_no_contact_is_lost_over_many_rebuilds(sheared_cell, kind, bond):
    """The contact history (springs, bridges) is carried into every rebuilt list, the seam crossed."""
    state, params = sheared_cell(kind)
    rebuilds, crossings = state.rebuilds, state.crossings
    advance(state, params, 3000, threads=1)
    assert state.rebuilds - rebuilds >= 10 and state.crossings > crossings
    assert np.count_nonzero(state.pair_touching == bond) > 20
    assert state.lost_contacts == 0


@pytest.mark.parametrize("kind, bond", BONDS, ids=["contact", "bridge"])
def test_the_lost_contact_counter_sees_a_missing_pair(sheared_cell, kind, bond):
    state, params = sheared_cell(kind)
    p = int(np.flatnonzero(state.pair_touching == bond)[0])
    j = state.pair_j[p]
    state.gear_pos[j, 0, 0] = (state.gear_pos[j, 0, 0] + state.width / 2) % state.width   # teleport j away
    state.gear_pos[j, 0, 1] = (state.gear_pos[j, 0, 1] + state.height / 2) % state.height
    lost = build_pair_list(state, params)
    assert lost >= 1 and state.lost_contacts >= 1


def two_grains_across(y_bottom, shear_rate=0.2, height=10.0, steps=400):
    """Grains a (below) and b (above, overlapping, held by cohesion, both spinning) moving up together."""
    params = ShearParams(n_grains=2, shear_rate=shear_rate, f0=1.0, k=1000.0, mu_p=0.5, polydispersity=0.0,
                         width=10.0, eta_b=math.inf)
    y_a, y_b = y_bottom, y_bottom + 0.999        # overlap near f0/k, relative velocity tangential
    jump = shear_rate * height
    # the grain above the seam moves slower by gdot H than the image it touches
    v_b = -jump if y_b >= height else 0.0
    state = new_state(np.ones(2), [[4.0, y_a], [4.0, y_b]], [[0.5, 1.0], [0.5 + v_b + 0.3, 1.0]], 10.0, height,
                      angular_velocity=[1.0, -0.5], dt=params.dt)
    build_pair_list(state, params)
    forces, springs = [], []
    for _ in range(steps):
        advance(state, params, 1)
        forces.append(state.gear_pos[0, 2, :].copy())
        springs.append(state.pair_history[state.pair_touching.astype(bool)].copy())
    return np.array(forces), springs, state


def test_contact_across_the_seam_is_continuous_when_a_grain_wraps():
    """The same pair, once moving through the seam and once in the bulk, feels the same forces."""
    f_seam, s_seam, state = two_grains_across(9.6)
    f_bulk, s_bulk, _ = two_grains_across(4.6)
    assert state.crossings == 1              # the lower grain crossed y = H, the upper was already across
    assert all(len(s) == 1 for s in s_seam + s_bulk)    # one contact throughout
    assert np.abs(f_seam - f_bulk).max() < 1e-9 * np.abs(f_bulk).max()
    assert np.abs(np.concatenate(s_seam) - np.concatenate(s_bulk)).max() < 1e-9 * np.abs(np.concatenate(s_bulk)).max()


def test_momentum_change_under_shear_equals_seam_crossings(sheared):
    state, params = sheared[0].copy(), sheared[1]
    p0, seam0, crossings0 = momentum(state, params), state.seam_momentum, state.crossings
    advance(state, params, 3000)
    assert state.crossings > crossings0
    change = momentum(state, params) - p0
    expected = state.seam_momentum - seam0
    scale = np.sum(state.mass * np.abs(state.gear_pos[:, 1, 0])) / params.dt
    assert abs(expected) > 1e-3 * scale / state.n_grains         # crossings did change the momentum
    assert abs(change[0] - expected) < 1e-12 * scale
    assert abs(change[1]) < 1e-12 * scale



def surface_gaps(state):
    """Surface-to-surface gaps of all pairs through the nearest Lees-Edwards image (brute force, O(N^2)):
    n = rint(dy/H), dy -= n H, dx -= n delta, then dx wrapped; negative where grains overlap."""
    x = state.gear_pos[:, 0, :]
    dy = x[:, None, 1] - x[None, :, 1]
    n_img = np.rint(dy / state.height)
    dy -= n_img * state.height
    dx = x[:, None, 0] - x[None, :, 0] - n_img * state.shift
    dx -= np.rint(dx / state.width) * state.width
    return np.hypot(dx, dy) - (state.diameter[:, None] + state.diameter[None, :]) / 2


def overlapping_pairs_missing_from_the_list(state):
    """Keys of overlapping pairs (nearest image, brute force) that the pair list does not hold."""
    i, j = np.nonzero(np.triu(surface_gaps(state) < 0, k=1))
    keys = i.astype(np.int64) * state.n_grains + j
    return np.setdiff1d(keys, state.pair_i.astype(np.int64) * state.n_grains + state.pair_j)


@pytest.mark.parametrize("strain_term", [True, False])
def test_rebuild_criterion_needs_its_strain_term(monkeypatch, strain_term):
    """Lattice rows sliding affinely past each other (no non-affine motion): only the strain term of the
    criterion sees the shear.  Without it (negative control) the list goes stale and misses contacts."""
    from dem import plane_shear

    params = dataclasses.replace(ShearParams.from_numbers(0.5, 0.0, 1e-3, N=100, seed=4), eta_b=math.inf,
                                 skin=0.05)
    state = dem.prepare(params)
    if not strain_term:
        real = plane_shear.kernel_constants
        monkeypatch.setattr(plane_shear, "kernel_constants", lambda p, s: real(p, s)[:10] + (0.0,) + real(p, s)[11:])
    missing = 0
    for _ in range(30):
        advance(state, params, 50)
        missing += overlapping_pairs_missing_from_the_list(state).size
    assert np.count_nonzero(state.pair_touching) > 0 or missing > 0     # the rows did collide
    assert (missing == 0) == strain_term


@pytest.mark.parametrize("dx, dy", [(0.0, 7.3), (4.1, 0.0), (2.5, -11.9)])
def test_forces_are_invariant_under_a_translation_of_the_whole_cell(sheared, dx, dy):
    """Moving every grain by (dx, dy), with the Lees-Edwards remap of those that leave the cell
    (x -= n delta, v_x -= n gdot H), changes no force: the seam is not a special place."""
    state, params = sheared[0].copy(), sheared[1]
    before = contact_forces(state, params)
    x, y = state.gear_pos[:, 0, 0] + dx, state.gear_pos[:, 0, 1] + dy
    turns = np.floor(y / state.height)
    state.gear_pos[:, 0, 1] = y - turns * state.height
    state.gear_pos[:, 0, 0] = np.mod(x - turns * state.shift, state.width)
    state.gear_pos[:, 1, 0] -= turns * params.shear_rate * state.height * params.dt
    assert np.any(turns != 0) == (dy != 0)
    build_pair_list(state, params)
    assert state.lost_contacts == sheared[0].lost_contacts      # every contact found again
    after = contact_forces(state, params)
    assert np.abs(after - before).max() < 1e-9 * np.abs(before).max()
