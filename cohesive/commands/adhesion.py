"""`cohesive adhesion TABLE --out DIR`: which cohesion-energy number (W, W^DMT, W^cap) collapses g = mu/mu_d of
each contact family in a table of DEM runs, with the spread of g at matched number, the matched
sets and a fit of Macaulay's law at fixed I; writes DIR/report.md, the figures and the CSV files."""
from __future__ import annotations

from ._common import add_format_argument


def register(subparsers):
    p = subparsers.add_parser("adhesion", help="which cohesion-energy number collapses each contact family",
                              description=__doc__)
    p.add_argument("table", help="a table with contact and adhesion columns (e.g. data/adhesion/table.parquet)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for report.md, the figures and CSVs")
    p.add_argument("--homogeneous-only", action="store_true", help="leave out banded and intermittent rows")
    add_format_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from cohesive.commands.preflight import check_output_folder, output_folder
    from cohesive.reports.energy_collapse import adhesion_report
    from rheology.table import load_table

    check_output_folder(args.out)
    table = load_table(args.table)
    with output_folder(args.out) as out:  # a folder this command created is removed again if it fails
        report = adhesion_report(table, out, source=args.table, homogeneous_only=args.homogeneous_only,
                                 formats=args.format)
    print(report.summary())
    print(f"wrote {args.out}/report.md")
    return 0
