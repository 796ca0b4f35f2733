"""`cohesive dataset TABLE [--compare OTHER] --out DIR`: what a DEM dataset shows (flow curve without cohesion,
enhancement and the collapse of the softness series, where banding appears, seed-to-seed scatter) and its
finite-size differences against a second dataset, as figures and DIR/report.md."""
from __future__ import annotations

from ._common import add_format_argument


def register(subparsers):
    p = subparsers.add_parser("dataset", help="figures and numbers of a DEM dataset", description=__doc__)
    p.add_argument("table", help="the dataset's table (e.g. data/dem/table.parquet)")
    p.add_argument("--compare", metavar="OTHER", help="a second dataset's table (finite-size comparison)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for report.md and the figures")
    add_format_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from cohesive.reports.dataset import dataset_report
    from rheology.table import load_table

    table = load_table(args.table)
    other = load_table(args.compare) if args.compare else None
    report = dataset_report(table, args.out, other=other, source=args.table, other_source=args.compare or "",
                            formats=args.format)
    print(f"{len(report.table)} runs; {len(report.enhancement)} rows in the enhancement figure; "
          f"{len(report.replicas)} replicated points" +
          ("" if report.finite_size is None else f"; {len(report.finite_size)} points shared with {args.compare}"))
    print(f"wrote {args.out}/report.md")
    return 0
