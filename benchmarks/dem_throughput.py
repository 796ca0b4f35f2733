"""Throughput of the DEM engine in steady shear: particle-steps per second, by size, cohesion, threads, load.

    .venv/bin/python benchmarks/dem_throughput.py [--sizes 2500 10000 40000 160000] [--cohesion 0 10]
        [--threads 1 2 auto] [--busy] [--seconds 3] [--baseline REV] [--fresh]

Cases: I = 0.07, K = 1e-3 and C = 0 or 10 (Z about 2 and 3.4), pressure control and Gear included.  A
sheared N = 2,500 state is made once per C (fast barostat compaction, then shear at the seed's eta_b) and
tiled 2 x 2, 4 x 4 and 8 x 8 for 10^4, 4 10^4 and 1.6 10^5 grains (the tiling respects the Lees-Edwards
lattice: the copy one cell up sits at x + delta and moves faster by gdot H), then sheared a little; the
states are kept in out/dem_throughput/ (--fresh makes them again).

Every measurement runs in its own process (benchmarks/dem_bench_driver.py) from the same saved state:
``1`` and ``2`` are fixed thread counts, ``auto`` is advance(threads=None), the engine's measured choice
between 1 and 2 threads (dem.threads), which is what ``cohesive shear`` uses.  The steps are advanced in
calls of max(100, 2e6/N) steps (``cohesive shear`` advances a sample of 101 steps at a time at I = 0.07);
the first call (compilation, or loading Numba's cache) is not timed.  ``--busy`` measures every case a
second time while one competing CPU-bound process runs (started before, stopped after each measurement).
``--baseline REV`` checks out REV (git archive, into the temporary folder) and measures it with the same
driver right after each case, in alternating order, so that drifts of the machine's load fall on both;
ratios are this tree / REV.  The
load average is printed at the start and at the end.  The time split per sub-step is in ns per
particle-step (1 thread, idle).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import dem  # noqa: E402
from dem import ShearParams, advance, build_pair_list, new_state  # noqa: E402

STATE_DIR = Path("out/dem_throughput")
DRIVER = Path(__file__).resolve().parent / "dem_bench_driver.py"
BUSY = "while True:\n    pass\n"


def load_average():
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def sheared_base(cohesion, n=2500, seed=0):
    """A sheared state of n grains at the benchmark's (I, C, K)."""
    params = ShearParams.from_numbers(0.07, cohesion, 1e-3, N=n, seed=seed)
    state = dem.prepare(params)
    advance(state, dataclasses.replace(params, eta_b=0.5), 12000)   # compaction at a fast barostat
    advance(state, params, 3000)                                     # then the seed's eta_b
    return state, params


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


def state_files(sizes, cohesions, fresh):
    """{(N, C): path} of the sheared states, made where missing (or all with fresh)."""
    STATE_DIR.mkdir(parents=True, exist_ok=True)
    files = {}
    for cohesion in cohesions:
        base = None
        for n in sizes:
            path = STATE_DIR / f"C{cohesion:g}_N{n}.npz"
            files[n, cohesion] = path.resolve()
            if path.exists() and not fresh:
                continue
            start = time.perf_counter()
            if base is None:
                base, params = sheared_base(cohesion)
            copies = int(round(np.sqrt(n / base.n_grains)))
            if copies**2 * base.n_grains != n:
                raise SystemExit(f"size {n} is not 2,500 times a square number")
            state, big = (base.copy(), params) if copies == 1 else tiled(base, params, copies)
            advance(state, big, 300)           # history and list rebuilt after the tiling
            np.savez(path, **state.to_dict())
            print(f"  made {path} in {time.perf_counter() - start:.1f} s (Z = "
                  f"{dem.observables.coordination_number(state):.2f})", flush=True)
    return files


def export_revision(rev):
    """A checkout of REV's files (git archive) in the temporary folder; kept for the next invocation."""
    sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", rev], check=True, capture_output=True,
                         text=True).stdout.strip()
    folder = Path(tempfile.gettempdir()) / f"cohesive-rheology-baseline-{sha}"
    if not (folder / "dem" / "__init__.py").exists():
        folder.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", sha], check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return sha, folder


