"""Solve times of the continuum solver: banded steady states and transients (prints figures, asserts nothing).

Run: .venv/bin/python benchmarks/continuum_solve.py [--repeat N]
Target (issue 5): a banded steady state on 800 elements in under 1 s.
"""
from __future__ import annotations

import argparse
import statistics
import time

from continuum import example_flow_curve, flow_curve_from_law, solve_steady, solve_transient
from rheology.laws import LAWS


def timed(repeat, solve):
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = solve()
        times.append(time.perf_counter() - start)
    return min(times), statistics.median(times), result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    example = example_flow_curve()
    macaulay = flow_curve_from_law(LAWS["macaulay"], 20.0, 1e-3)
    cases = [
        ("steady, band start, example law I=0.04 L=80 l=1, 800 el", args.repeat,
         lambda: solve_steady(example, 0.04, 80.0, 1.0, n_elements=800, start="band")),
        ("steady, noise start, example law I=0.04 L=80 l=1, 800 el", args.repeat,
         lambda: solve_steady(example, 0.04, 80.0, 1.0, n_elements=800, start="noise")),
        ("steady, auto, macaulay C=20 K=1e-3 I=0.01 L=100 l=0.5, 1092 el", args.repeat,
         lambda: solve_steady(macaulay, 0.01, 100.0, 0.5, n_elements=1092)),
        ("transient to steady, example law I=0.04 L=40 l=1, 400 el", max(1, args.repeat // 2),
         lambda: solve_transient(example, 0.04, 40.0, 1.0, n_elements=400, t_end=20000.0)),
        ("transient to steady, example law I=0.04 L=80 l=1, 800 el", 1,
         lambda: solve_transient(example, 0.04, 80.0, 1.0, n_elements=800, t_end=20000.0)),
    ]
    print(f"{'case':<66} {'min s':>7} {'median':>7}  result")
    for name, repeat, solve in cases:
        best, median, result = timed(repeat, solve)
        if hasattr(result, "pseudo_steps"):
            detail = (f"mu={result.profile.mu:.6f} dv={result.profile.delta_v:.4f} "
                      f"newton={result.iterations} steps={result.pseudo_steps}")
        else:
            detail = (f"mu={result.profile.mu:.6f} dv={result.profile.delta_v:.4f} steps={result.steps} "
                      f"newton={result.iterations} t_end={result.times[-1]:.0f}")
        print(f"{name:<66} {best:7.3f} {median:7.3f}  {detail}")


if __name__ == "__main__":
    main()
