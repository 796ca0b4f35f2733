"""`cohesive verify [TABLE] [--out DIR]`: the main job, the whole DEM -> law -> continuum loop on a table.

Fits all six laws and ranks them, reproduces the seed's figure 1, checks the seed's section-3 claims on the
data, predicts with the best law and the continuum solver the Delta v of every DEM point beside the DEM's
own, and writes a Markdown report with its figures into DIR (default out/verify).
"""
from __future__ import annotations

from pathlib import Path

from continuum.steady import DEFAULT_LENGTH

DEFAULT_NAME = "data/dem/table.parquet"  # how reports name the default table: never this machine's path
DEFAULT_TABLE = Path(__file__).resolve().parents[2] / DEFAULT_NAME


def register(subparsers):
    p = subparsers.add_parser("verify", help="fit, compare, predict banding and report (the main job)",
                              description=__doc__)
    p.add_argument("table", nargs="?", default=None,
                   help="CSV or Parquet table (default: the shipped DEM dataset, data/dem/table.parquet)")
    p.add_argument("--out", default="out/verify", metavar="DIR", help="output folder (default out/verify)")
    p.add_argument("--length", type=float, default=None,
                   help="continuum regularisation length l in d (default: measured from the DEM's band widths, "
                        f"else {DEFAULT_LENGTH:g})")
    p.add_argument("--folds", type=int, default=5, help="cross-validation folds (default 5)")
    p.add_argument("--laws", nargs="+", metavar="LAW", help="laws to compare (default: all six)")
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
        report = verify(table, out, source=source, laws=args.laws, folds=args.folds, length=args.length)
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.precision", 4):
        print(report.comparison.to_string(index=False))
    if report.slope_fit is not None:
        s = report.slope_fit
        print(f"\nfigure 1 at K = {s.K:g}: b = {s.b:.4g}, I_1 = {s.I_1:.4g}, R^2 = {s.r_squared:.4f}")
    for claim in report.claims:
        print(f"{'holds' if claim.holds else 'does NOT hold'}: {claim.statement}")
    if report.agreement is not None:
        print(f"continuum and DEM agree on banding for {100 * report.agreement:.0f} % of the points")
    print(f"report: {Path(args.out) / 'report.md'}")
    return 0
