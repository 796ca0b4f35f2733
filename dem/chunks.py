"""Fixed chunks of grains shared out to the threads, with stealing, and a cycle counter for the time split.

The grains are cut into ``chunk_count(N)`` contiguous chunks whose bounds depend on N only, never on
the number of threads.  In a parallel region over W workers the chunks are cut again into W contiguous
runs; worker w takes the chunks of its own run one by one from the run's counter (an atomic
fetch-and-add), and when its run is done it takes what is left of the others' runs from their counters.
On a free machine every worker thus works on the same grains step after step (their data stays in its
core's cache, as with a static schedule); a worker that the operating system stops for a while leaves
the rest of its run to the others instead of stalling the step.  Each chunk writes its own rows of the
partial-sum arrays; they are added in chunk order after the region, so the arithmetic, and every bit of
the result, is the same on any number of threads (docs/equations.rst, D6).

    start_runs(queue, nchunk, workers)
    for worker in prange(workers):
        for c in chunks_taken(queue, worker, nchunk, workers):
            ... work on grains bounds[c]:bounds[c + 1], write row c ...

(:func:`chunks_taken` is the one place where the order of the runs and the stealing are written.)

OpenMP's own schedule (and Numba's parallel chunk size on the OpenMP layer) is static: it hands each
thread a fixed share up front, which stalls a step when one core is busy with another process.

Waiting threads: GNU OpenMP lets a thread that reaches a barrier spin GOMP_SPINCOUNT times before it
sleeps, 300,000 by default, i.e. milliseconds.  While another process is busy, that spinning thread keeps
its core from the thread it waits for, and two threads run many times slower than one.  This module sets
GOMP_SPINCOUNT to SPIN_COUNT (tens of microseconds, longer than any wait between two regions of a step on
a free machine) unless the environment already sets it; it must happen before Numba starts the OpenMP
layer, i.e. at ``import dem``, and has no effect if another library loaded libgomp before.
"""
from __future__ import annotations

import os
import time

import llvmlite.ir as llvm_ir
import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

SPIN_COUNT = 1000
os.environ.setdefault("GOMP_SPINCOUNT", str(SPIN_COUNT))

# grains per chunk: enough chunks to balance two threads when one is slowed down, few enough that the
# per-chunk cost (one atomic, one row of partial sums) stays far below 1 % of the chunk's work
GRAINS_PER_CHUNK = 256
MAX_CHUNKS = 256
# at least this many chunks, so that small cells can still be shared between threads
MIN_CHUNKS = 4


