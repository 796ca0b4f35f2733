"""Determinism: the same seed gives bit-identical states; 1 and 2 threads agree bit for bit."""
import dataclasses

import numba
import numpy as np
import pytest

import dem
from dem import ShearParams, advance


def run(seed, steps=1500, threads=None):
    params = dataclasses.replace(ShearParams.from_numbers(0.1, 0.5, 1e-3, N=300, seed=seed), eta_b=0.5)
    state = dem.prepare(params)
    chunk = advance(state, params, steps, threads=threads)
    return state, chunk


def assert_identical(a, b):
    da, db = a.to_dict(), b.to_dict()
    for name in da:
        assert np.array_equal(np.asarray(da[name]), np.asarray(db[name])), name


def test_same_seed_same_state_bit_for_bit():
    a, ca = run(7)
    b, cb = run(7)
    assert a.rebuilds > 3 and np.count_nonzero(a.pair_touching) > 0
    assert_identical(a, b)
    assert np.array_equal(ca.stress, cb.stress) and ca.coordination == cb.coordination
    c, _ = run(8)
    assert not np.array_equal(a.gear_pos, c.gear_pos)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 Numba threads")
def test_one_and_two_threads_agree_bit_for_bit():
    base, _ = run(5, steps=4000, threads=1)              # compacted and sheared: contacts, rebuilds
    params = dataclasses.replace(ShearParams.from_numbers(0.1, 0.5, 1e-3, N=300, seed=5), eta_b=0.5)
    one, two = base.copy(), base.copy()
    c1 = advance(one, params, 300, threads=1)
    c2 = advance(two, params, 300, threads=2)
    assert c1.rebuilds >= 1 and np.count_nonzero(one.pair_touching) > 100
    assert_identical(one, two)
    assert np.array_equal(c1.stress, c2.stress)


def test_trajectory_does_not_depend_on_chunks_skin_or_rebuilds():
    """Pairs that do not touch add nothing, so neither the call boundaries nor the list's extra pairs
    (skin, rebuild times) change a single bit of the trajectory."""
    params = dataclasses.replace(ShearParams.from_numbers(0.1, 0.5, 1e-3, N=300, seed=9), eta_b=0.5)
    wide = dataclasses.replace(params, skin=0.6)
    one, split, other_skin = dem.prepare(params), dem.prepare(params), dem.prepare(wide)
    advance(one, params, 1500)
    for n in (1, 299, 700, 500):
        advance(split, params, n)
    advance(other_skin, wide, 1500)
    assert other_skin.rebuilds < one.rebuilds and other_skin.n_pairs > one.n_pairs
    for state in (split, other_skin):
        assert np.array_equal(state.gear_pos, one.gear_pos)
        assert np.array_equal(state.gear_rot, one.gear_rot)
        assert (state.height, state.shift, state.pressure) == (one.height, one.shift, one.pressure)
