"""Throughput of the DEM engine in steady shear: particle-steps per second on 1 and 2 threads.

    .venv/bin/python benchmarks/dem_throughput.py [--sizes 2500 10000 40000] [--seconds 3] [--threads 1 2]

Case: I = 0.07, C = 0, K = 1e-3 (the issue's), pressure control and Gear included.  A sheared N = 2,500
state is made once (fast barostat compaction, then shear at the seed's eta_b), then tiled 2 x 2 and 4 x 4
for 10,000 and 40,000 grains (the tiling respects the Lees-Edwards lattice: the copy one cell up sits at
x + delta and moves faster by gdot H), and each size is sheared a little before it is timed.  The first
call of the kernels (compilation, or loading them from Numba's cache) is timed and printed apart.

Two threads pay off only when two cores are free: with the OpenMP layer every parallel region (two per
step) waits for both threads, so a core shared with another busy process makes 2 threads many times
slower than 1; with TBB (``pip install tbb``, NUMBA_THREADING_LAYER=tbb) the idle thread's chunks are
taken over and 2 threads are never much slower than 1.  Check the load printed first.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import time
from pathlib import Path

import numba
import numpy as np

import dem
from dem import ShearParams, State, advance, build_pair_list, new_state
from dem.plane_shear import kernel_constants
from dem.timestep import run_steps


BASE_FILE = Path("out/dem_throughput_base_{n}.npz")


def sheared_base(n=2500, seed=0, remake=False):
    """A sheared state of n grains at the benchmark's (I, C, K); kept in out/ for the next run."""
    params = ShearParams.from_numbers(0.07, 0.0, 1e-3, N=n, seed=seed)
    path = Path(str(BASE_FILE).format(n=n))
    if path.exists() and not remake:
        with np.load(path) as fields:
            try:
                return State.from_dict(fields), params
            except ValueError:      # written by an older State: make it again
                pass
    state = dem.prepare(params)
    advance(state, dataclasses.replace(params, eta_b=0.5), 12000)   # compaction at a fast barostat
    advance(state, params, 3000)                                     # then the seed's eta_b
    path.parent.mkdir(exist_ok=True)
    np.savez(path, **state.to_dict())
    return state, params