def chunk_count(n_grains):
    """Number of chunks for N grains: about N / GRAINS_PER_CHUNK, within [MIN_CHUNKS, MAX_CHUNKS], at most N.

    Parameters
    ----------
    n_grains : int
        The number of grains N.

    Returns
    -------
    int
        The number of chunks, at least 1.
    """
    return int(max(1, min(n_grains, max(MIN_CHUNKS, min(MAX_CHUNKS, n_grains // GRAINS_PER_CHUNK)))))


def chunk_bounds(n_grains, nchunk=None):
    """(nchunk + 1,) int64 grain bounds of the chunks: chunk c holds grains bounds[c]:bounds[c + 1].

    Parameters
    ----------
    n_grains : int
        The number of grains N.
    nchunk : int, optional
        The number of chunks (default :func:`chunk_count` of N).

    Returns
    -------
    numpy.ndarray
        (nchunk + 1,) int64, from 0 to N.
    """
    nchunk = chunk_count(n_grains) if nchunk is None else int(nchunk)
    return (np.arange(nchunk + 1, dtype=np.int64) * n_grains) // nchunk


@njit(cache=True, inline="always")
def run_end(run, nchunk, workers):
    """One past the last chunk of run `run` of `workers` runs.

    Parameters
    ----------
    run : int
        The run, in [0, workers).
    nchunk : int
        The number of chunks.
    workers : int
        The number of runs (workers of the parallel region).

    Returns
    -------
    int
        The index of the first chunk after the run.
    """
    return (run + 1) * nchunk // workers


@njit(cache=True, inline="always")
def start_runs(queue, nchunk, workers):
    """Every run's counter to its first chunk (before each parallel region).

    Parameters
    ----------
    queue : numpy.ndarray
        (>= workers,) int64 counters, one per run; written in place.
    nchunk : int
        The number of chunks.
    workers : int
        The number of runs.
    """
    for run in range(workers):
        queue[run] = run * nchunk // workers


# Not cached, on purpose: with Numba 0.68 a parallel kernel compiled in a process that loaded this generator
# from the cache fails to lower (KeyError in get_generator_impl); compiled afresh with its caller each time,
# it is cached inside the caller's code (dem.timestep.run_steps) all the same.
@njit
def chunks_taken(queue, worker, nchunk, workers):
    """The chunks worker ``worker`` takes, in order: those of its own run, then what is left of the others'.

    Each chunk is taken from its run's counter in ``queue`` (set by :func:`start_runs` before the region),
    so every chunk goes to exactly one worker, whichever thread gets there first.  About 50 ns more per
    chunk than the loop written out in place (a chunk is ~256 grains of ~100 ns each).

    Parameters
    ----------
    queue : numpy.ndarray
        (>= workers,) int64 run counters, advanced atomically.
    worker : int
        This worker, in [0, workers).
    nchunk : int
        The number of chunks.
    workers : int
        The number of workers (and runs).

    Yields
    ------
    int
        The index of each chunk this worker takes.
    """
    for turn in range(workers):
        run = (worker + turn) % workers
        c = take_chunk(queue, run)
        while c < run_end(run, nchunk, workers):
            yield c
            c = take_chunk(queue, run)


@intrinsic
def take_chunk(typingctx, queue, run):
    """queue[run] += 1 atomically; returns the value before the increment (the chunk taken).

    A Numba intrinsic: called in compiled code as ``take_chunk(queue, run)``.

    Parameters
    ----------
    typingctx : numba typing context
        Supplied by Numba.
    queue : numpy.ndarray
        int64 run counters.
    run : int
        The run whose counter is advanced.

    Returns
    -------
    int
        queue[run] before the increment (int64).
    """
    if not (isinstance(queue, types.Array) and queue.dtype == types.int64 and isinstance(run, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        queue_type, run_type = signature.args
        array = context.make_array(queue_type)(context, builder, args[0])
        index = context.cast(builder, args[1], run_type, types.intp)
        slot = cgutils.get_item_pointer(context, builder, queue_type, array, [index])
        return builder.atomic_rmw("add", slot, llvm_ir.Constant(llvm_ir.IntType(64), 1), "monotonic")

    return types.int64(queue, run), codegen


@intrinsic
def cycle_count(typingctx, queue):
    """The processor's time-stamp counter (llvm.readcyclecounter): ticks at a constant rate.

    The argument, the queue the parallel regions use, only orders the call: Numba's parfor pass moves
    statements that share no array with a region across it.  A Numba intrinsic: called in compiled code as
    ``cycle_count(queue)``.

    Parameters
    ----------
    typingctx : numba typing context
        Supplied by Numba.
    queue : numpy.ndarray
        The parallel regions' queue; only orders the call, not read.

    Returns
    -------
    int
        The counter's value, in ticks (int64).
    """
    if not isinstance(queue, types.Array):
        return None

    def codegen(context, builder, signature, args):
        counter = cgutils.get_or_insert_function(builder.module, llvm_ir.FunctionType(llvm_ir.IntType(64), []),
                                                 "llvm.readcyclecounter")
        return builder.call(counter, [])

    return types.int64(queue), codegen


@njit(cache=True)
def _ticks(queue):
    return cycle_count(queue)


_SECONDS_PER_TICK = []


def seconds_per_tick():
    """Seconds per tick of cycle_count, measured once against time.perf_counter over 20 ms.

    Returns
    -------
    float
        Seconds per tick (the first measurement, kept for the process).
    """
    if not _SECONDS_PER_TICK:
        queue = np.zeros(1, dtype=np.int64)
        _ticks(queue)
        start, ticks = time.perf_counter(), _ticks(queue)
        while time.perf_counter() - start < 0.02:
            pass
        _SECONDS_PER_TICK.append((time.perf_counter() - start) / (_ticks(queue) - ticks))
    return _SECONDS_PER_TICK[0]
