"""Time to fit each of the six laws, and all six, to a synthetic table of 500 points.

    python benchmarks/fit_laws.py [--points 500] [--repeat 3]

Prints seconds per fit (best of --repeat) and the total for the six laws, plus `compare` (which adds the
cross-validation holding out one (C, K) series at a time, i.e. one more fit per series and law).
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

from rheology.compare import compare
from rheology.fit import fit_law
from rheology.laws import LAWS
from rheology.synthetic import synthetic_table


def table_of(points, seed=0):
    n_I = int(round(points / (3 * 8)))  # 3 K x 8 C x n_I values of I ~ points
    grid = dict(I=np.geomspace(0.005, 0.3, max(n_I, 3)), C=[0, 2, 5, 10, 20, 30, 40, 50], K=[1e-4, 1e-3, 1e-2])
    return synthetic_table("macaulay", dict(b=0.05, I_1=0.03), **grid, noise=0.01, seed=seed).iloc[:points]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=500)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    table = table_of(args.points)
    print(f"{len(table)} points, {os.cpu_count()} cores")
    total = 0.0
    for name in LAWS:
        best = min(_timed(lambda name=name: fit_law(table, name)) for _ in range(args.repeat))
        total += best
        print(f"  {name:>9}: {best * 1e3:8.1f} ms")
    print(f"  all six : {total * 1e3:8.1f} ms")
    print(f"  compare (six fits + cross-validation by series): {_timed(lambda: compare(table)):.2f} s")


def _timed(fn):
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


if __name__ == "__main__":
    main()
