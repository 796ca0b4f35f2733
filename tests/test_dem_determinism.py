"""Determinism: the same seed gives bit-identical states; in every contact family and with a body force,
1 and 2 threads agree bit for bit, and neither the call boundaries nor the pair list's skin (so its rebuild
times) change a bit of the trajectory, with the grains in the engine's chunks or in 18 taken dynamically."""
import dataclasses

import numba
import numpy as np
import pytest

import dem
from dem import ShearParams, advance, build_pair_list, chunks
from dem.contact import BRIDGED, TOUCHING

CELLS = ["hookean", "hertz", "capillary", "body force"]   # tests/conftest.py: SHEARED_CELLS
CHUNK_GRAINS = {"default chunks": None, "18 chunks": 16}   # grains per chunk


def run(seed, steps=1500, threads=None):
    params = dataclasses.replace(ShearParams.from_numbers(0.1, 0.5, 1e-3, N=300, seed=seed), eta_b=0.5)
    state = dem.prepare(params)
    chunk = advance(state, params, steps, threads=threads)
    return state, chunk


@pytest.fixture(params=CELLS)
def cell(request, sheared_cell):
    """(state, params) of a dense sheared cell of each kind (a copy: advance it freely)."""
    return sheared_cell(request.param)


@pytest.fixture(params=list(CHUNK_GRAINS))
def chunking(request, monkeypatch, cell):
    """The grains in the engine's chunks (a few for 300 grains), or in 18 that the threads take
    dynamically, each thread working through its own run of them and then the others' (dem.chunks)."""
    if CHUNK_GRAINS[request.param] is not None:
        monkeypatch.setattr(chunks, "GRAINS_PER_CHUNK", CHUNK_GRAINS[request.param])
        assert chunks.chunk_count(cell[1].n_grains) == 18
    return chunks.chunk_count(cell[1].n_grains)


def test_same_seed_same_state_bit_for_bit(same_state):
    a, ca = run(7)
    b, cb = run(7)
    assert a.rebuilds > 3 and np.count_nonzero(a.pair_touching) > 0
    same_state(a, b)
    assert np.array_equal(ca.stress, cb.stress) and ca.coordination == cb.coordination
    c, _ = run(8)
    assert not np.array_equal(a.gear_pos, c.gear_pos)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 Numba threads")
def test_one_and_two_threads_agree_bit_for_bit(cell, chunking, same_state):
    base, params = cell
    one, two = base.copy(), base.copy()
    c1 = advance(one, params, 300, threads=1)
    c2 = advance(two, params, 300, threads=2)
    assert c1.rebuilds >= 1 and np.count_nonzero(one.pair_touching == TOUCHING) > 100
    same_state(one, two)
    assert np.array_equal(c1.stress, c2.stress)


def test_trajectory_does_not_depend_on_chunks_skin_or_rebuilds(cell, chunking):
    """Pairs that neither touch nor hold a bridge add nothing, so neither the call boundaries nor the list's
    extra pairs (a wider skin, fewer and later rebuilds) change a single bit of the trajectory."""
    base, params = cell
    wide = dataclasses.replace(params, skin=0.6)
    one, split, other_skin = base.copy(), base.copy(), base.copy()
    build_pair_list(other_skin, wide)
    before = {"one": one.rebuilds, "other_skin": other_skin.rebuilds}
    advance(one, params, 1000, threads=1)
    for n in (1, 299, 400, 300):
        advance(split, params, n, threads=1)
    advance(other_skin, wide, 1000, threads=1)
    assert 1 <= other_skin.rebuilds - before["other_skin"] < one.rebuilds - before["one"]
    assert other_skin.n_pairs > one.n_pairs
    for state in (split, other_skin):
        assert np.array_equal(state.gear_pos, one.gear_pos)
        assert np.array_equal(state.gear_rot, one.gear_rot)
        for bond in (TOUCHING, BRIDGED):   # the same contacts and bridges, in lists of different length
            assert np.count_nonzero(state.pair_touching == bond) == np.count_nonzero(one.pair_touching == bond)
        assert (state.height, state.shift, state.pressure) == (one.height, one.shift, one.pressure)