def profile(state, params, steps=600):
    """Where the time of one thread goes: rebuilds, grain passes (predict, correct), pair pass."""
    numba.set_num_threads(1)
    work = state.copy()
    start = time.perf_counter()
    advance(work, params, steps, threads=1)
    total = time.perf_counter() - start
    rebuilds = work.rebuilds - state.rebuilds
    build = state.copy()
    start = time.perf_counter()
    for _ in range(3):
        build_pair_list(build, params)
    per_build = (time.perf_counter() - start) / 3
    # the same steps with an empty pair list: predictor, dilation, corrector, remap, reductions only
    bare = state.copy()
    empty = np.zeros(0, dtype=np.int32)
    grains = (bare.gear_pos, bare.gear_rot, 0.5 * bare.diameter, bare.mass, bare.inertia, bare.build_position)
    pairs = (empty, empty, np.zeros(bare.n_grains + 1, dtype=np.int64), np.zeros(bare.n_grains + 1, dtype=np.int64),
             np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0, dtype=np.uint8), np.zeros((0, 4)))
    box = np.array([bare.width, bare.height, 0.0, bare.shift, params.P0, bare.height, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    consts = kernel_constants(params, bare)
    consts = consts[:9] + (1e9,) + consts[10:]     # no rebuild
    run_steps(1, grains, pairs, box, consts, np.zeros((2, 2)), np.zeros(7))
    start = time.perf_counter()
    run_steps(steps, grains, pairs, box, consts, np.zeros((2, 2)), np.zeros(7))
    grain_passes = time.perf_counter() - start
    pair_pass = total - grain_passes - rebuilds * per_build
    n = state.n_grains
    print(f"profile, N = {n}, 1 thread, {steps} steps: {total / steps * 1e6:.0f} us/step = "
          f"{total / steps / n * 1e9:.0f} ns per particle-step")
    for name, t in (("pair pass (forces, history, stress) + force gather", pair_pass),
                    ("grain passes (predict, dilate, correct, remap, kinetic stress)", grain_passes),
                    (f"pair-list rebuilds ({rebuilds}, {per_build * 1e3:.1f} ms each)", rebuilds * per_build)):
        print(f"  {name:<66} {t / total:6.1%}  {t / steps / n * 1e9:6.0f} ns/particle-step")


def tiled(state, params, copies):
    """The state repeated copies x copies times; history dropped (rebuilt by the warm-up shear)."""
    width, height, shift = state.width, state.height, state.shift
    jump = params.shear_rate * height
    xy, v = state.gear_pos[:, 0, :], state.gear_pos[:, 1, :] / params.dt
    pos, vel, diam, omega = [], [], [], []
    for row in range(copies):
        for col in range(copies):
            pos.append(np.column_stack((xy[:, 0] + col * width + row * shift, xy[:, 1] + row * height)))
            vel.append(v + np.array([row * jump, 0.0]))
            diam.append(state.diameter)
            omega.append(state.gear_rot[:, 1] / params.dt)
    vel = np.concatenate(vel)
    vel[:, 0] -= vel[:, 0].mean()
    big = dataclasses.replace(params, n_grains=state.n_grains * copies**2, width=width * copies)
    out = new_state(np.concatenate(diam), np.concatenate(pos), vel, big.width, height * copies,
                    angular_velocity=np.concatenate(omega), dt=params.dt)
    out.shift = (copies * shift) % big.width
    build_pair_list(out, big)
    return out, big


def throughput(state, params, threads, seconds):
    """Particle-steps per second over at least `seconds` of stepping (rebuilds included)."""
    chunk = max(20, int(2e6 / state.n_grains))
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        advance(state, params, chunk, threads=threads)
        steps += chunk
    elapsed = time.perf_counter() - start
    return state.n_grains * steps / elapsed, steps, elapsed


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2500, 10000, 40000])
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--profile", action="store_true", help="also break the time of one thread down")
    parser.add_argument("--fresh", action="store_true", help="remake the sheared base state (else out/)")
    args = parser.parse_args()
    print(f"cores: {os.cpu_count()}  numba threads available: {numba.config.NUMBA_NUM_THREADS}  "
          f"load average: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    start = time.perf_counter()
    probe, probe_params = sheared_base(n=300, remake=True)
    advance(probe, probe_params, 1, threads=1)
    advance(probe, probe_params, 1, threads=min(2, numba.config.NUMBA_NUM_THREADS))
    print(f"first kernel calls (compile or cache load) + a 300-grain run: {time.perf_counter() - start:.1f} s; "
          f"threading layer: {numba.threading_layer()}")
    start = time.perf_counter()
    base, params = sheared_base(remake=args.fresh)
    print(f"sheared 2,500-grain base state made in {time.perf_counter() - start:.1f} s "
          f"(phi = {dem.observables.solid_fraction(base):.3f}, Z = {dem.observables.coordination_number(base):.2f})")
    print(f"{'N':>7} {'threads':>7} {'particle-steps/s':>17} {'steps':>7} {'s':>5} {'pairs/N':>7} {'rebuild every':>13}")
    for n in args.sizes:
        copies = int(round(np.sqrt(n / base.n_grains)))
        state, big = (base.copy(), params) if copies == 1 else tiled(base, params, copies)
        advance(state, big, 1000)      # warm-up shear: history and list rebuilt
        if args.profile:
            profile(state, big)
        for threads in args.threads:
            r0, s0 = state.rebuilds, state.step
            rate, steps, elapsed = throughput(state, big, threads, args.seconds)
            every = (state.step - s0) / max(state.rebuilds - r0, 1)
            print(f"{state.n_grains:>7} {threads:>7} {rate:>17.3e} {steps:>7} {elapsed:>5.1f} "
                  f"{state.n_pairs / state.n_grains:>7.2f} {every:>10.0f} st", flush=True)
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