def measure(engine, path, cohesion, threads, seconds, busy, split):
    """One driver run; the competing process, if busy, runs from before its start to after its end."""
    competitor = subprocess.Popen([sys.executable, "-c", BUSY]) if busy else None
    try:
        command = [sys.executable, str(DRIVER), "--engine", str(engine), "--state", str(path), "--cohesion",
                   str(cohesion), "--threads", str(threads), "--seconds", str(seconds)] + (["--split"] if split else [])
        done = subprocess.run(command, capture_output=True, text=True)
    finally:
        if competitor is not None:
            competitor.kill()
            competitor.wait()
    if done.returncode != 0:
        raise SystemExit(f"driver failed for {engine} {path} threads={threads}:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def print_split(rows, baseline):
    print("\ntime split, 1 thread, idle (ns per particle-step):")
    for key, (mine, old) in rows.items():
        n, cohesion = key
        parts = "  ".join(f"{name} {seconds * 1e9:5.1f}" for name, seconds in mine["split"].items())
        print(f"  N={n:<7} C={cohesion:<3g} this tree: {parts}  | total {1e9 / mine['rate']:5.1f}")
        if old is not None:
            parts = "  ".join(f"{name} {seconds * 1e9:5.1f}" for name, seconds in old["split"].items())
            print(f"  {'':<15}  {baseline}: {parts}  | total {1e9 / old['rate']:5.1f}")


def summary(results, sizes, cohesions, baseline):
    """The issue's criteria, from this run's numbers."""
    print("\nsummary (this tree):")
    for cohesion in cohesions:
        one = {n: results[n, cohesion, "idle", "1"][0]["rate"] for n in sizes if (n, cohesion, "idle", "1") in results}
        if len(one) > 1:
            cost = {n: 1e9 / r for n, r in one.items()}
            print(f"  C={cohesion:g}: cost per particle-step, 1 thread: "
                  + ", ".join(f"N={n} {c:.1f} ns" for n, c in cost.items())
                  + f"; largest/smallest {max(cost.values()) / min(cost.values()):.2f}")
        for n in sizes:
            line = []
            for load in ("idle", "busy"):
                r1 = results.get((n, cohesion, load, "1"))
                for t in ("2", "auto"):
                    rt = results.get((n, cohesion, load, t))
                    if r1 and rt:
                        line.append(f"{load} {t}/1 = {rt[0]['rate'] / r1[0]['rate']:.2f}")
            if baseline:
                r1 = results.get((n, cohesion, "idle", "1"))
                if r1 and r1[1]:
                    line.append(f"1 thread vs {baseline} = {r1[0]['rate'] / r1[1]['rate']:.2f}x")
            if line:
                print(f"  C={cohesion:g} N={n}: " + "; ".join(line))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2500, 10000, 40000, 160000])
    parser.add_argument("--cohesion", type=float, nargs="+", default=[0.0, 10.0])
    parser.add_argument("--threads", nargs="+", default=["1", "2", "auto"])
    parser.add_argument("--seconds", type=float, default=3.0, help="timed seconds per measurement")
    parser.add_argument("--busy", action="store_true", help="also measure with one competing CPU-bound process")
    parser.add_argument("--baseline", metavar="REV", help="also measure revision REV, in the same invocation")
    parser.add_argument("--fresh", action="store_true", help="make the sheared states again (else out/)")
    args = parser.parse_args()
    print(f"cores: {os.cpu_count()}  numba threads: {numba.config.NUMBA_NUM_THREADS}  load average at start: "
          f"{load_average()}", flush=True)
    files = state_files(args.sizes, args.cohesion, args.fresh)
    baseline, old_engine = export_revision(args.baseline) if args.baseline else (None, None)
    loads = ["idle", "busy"] if args.busy else ["idle"]
    head = f"{'N':>7} {'C':>3} {'load':>4} {'threads':>7} {'p-steps/s':>10} {'pairs/N':>7} {'rebuild':>7} {'Z':>5}"
    if baseline:
        head += f" {baseline + ' p-steps/s':>20} {'ratio':>6}"
    print(head + "  thread choice", flush=True)
    results, splits, turn = {}, {}, 0
    for n in args.sizes:
        for cohesion in args.cohesion:
            for load in loads:
                for threads in args.threads:
                    split = load == "idle" and threads == "1"
                    engines = [ROOT] + ([old_engine] if baseline else [])
                    order = engines if turn % 2 == 0 else engines[::-1]
                    turn += 1
                    got = {e: measure(e, files[n, cohesion], cohesion, threads, args.seconds, load == "busy", split)
                           for e in order}
                    mine, old = got[ROOT], got.get(old_engine)
                    results[n, cohesion, load, threads] = (mine, old)
                    if split:
                        splits[n, cohesion] = (mine, old)
                    line = (f"{n:>7} {cohesion:>3g} {load:>4} {threads:>7} {mine['rate']:>10.3e} "
                            f"{mine['pairs_per_grain']:>7.2f} {mine['rebuild_every']:>5.0f} st "
                            f"{mine['coordination']:>5.2f}")
                    if old is not None:
                        line += f" {old['rate']:>20.3e} {mine['rate'] / old['rate']:>6.2f}"
                    if mine["thread_costs"]:
                        costs = mine["thread_costs"]
                        line += "  " + ", ".join(f"{t}: {c * 1e9:.1f} ns" for t, c in sorted(costs.items()))
                    print(line, flush=True)
    print_split(splits, baseline)
    summary(results, args.sizes, args.cohesion, baseline)
    print(f"load average at the end: {load_average()}")


if __name__ == "__main__":
    main()
