"""Threads and chunks (dem.chunks, dem.threads): the engine's choice of threads keeps the trajectory of one
thread (the same bits on 1 and 2 threads: tests/test_dem_determinism.py); the measured thread choice
follows the faster count; the vectorized contact lanes give the scalar law's bits; the pair list's
overflow path gives the same list; the timers tile the work."""
import dataclasses

import numba
import numpy as np
import pytest

import dem
from dem import ShearParams, advance, build_pair_list, chunks, neighbours, threads
from dem.pair_pass import LANE_FX, LANE_ON, LANE_ROWS, LANE_SPRING, LANES, _contact_lanes
from dem.plane_shear import TIMER_FIELDS

PARAMS = dataclasses.replace(ShearParams.from_numbers(0.1, 0.5, 1e-3, N=300, seed=5), eta_b=0.5)


@pytest.fixture(scope="module")
def sheared():
    state = dem.prepare(PARAMS)
    advance(state, PARAMS, 3000, threads=1)       # compacted and sheared: contacts, rebuilds, crossings
    return state


@pytest.fixture()
def small_chunks(monkeypatch):
    """18 chunks of about 16 grains for the 300 grains of these tests."""
    monkeypatch.setattr(chunks, "GRAINS_PER_CHUNK", 16)
    assert chunks.chunk_count(PARAMS.n_grains) == 18


def test_the_chosen_thread_count_keeps_the_trajectory_of_one_thread(sheared, small_chunks):
    """The engine's choice of threads (dem.threads) runs in segments of its own, whose ends move the
    rebuilds by a predictor step: the pair list, not the trajectory, depends on when it was built.
    (1 and 2 threads give the same bits: tests/test_dem_determinism.py.)"""
    one, chosen = sheared.copy(), sheared.copy()
    c1 = advance(one, PARAMS, 1500, threads=1)
    c3 = advance(chosen, PARAMS, 1500)
    assert c1.rebuilds >= 1 and one.crossings > sheared.crossings and np.count_nonzero(one.pair_touching) > 100
    for name in ("gear_pos", "gear_rot", "stress", "height", "shift", "pressure", "crossings", "seam_momentum"):
        assert np.array_equal(getattr(one, name), getattr(chosen, name)), name
    assert np.array_equal(c1.stress, c3.stress)


def test_chunk_bounds_cover_the_grains_once():
    for n in (1, 255, 256, 300, 10000, 160000):
        bounds = chunks.chunk_bounds(n)
        assert bounds[0] == 0 and bounds[-1] == n and np.all(np.diff(bounds) > 0)
        assert bounds.size - 1 == chunks.chunk_count(n) <= chunks.MAX_CHUNKS
        for workers in (1, 2, 3):       # the runs of the workers cover the chunks once
            ends = [chunks.run_end(run, bounds.size - 1, workers) for run in range(workers)]
            assert ends[-1] == bounds.size - 1 and ends == sorted(ends)


def test_the_contact_lanes_give_the_scalar_law_bit_for_bit():
    """The vectorized loop and its scalar remainder compute the same function: a pair's force does not
    depend on where it falls in a block of lanes."""
    rng = np.random.default_rng(3)
    law = (1e-3, 1000.0, 500.0, 0.2, 0.5, 0.5)      # dt, k, kt, alpha, f0, mu_p
    lanes = np.zeros((LANE_ROWS, LANES))
    count = LANES - 3
    angle = rng.uniform(0, 2 * np.pi, count)
    dist = rng.uniform(0.85, 1.02, count)                  # most touch, a few just apart
    lanes[0, :count] = dist * np.cos(angle)             # dx, dy
    lanes[1, :count] = dist * np.sin(angle)
    for row in range(2, 6):                             # dvx, dvy, w_i, w_j
        lanes[row, :count] = rng.normal(size=count)
    lanes[6:8, :count] = rng.uniform(0.4, 0.6, (2, count))    # radii
    lanes[8:10, :count] = rng.uniform(0.5, 1.5, (2, count))   # masses
    lanes[LANE_SPRING, :count] = rng.normal(size=count) * 1e-3
    inputs = lanes[:LANE_SPRING + 1, :count].copy()
    _contact_lanes(count, lanes, law)
    for c in range(count):              # each pair alone: the scalar loop
        alone = np.zeros((LANE_ROWS, LANES))
        alone[:LANE_SPRING + 1, 0] = inputs[:, c]
        _contact_lanes(1, alone, law)
        assert np.array_equal(alone[LANE_SPRING:, 0], lanes[LANE_SPRING:, c]), c
    assert 0 < np.count_nonzero(lanes[LANE_ON, :count]) < count and np.any(lanes[LANE_FX, :count] != 0)


