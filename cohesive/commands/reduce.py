"""`cohesive reduce FILE... --map MAP --save TABLE`: reduce time series of other codes (LAMMPS logs, fix
ave/time files, CSV or Parquet) to rows of the table schema, with the same steady-state analysis as this
project's DEM rows, ready for `cohesive fit`, `compare` and `verify`.

    cohesive reduce runs/*/log.lammps --map map.toml --save table.csv
    cohesive reduce runs/*/shear.avetime --map map.toml --manifest runs.csv --save table.csv
    cohesive reduce run.csv --col strain=gamma --col P=p --col tau=s --set shear_rate=0.07 --set k=1000 \\
        --set d=1 --set rho=1 --set dimension=2 --save table.csv

The map (TOML) is documented in cohesive/reduce/reduce_spec.py and docs/table.md; --col and --set override it.
"""
from __future__ import annotations

import argparse
import sys

from rheology.selection import STEADY_QUANTITIES, steady_in


def register(subparsers):
    p = subparsers.add_parser("reduce", help="reduce other codes' time series (LAMMPS, CSV) to table rows",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("files", nargs="+", metavar="FILE", help="time series files, one run each")
    p.add_argument("--map", metavar="TOML", help="the map: columns, selection and the run's conditions")
    p.add_argument("--col", action="append", metavar="ROLE=EXPR",
                   help="map a role (strain, time, P, tau, phi, H, Z) to a column or expression (repeatable)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="a [run] value (shear_rate, k, d, rho, pressure, ...) or format, runs, where, min_window "
                        "(repeatable; overrides the map)")
    p.add_argument("--manifest", metavar="CSV",
                   help="each file's own conditions: a CSV with a column 'file' and [run] keys (shear_rate, "
                        "pressure, k, f0, ...), which override the map's for that file")
    p.add_argument("--input-format", dest="input_format", choices=("lammps-log", "ave-time", "csv", "parquet"),
                   help="format of the files (default: told from each file)")
    p.add_argument("--format", dest="input_format_old", choices=("lammps-log", "ave-time", "csv", "parquet"),
                   help=argparse.SUPPRESS)  # deprecated alias: --format names figure formats elsewhere
    p.add_argument("--min-window", dest="min_window", type=float,
                   help="strain the steady window must span (default 5, as cohesive shear)")
    p.add_argument("--assume-homogeneous", dest="assume_homogeneous", action="store_true",
                   help="declare the flows homogeneous (a time series cannot show it); recorded in each row")
    p.add_argument("--steady-only", dest="steady_only", action="store_true",
                   help="write only the rows whose steady window passed every test (the others are listed)")
    p.add_argument("--steady-in", dest="steady_in", choices=STEADY_QUANTITIES, metavar="QUANTITY",
                   help="write only the rows steady in QUANTITY (" + ", ".join(STEADY_QUANTITIES) + "): a fit "
                        "of mu wants --steady-in mu, since a row whose phi or H still creeps measures mu all "
                        "the same")
    p.add_argument("--save", metavar="TABLE", help="table to write (.csv or .parquet), its provenance beside it")
    p.add_argument("--out", dest="out_old", metavar="TABLE", help=argparse.SUPPRESS)  # deprecated alias of --save
    p.set_defaults(func=run)


def run(args) -> int:
    from cohesive.commands._common import deprecated
    from cohesive.errors import UsageError
    from cohesive.reduce.reduce import reduce_files, write_table
    from cohesive.reduce.reduce_spec import load_spec

    save = args.save or deprecated(args.out_old, "--out", "--save", "--out names a folder in the other commands")
    if not save:
        raise UsageError("the table to write is missing: --save TABLE (.csv or .parquet)")
    if args.steady_only and args.steady_in:
        raise UsageError(f"--steady-only and --steady-in {args.steady_in} ask for different rows: give one")
    settings = list(args.set or [])
    input_format = args.input_format or deprecated(args.input_format_old, "--format", "--input-format",
                                                   "--format names figure formats in the other commands")
    if input_format:
        settings.append(f"format={input_format}")
    if args.min_window is not None:
        settings.append(f"min_window={args.min_window}")
    if args.assume_homogeneous:
        settings.append("assume_homogeneous=true")
    spec = load_spec(args.map, columns=args.col, settings=settings, manifest=args.manifest)

    def report(reduction):
        print(reduction.summary())
        for line in reduction.warnings:
            print(f"cohesive reduce: warning: {reduction.source}: {line}", file=sys.stderr)

    table, records = reduce_files(args.files, spec, on_run=report)
    if args.steady_only or args.steady_in:
        keep = table["steady"].to_numpy(dtype=bool) if args.steady_only else steady_in(table, args.steady_in)
        what, flag = ("steady", "--steady-only") if args.steady_only else (
            f"steady in {args.steady_in}", f"--steady-in {args.steady_in}")
        for source in table.loc[~keep, "source"]:
            print(f"left out (not {what}): {source}")
        if not keep.any():
            raise ValueError(f"no row {what} to write ({flag})")
        table = table[keep].reset_index(drop=True)
        records = [r for r, k in zip(records, keep) if k]
    out, sidecar = write_table(table, records, save)
    steady = int(table["steady"].sum())
    print(f"wrote {out} ({len(table)} rows, {steady} steady) and {sidecar}")
    return 0
