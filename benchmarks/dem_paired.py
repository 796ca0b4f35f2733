"""Paired throughput of this tree's DEM engine against another checkout's, in one process, interleaved.

    NUMBA_CACHE_DIR=/tmp/numba_paired .venv/bin/python benchmarks/dem_paired.py --baseline-root ../main \
        [--cohesion 0] [--size 10000] [--pairs 12] [--steps 300]

The other checkout's ``dem`` package is imported under the name ``dem_baseline`` (its relative imports stay
inside it), so both engines advance copies of the same sheared state (out/dem_throughput/C<C>_N10000.npz,
made by benchmarks/dem_throughput.py; ``--size`` picks another of its sizes) in alternating calls of
``--steps`` steps on one thread: a machine whose load drifts slows both alike, which a measurement per
process cannot promise on a busy machine.  Prints both rates per call, the median and mean of the per-pair
ratios (this tree / baseline) of the rates per wall second and per CPU second (time.process_time: the time
the process waits for a core on a shared machine does not count), and whether the two trajectories agree
bit for bit at the end (they must for plane shear, body_force = 0).  Set NUMBA_CACHE_DIR so that compiling
the baseline writes nothing into its checkout.
"""
from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def load_baseline(root):
    package = Path(root).resolve() / "dem"
    spec = importlib.util.spec_from_file_location("dem_baseline", package / "__init__.py",
                                                  submodule_search_locations=[str(package)])
    module = importlib.util.module_from_spec(spec)
    sys.modules["dem_baseline"] = module
    spec.loader.exec_module(module)
    return module


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline-root", required=True, help="checkout holding the baseline's dem package")
    parser.add_argument("--cohesion", type=float, default=0.0, help="C of the saved state (0 or 10)")
    parser.add_argument("--size", type=int, default=10000, help="N of the saved state (2500, 10000, ...)")
    parser.add_argument("--pairs", type=int, default=12, help="pairs of timed calls")
    parser.add_argument("--steps", type=int, default=300, help="steps per timed call")
    args = parser.parse_args()
    import dem as current

    baseline = load_baseline(args.baseline_root)
    with np.load(ROOT / "out" / "dem_throughput" / f"C{args.cohesion:g}_N{args.size}.npz", allow_pickle=False) as data:
        fields = {k: data[k] for k in data.files}
    engines = {}
    for name, module in (("this tree", current), ("baseline", baseline)):
        state = module.State.from_dict(dict(fields))
        params = module.ShearParams.from_numbers(0.07, args.cohesion, 1e-3, N=state.n_grains, seed=0)
        warm = state.copy()
        module.advance(warm, params, 20, threads=1)   # compile or load the cache, untimed
        engines[name] = (module, state, params)
    rates = {name: [] for name in engines}
    cpu_rates = {name: [] for name in engines}
    for k in range(args.pairs):
        for name in (("this tree", "baseline") if k % 2 == 0 else ("baseline", "this tree")):
            module, state, params = engines[name]
            start, cpu = time.perf_counter(), time.process_time()
            module.advance(state, params, args.steps, threads=1)
            rates[name].append(args.steps * state.n_grains / (time.perf_counter() - start))
            cpu_rates[name].append(args.steps * state.n_grains / (time.process_time() - cpu))
    for name, values in rates.items():
        print(f"{name:10s} p-steps/s: " + " ".join(f"{v:.3g}" for v in values))
    for label, got in (("wall", rates), ("CPU", cpu_rates)):
        ratio = np.array(got["this tree"]) / np.array(got["baseline"])
        print(f"N = {args.size}, C = {args.cohesion:g}: ratio this tree/baseline per pair, per {label} second: median "
              f"{np.median(ratio):.3f}, mean {ratio.mean():.3f} +- {ratio.std(ddof=1) / np.sqrt(ratio.size):.3f}")
    same = np.array_equal(engines["this tree"][1].gear_pos, engines["baseline"][1].gear_pos)
    print(f"trajectories bit-identical: {same}")


if __name__ == "__main__":
    main()
