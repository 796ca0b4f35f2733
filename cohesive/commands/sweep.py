"""`cohesive sweep SPEC --out DIR`: run a DEM campaign (a TOML spec) on Dask and gather its table.

Finished runs are skipped and interrupted ones resume from their checkpoints, so the same command
continues a campaign.  Results gather into DIR/table.parquet in the fitting schema.  Exit status: 0 when
every point is done, 1 when a point failed (one line each on stderr, all in DIR/failures.json), 130 after
Ctrl-C or SIGTERM, 2 for a bad argument or spec.
"""
from __future__ import annotations

import math
import signal
import sys
import threading
from pathlib import Path

from cohesive.campaign.spec import load_campaign, with_settings
from cohesive.commands.preflight import check_output_folder, check_scheduler, output_folder, require_clean_tree

from ._common import Bars, add_progress_argument, progress_wanted


def register(subparsers):
    p = subparsers.add_parser("sweep", help="run a DEM campaign on Dask", description=__doc__)
    p.add_argument("spec", help="campaign spec (TOML): [run] settings, [[grid]] and [[points]] tables")
    p.add_argument("--out", required=True, metavar="DIR", help="campaign folder (one sub-folder per run)")
    add_progress_argument(p)
    p.add_argument("--scheduler", metavar="ADDRESS", help="use an existing Dask cluster (e.g. tcp://host:8786)")
    p.add_argument("--workers", type=int, help="local workers (default: one per core)")
    p.add_argument("--N", type=int, help="override the number of grains of every point")
    p.add_argument("--strain", type=float, help="override the strain of every point")
    p.add_argument("--dry-run", action="store_true",
                   help="list the points, their state (done, resumes at the strain its checkpoint reached, to "
                        "run), the core-hours each cost and an estimate of those left (cohesive.campaign.cost); "
                        "run nothing")
    p.add_argument("--allow-dirty", action="store_true",
                   help="run from a git tree with uncommitted changes (each run stores the diff); the spec "
                        "may say allow_dirty = true instead")
    p.set_defaults(func=run)


def _dry_run(campaign, out):
    from cohesive.campaign.cost import campaign_cost
    from cohesive.campaign.sweep import not_done

    reasons = {p.folder: not_done(p, Path(out) / p.folder) for p in campaign.points}
    cost = campaign_cost(campaign, out, done=lambda point, _folder: reasons[point.folder] is None)
    for p in cost.points:
        reason = reasons[p.folder]
        note = "" if reason in (None, "no result yet") else f"  ({reason})"
        if p.state == "done":
            where = f"{p.spent_core_hours:.2f} core-hours"
        else:
            left = cost.core_hours_left(points=[p])
            where = (f"at strain {p.reached:.3g}, " if p.state == "resumes" else "") + (
                f"{p.particle_steps_left:.3g} particle-steps left" if math.isnan(left) else
                f"~{left:.2f} core-hours left")
        print(f"{p.folder:45s} strain {p.strain:g}  {p.state}{note}: {where}")
    print(cost.summary())
    return 0


def _raise_interrupt(signum, _frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


def run(args) -> int:
    from cohesive.campaign.sweep import SweepInterrupted, sweep

    campaign = load_campaign(args.spec)
    overrides = {k: v for k, v in (("N", args.N), ("strain", args.strain)) if v is not None}
    if overrides:
        campaign = with_settings(campaign, **overrides)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers} is out of range; allowed: >= 1")
    if args.dry_run:
        return _dry_run(campaign, args.out)
    check_output_folder(args.out)
    require_clean_tree(args.allow_dirty or campaign.allow_dirty, exclude=[args.out])
    if args.scheduler:
        check_scheduler(args.scheduler)
    main_thread = threading.current_thread() is threading.main_thread()
    if main_thread:  # SIGTERM (a batch system's walltime) stops the sweep like Ctrl-C
        previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        with output_folder(args.out, keep_partial=True) as out:
            bars = Bars(progress_wanted(args))
            report = sweep(campaign, out, scheduler=args.scheduler, n_workers=args.workers,
                           progress=bars.stage("runs"), work=lambda run, planned: bars(
                               "particle-steps", round(100 * run / planned, 1) if planned else 100.0, 100.0))
    except SweepInterrupted as exc:
        r = exc.report
        print(f"cohesive sweep: interrupted; {len(r.finished)} run(s) finished in this sweep"
              + (f" ({', '.join(r.finished)})" if r.finished else "")
              + f", {len(r.unfinished)} not; run the same command to continue them", file=sys.stderr)
        return 143 if r.stopped_by == "SIGTERM" else 130
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
    if report.stale_table is not None:
        print(f"cohesive sweep: {Path(args.out) / 'table.parquet'} was not gathered from {args.spec}: renamed to "
              f"{report.stale_table.name}", file=sys.stderr)
    print(f"{len(report.finished)} run(s) finished, {len(report.skipped)} already done, "
          f"{len(report.failed)} failed, in {report.wall_time_s:.0f} s")
    for folder, error in report.failed.items():
        print(f"failed: {folder}: {error}", file=sys.stderr)
    if report.table is not None:
        print(f"table: {Path(args.out) / 'table.parquet'} ({len(report.table)} rows)")
    return 1 if report.failed else 0
