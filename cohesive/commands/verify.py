"""`cohesive verify [TABLE] [--out DIR]`: the main job, the whole DEM -> law -> continuum loop on a table.

Fits all six laws to the steady homogeneous rows under an error model with a fitted floor and ranks them
(AICc, grouped cross-validation, bootstrap win shares), reproduces the seed's figure 1 and reconciles it
with the full Macaulay fit, decides each of the seed's section-3 claims by bootstrap over the runs and
checks every verdict under fixed error floors and leave-one-series-out, predicts with the best law and the
continuum solver the Delta v of every DEM point beside the DEM's own, and writes a Markdown report with its
figures into DIR (default out/verify).
"""
from __future__ import annotations

from pathlib import Path

from continuum.steady import DEFAULT_LENGTH

from ._common import Bars, add_format_argument, add_model_arguments, add_progress_argument, error_model, progress_wanted

DEFAULT_NAME = "data/dem/table.parquet"  # how reports name the default table: never this machine's path
DEFAULT_TABLE = Path(__file__).resolve().parents[2] / DEFAULT_NAME


def register(subparsers):
    p = subparsers.add_parser("verify", help="fit, compare, decide the claims, predict banding and report (the main job)",
                              description=__doc__)
    p.add_argument("table", nargs="?", default=None,
                   help="CSV or Parquet table (default: the shipped DEM dataset, data/dem/table.parquet)")
    p.add_argument("--out", default="out/verify", metavar="DIR", help="output folder (default out/verify)")
    p.add_argument("--length", type=float, default=None,
                   help="continuum regularisation length l in d (default: measured from the DEM's band widths, "
                        f"else {DEFAULT_LENGTH:g})")
    p.add_argument("--folds", type=int, default=None,
                   help="cross-validation folds of whole (C, K) series (default: one series per fold)")
    p.add_argument("--laws", nargs="+", metavar="LAW", help="laws to compare (default: all six)")
    add_model_arguments(p, bootstrap=200)
    add_format_argument(p)
    add_progress_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import pandas as pd

    from cohesive.preflight import check_output_folder, output_folder
    from cohesive.verify import verify
    from rheology.table import load_table

    check_output_folder(args.out)
    source = args.table or DEFAULT_NAME  # as given (relative), for report.md and fits.json
    table = load_table(args.table or DEFAULT_TABLE)
    with output_folder(args.out) as out:
        report = verify(table, out, source=source, laws=args.laws, folds=args.folds, length=args.length,
                        seed=args.seed, bootstrap=args.bootstrap, error_model=error_model(args),
                        homogeneous_only=not args.all_rows, steady_only=not args.all_rows, progress=Bars(progress_wanted(args)),
                        formats=args.format)
    dropped = len(report.left_out) + len(report.banded)
    print(f"{len(table) - dropped} of {len(table)} rows fitted; dropped {len(report.left_out)} unsteady and "
          f"{len(report.banded)} banded" + ("" if args.all_rows else " (--all-rows keeps them)"))
    shown = ["law", "nvarys", "floor", "aicc", "akaike_weight", "win_share", "cv_rmse", "cv_nll", "warnings"]
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.precision", 4):
        print(report.comparison[shown].to_string(index=False))
    print(report.headline.replace("**", ""))
    if report.slope_fit is not None and report.reconciliation is not None:
        s = report.slope_fit
        print(f"figure 1 at K = {s.K:g}: b = {s.b:.4g}, I_1 = {s.I_1:.4g}; "
              f"{'agrees' if report.reconciliation.agree else 'disagrees'} with the full Macaulay fit "
              f"({report.reconciliation.reason})")
    for v in report.claims:
        p = "n/a" if v.p is None else f"{v.p:.3f}"
        flips = f", flipped by {', '.join(v.flipped_by)}" if v.flipped_by else ""
        print(f"{v.decision:>9} (p = {p}, {v.evaluated}/{v.B}{flips}): {v.statement}")
    if report.agreement is not None:
        print(f"continuum and DEM agree on banding for {100 * report.agreement:.0f} % of the points")
    print(f"report: {Path(args.out) / 'report.md'} ({report.seconds['total']:.0f} s)")
    return 0
