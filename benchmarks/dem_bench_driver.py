"""One throughput measurement of a DEM engine, run in a subprocess by benchmarks/dem_throughput.py.

    python benchmarks/dem_bench_driver.py --engine ROOT --state FILE --cohesion C --threads 1|2|auto \
        --seconds S [--split]

ROOT is the folder whose ``dem`` package is measured (this repository, or a checkout of an older
revision), so the same harness drives today's engine and the baseline's.  It uses only what every
revision since 4eeca42 has: ``dem.State.from_dict``, ``dem.ShearParams``, ``dem.advance(threads=...)``,
``dem.build_pair_list``; the time split comes from ``advance(timers=...)`` where the engine has it, and
otherwise from the older subtractive profile (steps with an empty pair list give the grain passes).
Prints one JSON object on stdout.
"""
from __future__ import annotations

import argparse
import dataclasses
import inspect
import json
import os
import sys
import time


def parse():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engine", required=True, help="folder holding the dem package to measure")
    parser.add_argument("--state", required=True, help="sheared state (.npz of State.to_dict)")
    parser.add_argument("--cohesion", type=float, required=True, help="C of the state")
    parser.add_argument("--threads", required=True, help="1, 2, ... (a fixed count) or auto (engine's choice)")
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--split", action="store_true", help="also the time per part of the work")
    return parser.parse_args()


def old_split(dem, np, state, params, steps=300):
    """Seconds per particle-step of rebuilds, grain passes and pair pass of an engine without timers."""
    import numba

    from dem.plane_shear import kernel_constants
    from dem.timestep import run_steps

    numba.set_num_threads(1)
    work = state.copy()
    start = time.perf_counter()
    dem.advance(work, params, steps, threads=1)
    total = time.perf_counter() - start
    rebuilds = work.rebuilds - state.rebuilds
    build = state.copy()
    start = time.perf_counter()
    for _ in range(3):
        dem.build_pair_list(build, params)
    per_build = (time.perf_counter() - start) / 3
    bare = state.copy()     # the same steps with an empty pair list: grain passes only
    empty = np.zeros(0, dtype=np.int32)
    grains = (bare.gear_pos, bare.gear_rot, 0.5 * bare.diameter, bare.mass, bare.inertia, bare.build_position)
    first = np.zeros(bare.n_grains + 1, dtype=np.int64)
    pairs = (empty, empty, first, first.copy(), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0, dtype=np.uint8),
             np.zeros((0, 4)))
    box = np.array([bare.width, bare.height, 0.0, bare.shift, params.P0, bare.height, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    consts = kernel_constants(params, bare)
    consts = consts[:9] + (1e9,) + consts[10:]     # no rebuild
    run_steps(1, grains, pairs, box, consts, np.zeros((2, 2)), np.zeros(7))
    start = time.perf_counter()
    run_steps(steps, grains, pairs, box, consts, np.zeros((2, 2)), np.zeros(7))
    grain = time.perf_counter() - start
    per = steps * state.n_grains
    return {"pair pass": (total - grain - rebuilds * per_build) / per, "grain passes": grain / per,
            "pair-list rebuilds": rebuilds * per_build / per}


def main():
    args = parse()
    sys.path.insert(0, os.path.abspath(args.engine))
    import numba
    import numpy as np

    import dem

    with np.load(args.state) as fields:
        state = dem.State.from_dict(fields)
    params = dataclasses.replace(dem.ShearParams.from_numbers(0.07, args.cohesion, 1e-3, N=2500, seed=0),
                                 n_grains=state.n_grains, width=state.width)
    if args.threads == "auto":
        threads = None
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    else:
        threads = int(args.threads)
    has_timers = "timers" in inspect.signature(dem.advance).parameters
    chunk = max(100, int(2e6 / state.n_grains))    # >= a sample of `cohesive shear` at I = 0.07 (101 steps)
    start = time.perf_counter()
    dem.advance(state, params, chunk, threads=threads)         # compilation or cache, first thread choice
    warm_up = time.perf_counter() - start
    split = {}
    if args.split and not has_timers:
        split = old_split(dem, np, state, params)
    timers = None
    if has_timers:
        from dem.plane_shear import TIMER_FIELDS
        timers = np.zeros(len(TIMER_FIELDS))
    steps, rebuilds0, cpu0 = 0, state.rebuilds, time.process_time()
    start = time.perf_counter()
    while time.perf_counter() - start < args.seconds:
        if timers is None:
            dem.advance(state, params, chunk, threads=threads)
        else:
            dem.advance(state, params, chunk, threads=threads, timers=timers)
        steps += chunk
    elapsed = time.perf_counter() - start
    cpu = time.process_time() - cpu0
    per = steps * state.n_grains
    if args.split and timers is not None:
        split = {name: float(seconds) / per for name, seconds in zip(TIMER_FIELDS, timers)}
        split["outside the kernel"] = max(0.0, elapsed / per - sum(split.values()))
    chosen = None
    if threads is None and hasattr(dem, "threads") and hasattr(dem.threads, "thread_choice"):
        most = numba.get_num_threads()
        choice = dem.threads.thread_choice(state.n_grains, 1 if state.n_grains < dem.plane_shear.SERIAL_BELOW else most)
        chosen = {str(k): v for k, v in choice.cost.items()}
    print(json.dumps({"rate": per / elapsed, "steps": steps, "elapsed": elapsed, "cpu": cpu, "warm_up": warm_up,
                      "pairs_per_grain": state.n_pairs / state.n_grains,
                      "rebuild_every": steps / max(state.rebuilds - rebuilds0, 1),
                      "coordination": float(dem.observables.coordination_number(state)),
                      "split": split, "thread_costs": chosen, "layer": numba.threading_layer()}))


if __name__ == "__main__":
    main()
