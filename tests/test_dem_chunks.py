"""The chunks of a parallel region: each taken once, a worker's own run first, then what the others left."""
import numpy as np

from dem.chunks import chunks_taken, run_end, start_runs


def runs(nchunk, workers):
    return [list(range(run * nchunk // workers, run_end(run, nchunk, workers))) for run in range(workers)]


def test_a_worker_alone_takes_its_own_run_then_the_others_in_turn():
    nchunk, workers = 10, 3
    queue = np.empty(workers, dtype=np.int64)
    start_runs(queue, nchunk, workers)
    own = runs(nchunk, workers)
    assert list(chunks_taken(queue, 1, nchunk, workers)) == own[1] + own[2] + own[0]
    assert list(chunks_taken(queue, 0, nchunk, workers)) == []       # nothing left for a late worker


def test_workers_in_step_keep_to_their_own_runs_and_a_stalled_one_is_relieved():
    nchunk, workers = 8, 2
    queue = np.empty(workers, dtype=np.int64)
    start_runs(queue, nchunk, workers)
    first, second = chunks_taken(queue, 0, nchunk, workers), chunks_taken(queue, 1, nchunk, workers)
    taken = {0: [], 1: []}
    for _ in range(2):                   # both working: each on its own run
        taken[0].append(next(first))
        taken[1].append(next(second))
    taken[0].extend(first)               # worker 1 stalls: worker 0 finishes its run and takes the rest of 1's
    taken[1].extend(second)
    assert taken[0] == [0, 1, 2, 3, 6, 7] and taken[1] == [4, 5]
    assert sorted(taken[0] + taken[1]) == list(range(nchunk))
