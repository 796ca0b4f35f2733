"""Capillary bridges (dem.contact, docs/equations.rst D9): formed at contact, F_N = -f0 (1 - s/d_rup) across a
gap s, broken beyond d_rup and not formed again before the next contact; kept in the contact history
across checkpoints and the Lees-Edwards seam (across rebuilds: tests/test_dem_lees_edwards.py).
"""
import dataclasses
import math

import numpy as np
import pytest

import dem
from dem import ShearParams, advance, build_pair_list, new_state
from dem.checkpoint import load_checkpoint, save_checkpoint
from dem.contact import APART, BRIDGED, TOUCHING, ContactFamily, ContactLaw, PairInputs, contact_law
from dem.observables import bridge_count, contact_forces

F0, RUPTURE, E_STAR = 2.0, 0.1, 1000.0
M_STAR = math.pi / 8
K_H = 4.0 / 3.0 * E_STAR * math.sqrt(0.25)


def law(gap, bond, hertz=1.0, inv_rupture=1.0 / RUPTURE, f0=F0):
    """contact_law of two grains of radius 1/2 at surface gap `gap` along x, at rest."""
    return contact_law(PairInputs(1.0 + gap, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.5, 1.0, 1.0, 0.0, bond),
                       ContactLaw(1e-3, 4.0 / 3.0 * E_STAR, E_STAR, 0.2, f0, 0.5), ContactFamily(hertz, inv_rupture))


@pytest.mark.parametrize("hertz", [0.0, 1.0])
def test_bridge_force_against_separation(hertz):
    for gap in np.linspace(1e-6, 0.9999 * RUPTURE, 21):
        bond, fx, fy, ft, li, lj, s = law(gap, BRIDGED, hertz)
        assert bond == BRIDGED and fy == 0.0 and ft == 0.0 and s == 0.0
        assert fx == pytest.approx(-F0 * (1.0 - gap / RUPTURE), rel=1e-12, abs=1e-12)
    assert law(1e-6, TOUCHING, hertz)[0] == BRIDGED               # a contact that opens becomes a bridge
    assert law(RUPTURE * 1.0001, BRIDGED, hertz)[:2] == (APART, 0.0)    # broken beyond d_rup
    assert law(0.5 * RUPTURE, APART, hertz)[:2] == (APART, 0.0)   # no bridge without a contact first
    assert law(0.5 * RUPTURE, BRIDGED, hertz, inv_rupture=0.0)[:2] == (APART, 0.0)   # constant adhesion
    bond, fx = law(-1e-3, APART, hertz)[:2]                        # in contact: elastic - f0
    assert bond == TOUCHING and fx == pytest.approx((K_H * 1e-3**1.5 if hertz else 4 / 3 * E_STAR * 1e-3) - F0)


def bond_of(state):
    """The pair's bond (a two-grain state lists at most one pair; none once the grains are far apart)."""
    return int(state.pair_touching[0]) if state.n_pairs else APART


def pair_params(e=1.0, rupture=RUPTURE, f0=F0, contact="hertz"):
    return ShearParams(n_grains=2, shear_rate=0.0, f0=f0, k=4.0 / 3.0 * E_STAR, restitution=e, mu_p=0.5,
                       polydispersity=0.0, width=10.0, eta_b=math.inf, contact=contact, adhesion="capillary",
                       rupture=rupture)


def pulled_pair(v, e=1.0):
    """A bridged pair at rest at its equilibrium overlap, pulled apart with relative speed v."""
    params = pair_params(e=e)
    delta_eq = (F0 / K_H) ** (2.0 / 3.0)
    state = new_state(np.ones(2), [[3.0, 5.0], [4.0 - delta_eq, 5.0]], [[-v / 2, 0.0], [v / 2, 0.0]], 10.0, 10.0,
                      dt=params.dt)
    build_pair_list(state, params)
    return params, state, delta_eq


