"""`cohesive fit TABLE --law NAME`: fit one friction law to a CSV or Parquet table of steady flows."""
from __future__ import annotations

import json
import sys

from rheology.fit import fit_law
from rheology.laws import LAWS
from rheology.provenance import atomic_write_json
from rheology.table import load_table


def _assignments(items, option):
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"{option} {item!r}: expected NAME=VALUE")
        try:
            out[name] = float(value)
        except ValueError:
            raise ValueError(f"{option} {item!r}: {value!r} is not a number") from None
    return out


def register(subparsers):
    p = subparsers.add_parser("fit", help="fit one law to a table", description=__doc__)
    p.add_argument("table", help="CSV or Parquet file with columns I, C, K, mu (optional mu_err, phi, e, alpha)")
    p.add_argument("--law", required=True, choices=sorted(LAWS))
    p.add_argument("--fix", action="append", metavar="NAME=VALUE", help="hold a parameter fixed (repeatable)")
    p.add_argument("--initial", action="append", metavar="NAME=VALUE", help="starting value (repeatable)")
    p.add_argument("--json", action="store_true", help="print the result as JSON (what `cohesive predict --params` reads)")
    p.add_argument("--out", metavar="FILE", help="also write the JSON result to FILE")
    p.set_defaults(func=run)


def run(args) -> int:
    from cohesive.limits import check_law_values
    from cohesive.preflight import output_file

    fixed, initial = _assignments(args.fix, "--fix"), _assignments(args.initial, "--initial")
    law = LAWS[args.law]
    check_law_values(law, {k: v for k, v in fixed.items() if k in law.bounds}, option="--fix")
    check_law_values(law, {k: v for k, v in initial.items() if k in law.bounds}, option="--initial")
    if args.out:
        output_file(args.out)
    table = load_table(args.table)
    result = fit_law(table, args.law, fixed=fixed, initial=initial)
    summary = result.to_dict()
    summary["table"] = str(args.table)
    if args.out:
        atomic_write_json(args.out, summary)
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"{result.law}: {summary['equation']}   ({summary['citation']})")
    print(f"ndata = {result.ndata}, nvarys = {result.nvarys}, chisqr = {result.chisqr:.6g}, "
          f"redchi = {result.redchi:.6g}, aic = {result.aic:.6g}, bic = {result.bic:.6g}"
          + ("" if result.weighted else "  (unweighted: no mu_err column)"))
    for name, value in result.params.items():
        err = result.stderr[name]
        note = "fixed" if name in result.fixed else ("no error estimate" if err is None else f"+/- {err:.3g}")
        print(f"  {name:>8} = {value:.6g}  {note}")
    if not result.success:
        print(f"cohesive fit: the minimiser did not converge: {result.message}", file=sys.stderr)
        return 1
    return 0
