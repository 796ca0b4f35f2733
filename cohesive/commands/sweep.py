"""`cohesive sweep SPEC --out DIR`: run a DEM campaign (a TOML spec) on Dask and gather its table.

Finished runs are skipped and interrupted ones resume from their checkpoints, so the same command
continues a campaign.  Results gather into DIR/table.parquet in the fitting schema.
"""
from __future__ import annotations

import sys
from pathlib import Path

from cohesive.campaign import load_campaign, with_settings


def register(subparsers):
    p = subparsers.add_parser("sweep", help="run a DEM campaign on Dask", description=__doc__)
    p.add_argument("spec", help="campaign spec (TOML): [run] settings, [[grid]] and [[points]] tables")
    p.add_argument("--out", required=True, metavar="DIR", help="campaign folder (one sub-folder per run)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="use an existing Dask cluster (e.g. tcp://host:8786)")
    p.add_argument("--workers", type=int, help="local workers (default: one per core)")
    p.add_argument("--N", type=int, help="override the number of grains of every point")
    p.add_argument("--strain", type=float, help="override the strain of every point")
    p.add_argument("--dry-run", action="store_true", help="list the points and their state, run nothing")
    p.set_defaults(func=run)


def run(args) -> int:
    from cohesive.sweep import is_done, sweep
    from dem.run import CHECKPOINT

    campaign = load_campaign(args.spec)
    overrides = {k: v for k, v in (("N", args.N), ("strain", args.strain)) if v is not None}
    if overrides:
        campaign = with_settings(campaign, **overrides)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers} is out of range; allowed: >= 1")
    if args.dry_run:
        for p in campaign.points:
            folder = Path(args.out) / p.folder
            state = ("done" if is_done(p, folder) else
                     "resumes" if (folder / CHECKPOINT).exists() else "to run")
            print(f"{p.folder:45s} strain {p.strain:g}  {state}")
        return 0
    report = sweep(campaign, args.out, scheduler=args.scheduler, n_workers=args.workers)
    print(f"{len(report.finished)} run(s) finished, {len(report.skipped)} already done, "
          f"{len(report.failed)} failed, in {report.wall_time_s:.0f} s")
    for folder, error in report.failed.items():
        print(f"failed: {folder}: {error}", file=sys.stderr)
    if report.table is not None:
        print(f"table: {args.out}/table.parquet ({len(report.table)} rows)")
    return 1 if report.failed else 0