def test_bridge_follows_the_law_in_the_dynamics_and_breaks_at_d_rup(one_thread):
    speed = 1.2        # escapes: m* v^2/2 = 0.28 > the work of separation 0.125 (below)
    params, state, delta_eq = pulled_pair(speed)
    gaps, forces, bonds = [], [], []
    for _ in range(400):
        advance(state, params, 1)
        gaps.append(state.gear_pos[1, 0, 0] - state.gear_pos[0, 0, 0] - 1.0)
        forces.append(state.gear_pos[1, 2, 0] / (0.5 * params.dt**2) * state.mass[1])   # force on grain 1
        bonds.append(bond_of(state))
    gaps, forces, bonds = np.array(gaps), np.array(forces), np.array(bonds)
    across = (gaps > 0.005) & (gaps < RUPTURE - 0.005)
    assert across.sum() > 20 and np.all(bonds[across] == BRIDGED)
    # the corrected r2 holds the force at the predicted state, a fraction of a step's motion away
    expected = -F0 * (1.0 - gaps[across] / RUPTURE)
    assert np.abs(forces[across] - expected).max() < 0.1 * F0 * speed * params.dt / RUPTURE
    beyond = gaps > RUPTURE + 0.01
    assert beyond.sum() > 20 and np.all(bonds[beyond] == APART) and np.all(forces[beyond] == 0.0)
    # turned back: the grains fly through the bridge's range without a force until they touch
    state.gear_pos[:, 1, 0] *= -1.0
    seen = []
    for _ in range(400):
        advance(state, params, 1)
        gap = state.gear_pos[1, 0, 0] - state.gear_pos[0, 0, 0] - 1.0
        seen.append((gap, state.gear_pos[1, 2, 0], bond_of(state)))
    approach = [(f, b) for g, f, b in seen if 0.01 < g < RUPTURE - 0.01]
    assert approach and all(f == 0.0 and b == APART for f, b in approach[: len(approach) // 2])
    assert any(b == TOUCHING for g, f, b in seen)                 # they met again: a new bridge can form


@pytest.mark.parametrize("factor, apart", [(0.97, False), (1.03, True)])
def test_the_work_of_separation_is_contact_plus_bridge(one_thread, factor, apart):
    """Undamped, from rest at delta_eq: the pair escapes only with m* v^2/2 > (3/5) f0 delta_eq (Hertz
    contact, as DMT) + f0 d_rup/2 (the linear bridge)."""
    delta_eq = (F0 / K_H) ** (2.0 / 3.0)
    work = 0.6 * F0 * delta_eq + 0.5 * F0 * RUPTURE
    params, state, _ = pulled_pair(factor * math.sqrt(2.0 * work / M_STAR))
    advance(state, params, 4000)
    gap = state.gear_pos[1, 0, 0] - state.gear_pos[0, 0, 0] - 1.0
    assert (gap > RUPTURE) == apart
    assert (bond_of(state) == APART) == apart


def capillary_cell(n=300, seed=2, C=0.5, rupture=RUPTURE):
    params = ShearParams.from_numbers(0.1, C, 1e-3, N=n, seed=seed, contact="hertz", adhesion="capillary",
                                      rupture=rupture)
    quick = dataclasses.replace(params, eta_b=0.5)
    state = dem.prepare(quick)
    advance(state, quick, 3000, threads=1)
    return state, quick


def test_the_skin_must_cover_the_rupture_distance():
    with pytest.raises(ValueError, match="skin"):
        dataclasses.replace(pair_params(), skin=0.05)
    assert ShearParams.from_numbers(0.1, 1.0, 1e-3, N=400, adhesion="capillary", rupture=0.25).skin == 0.5


def test_bridges_and_springs_survive_a_checkpoint(one_thread, tmp_path):
    state, params = capillary_cell()
    save_checkpoint(tmp_path / "c.npz", state, params={}, accumulators={}, progress={})
    again = load_checkpoint(tmp_path / "c.npz").state
    assert np.array_equal(again.pair_touching, state.pair_touching) and bridge_count(again) > 0
    advance(state, params, 200, threads=1)
    advance(again, params, 200, threads=1)
    assert np.array_equal(state.gear_pos, again.gear_pos)


def bridged_across(y_bottom, shear_rate=0.2, height=10.0, steps=300):
    """Grains a (below) and b (above, a gap 0.03 d: bridged) drifting up, b sliding past a and pulling away
    until the bridge holds it back (then the two touch, part, and are bridged again)."""
    params = ShearParams(n_grains=2, shear_rate=shear_rate, f0=1.0, k=4.0 / 3.0 * E_STAR, mu_p=0.5,
                         polydispersity=0.0, width=10.0, eta_b=math.inf, contact="hertz", adhesion="capillary",
                         rupture=RUPTURE)
    y_a, y_b = y_bottom, y_bottom + 1.03
    v_b = -shear_rate * height if y_b >= height else 0.0      # the image above the seam is slower by gdot H
    state = new_state(np.ones(2), [[4.0, y_a], [4.0, y_b]], [[0.5, 1.0], [0.5 + v_b + 0.2, 1.3]], 10.0, height,
                      dt=params.dt)
    build_pair_list(state, params)
    state.pair_touching[0] = BRIDGED                           # formed at an earlier contact
    forces, bonds = [], []
    for _ in range(steps):
        advance(state, params, 1)
        forces.append(state.gear_pos[0, 2, :] / (0.5 * params.dt**2) * state.mass[0])
        bonds.append(bond_of(state))
    return np.array(forces), np.array(bonds), state


def test_a_pair_across_the_lees_edwards_seam_keeps_its_bridge(one_thread):
    f_seam, b_seam, state = bridged_across(9.3)
    f_bulk, b_bulk, _ = bridged_across(4.3)
    assert state.crossings == 1 and state.rebuilds > 1        # grain a wrapped through y = H; lists rebuilt
    assert np.array_equal(b_seam, b_bulk) and np.all(b_seam != APART) and np.count_nonzero(b_seam == BRIDGED) > 100
    assert np.abs(f_seam).max() > 0.1
    assert np.abs(f_seam - f_bulk).max() < 1e-9 * np.abs(f_bulk).max()
    assert np.abs(contact_forces(state, ShearParams(
        n_grains=2, shear_rate=0.2, f0=1.0, k=4.0 / 3.0 * E_STAR, polydispersity=0.0, width=10.0,
        eta_b=math.inf, contact="hertz", adhesion="capillary", rupture=RUPTURE))).max() > 0.1
