"""`cohesive map`: where homogeneous plane shear is linearly unstable over a grid of (I, C) at fixed K.

Unstable where -I mu'(I) > l^2 (2 pi/L)^2 (continuum.stability), mu' the total slope of the law at
fixed C and K and L = H the cell period.  --out DIR writes banding_map.json and banding_map.png.
"""
from __future__ import annotations

import math
import time

import numpy as np

from cohesive.commands.limits import check_numbers
from cohesive.commands.predict import add_law_arguments, fitted_domain, law_and_values, output_folder
from cohesive.commands.preflight import check_output_folder
from cohesive.errors import UsageError
from continuum import banding_map
from continuum.plots import plot_banding_map
from rheology.provenance import atomic_write_json, provenance, save_figure

from ._common import add_format_argument


def register(subparsers):
    p = subparsers.add_parser("map", help="banding map: the linearly unstable region over (I, C) at fixed K",
                              description=__doc__)
    add_law_arguments(p)
    p.add_argument("--K", type=float, required=True, help="softness (> 0)")
    p.add_argument("--I-range", type=float, nargs=2, default=(1e-3, 0.5), metavar=("MIN", "MAX"),
                   help="inertial numbers, log-spaced (default 1e-3 0.5)")
    p.add_argument("--C-range", type=float, nargs=2, default=(0.0, 50.0), metavar=("MIN", "MAX"),
                   help="cohesion numbers, linearly spaced (default 0 50)")
    p.add_argument("--n-I", type=int, default=60, help="points in I (default 60)")
    p.add_argument("--n-C", type=int, default=51, help="points in C (default 51)")
    p.add_argument("--L", type=float, default=100.0, help="cell period L = H in grain diameters (default 100)")
    p.add_argument("--l", type=float, default=0.5, help="regularisation length l = A d (default 0.5)")
    p.add_argument("--out", metavar="DIR", help="write banding_map.json and banding_map.png to DIR")
    add_format_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    law, values = law_and_values(args)
    (I_lo, I_hi), (C_lo, C_hi) = args.I_range, args.C_range
    if not (0 < I_lo < I_hi and math.isfinite(I_hi)):
        raise UsageError(f"--I-range {I_lo:g} {I_hi:g} is out of range; allowed: 0 < MIN < MAX")
    if not (0 <= C_lo <= C_hi and math.isfinite(C_hi)):
        raise UsageError(f"--C-range {C_lo:g} {C_hi:g} is out of range; allowed: 0 <= MIN <= MAX")
    for name in ("n_I", "n_C"):
        if not 1 <= getattr(args, name) <= 2000:
            raise UsageError(f"--{name.replace('_', '-')} = {getattr(args, name)} is out of range; allowed: 1 to 2000")
    check_numbers(0.0, args.K)
    corners = np.array([(i, c) for i in (I_lo, I_hi) for c in (C_lo, C_hi)])
    fitted_domain(args, law, values, corners[:, 0], corners[:, 1], np.full(4, args.K),
                  f"the map over I {I_lo:g}-{I_hi:g}, C {C_lo:g}-{C_hi:g} at K = {args.K:g}")
    for option, value in (("--L", args.L), ("--l", args.l)):
        if not (math.isfinite(value) and value > 0):
            raise UsageError(f"{option} = {value} is out of range; allowed: {option} > 0")
    if args.out:
        check_output_folder(args.out)
    with output_folder(args.out) as out:
        return _map(args, law, values, out, (I_lo, I_hi), (C_lo, C_hi))


def _map(args, law, values, out, I_range, C_range) -> int:
    (I_lo, I_hi), (C_lo, C_hi) = I_range, C_range
    started = time.perf_counter()
    bmap = banding_map(law, np.geomspace(I_lo, I_hi, args.n_I), np.linspace(C_lo, C_hi, args.n_C), args.K,
                       args.l, args.L, values)
    unstable = bmap.unstable
    print(f"{law.name} at K = {args.K:g}, L = H = {args.L:g} d, l = {args.l:g} d: unstable where "
          f"-I mu' > l^2 (2 pi/L)^2 = {bmap.threshold:.4g}; {unstable.mean():.1%} of the grid is unstable")
    for j, C in enumerate(bmap.C):
        rows = bmap.I[unstable[:, j]]
        if rows.size:
            print(f"  C = {C:8.4g}: unstable for {rows.min():.4g} <= I <= {rows.max():.4g} (grid points)")
    if out is not None:
        atomic_write_json(out / "banding_map.json", {
            "law": law.name, "params": law.resolve(values), "K": args.K, "L": args.L, "l": args.l,
            "threshold": bmap.threshold, "I": bmap.I.tolist(), "C": bmap.C.tolist(),
            "drive": bmap.drive.tolist(), "unstable": unstable.tolist(),
            "provenance": provenance(wall_time_s=time.perf_counter() - started)})
        save_figure(plot_banding_map(bmap), out / "banding_map.png", args.format)
    return 0