def test_the_pair_list_is_the_same_when_grains_overflow_its_rows(sheared, monkeypatch):
    state = sheared.copy()
    build_pair_list(state, PARAMS)
    monkeypatch.setattr(neighbours, "PARTNER_CAPACITY", 1)
    crowded = sheared.copy()
    build_pair_list(crowded, PARAMS)
    for name in ("pair_i", "pair_j", "pair_first", "partner_first", "partner_pairs", "pair_history"):
        assert np.array_equal(getattr(state, name), getattr(crowded, name)), name


@numba.njit
def _cycles(queue):
    return chunks.cycle_count(queue)


def test_timers_add_up_the_parts_of_the_work(sheared):
    """The kernel's parts (TIMER_FIELDS but the last) tile the time of its calls and the rebuilds are the
    rest of the work, so the parts together are at most the whole call and most of it.  Each part is taken
    as a share of the call measured on its own clock (the kernel's ticks, the rebuilds' perf_counter), so
    no clock is converted into another and no time is compared with a threshold; the best of three calls
    is taken, as another process may hold the core through one call's Python part."""
    import time

    kernel, rebuild = slice(0, len(TIMER_FIELDS) - 1), TIMER_FIELDS.index("pair-list rebuilds")
    seconds_per_tick = chunks.seconds_per_tick()  # the factor advance() turned the ticks into seconds with
    queue = np.zeros(1, dtype=np.int64)
    _cycles(queue)
    shares = []
    for _ in range(3):
        state = sheared.copy()
        timers = np.zeros(len(TIMER_FIELDS))
        start, start_ticks = time.perf_counter(), _cycles(queue)
        advance(state, PARAMS, 200, threads=1, timers=timers)
        end_ticks, end = _cycles(queue), time.perf_counter()
        assert state.rebuilds > sheared.rebuilds and np.all(timers > 0), dict(zip(TIMER_FIELDS, timers))
        kernel_share = timers[kernel].sum() / seconds_per_tick / (end_ticks - start_ticks)
        share = kernel_share + timers[rebuild] / (end - start)
        assert share <= 1 + 1e-9, dict(zip(TIMER_FIELDS, timers))
        shares.append(share)
    assert max(shares) > 0.5, shares
    with pytest.raises(ValueError, match="timers must be"):
        advance(state, PARAMS, 1, timers=np.zeros(2))


def run_choice(cost_of, segments, most=2):
    """Feed a ThreadChoice segments whose cost per particle-step is cost_of(segment, threads)."""
    choice = threads.ThreadChoice(most)
    used = []
    for s in range(segments):
        count = choice.pick()
        steps = choice.steps(count, 1000, 10**6)
        choice.record(count, cost_of(s, count) * steps * 1000, steps * 1000)
        used.append(count)
    return np.array(used)


def test_the_thread_choice_follows_the_faster_count_and_probes_rarely():
    idle = run_choice(lambda s, t: {1: 1.0, 2: 0.52}[t], 600)
    assert np.mean(idle[50:] == 2) > 0.98
    busy = run_choice(lambda s, t: {1: 1.0, 2: 3.0}[t], 600)
    assert np.mean(busy[50:] == 1) > 0.98
    # a competing process starts at segment 300 and stops at 700: the choice follows both changes
    changing = run_choice(lambda s, t: ({1: 1.0, 2: 3.0} if 300 <= s < 700 else {1: 1.0, 2: 0.52})[t], 1100)
    assert np.mean(changing[320:700] == 1) > 0.95
    assert np.mean(changing[1000:] == 2) > 0.95
    assert list(run_choice(lambda s, t: 1.0, 5, most=1)) == [1] * 5
