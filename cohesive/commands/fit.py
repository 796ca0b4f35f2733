"""`cohesive fit TABLE --law NAME`: fit one friction law to a CSV or Parquet table of steady flows.

Rows with steady = False or homogeneous = False are dropped (--all-rows keeps them).  The fit weights
each row by sigma^2 = mu_err^2 + (f mu)^2 with the floor f fitted by maximum likelihood (--error-model,
--floor), and B bootstrap resamples of the runs give the parameter intervals (--bootstrap).  Prints an
lmfit-style report with warnings for parameters on a bound or at their start.
"""
from __future__ import annotations

import argparse
import json
import sys

from rheology.bootstrap import bootstrap_laws
from rheology.fit import fit_law
from rheology.laws import LAWS
from rheology.provenance import atomic_write_json
from rheology.table import load_table

from ._common import (
    Bars,
    add_model_arguments,
    add_progress_argument,
    deprecated,
    error_model,
    parse_assignments,
    progress_wanted,
    selected_rows,
)


def register(subparsers):
    p = subparsers.add_parser("fit", help="fit one law to a table", description=__doc__)
    p.add_argument("table", help="CSV or Parquet file with columns I, C, K, mu (optional mu_err, phi, e, alpha)")
    p.add_argument("--law", required=True, choices=sorted(LAWS))
    p.add_argument("--fix", action="append", metavar="NAME=VALUE", help="hold a parameter fixed (repeatable)")
    p.add_argument("--initial", action="append", metavar="NAME=VALUE", help="starting value (repeatable)")
    p.add_argument("--json", action="store_true",
                   help="print the result as JSON (what `cohesive predict --params` reads)")
    p.add_argument("--save", metavar="FILE",
                   help="also write the JSON result to FILE (FitResult.save; load_fit reads it)")
    p.add_argument("--out", dest="out_old", metavar="FILE", help=argparse.SUPPRESS)  # deprecated alias of --save
    p.add_argument("--profile", action="store_true",
                   help="profile-likelihood intervals of the parameters (as lmfit's conf_interval) "
                        "beside the bootstrap")
    add_model_arguments(p, bootstrap=200)
    add_progress_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from cohesive.commands.limits import check_law_values
    from cohesive.commands.preflight import output_file

    fixed, initial = parse_assignments(args.fix, "--fix"), parse_assignments(args.initial, "--initial")
    law = LAWS[args.law]
    check_law_values(law, {k: v for k, v in fixed.items() if k in law.bounds}, option="--fix")
    check_law_values(law, {k: v for k, v in initial.items() if k in law.bounds}, option="--initial")
    args.save = args.save or deprecated(args.out_old, "--out", "--save", "--out names a folder in the other commands")
    if args.save:
        output_file(args.save, option="--save")
    table = load_table(args.table)
    rows = selected_rows(table, args, stream=sys.stderr if args.json else sys.stdout)
    model = error_model(args)
    result = fit_law(rows, args.law, fixed=fixed, initial=initial, error_model=model)
    if args.bootstrap > 0 and result.success:
        bootstrap_laws(rows, {result.law: result}, error_model=model, B=args.bootstrap, seed=args.seed,
                       progress=Bars(progress_wanted(args) and not args.json).stage("bootstrap"))
    summary = result.to_dict()
    summary["table"] = str(args.table)
    summary["rows"] = {"fitted": len(rows), "in table": len(table), "all_rows": bool(args.all_rows)}
    if args.profile and result.success:
        from rheology.profile_likelihood import profile_intervals

        profile = profile_intervals(rows, result)
        summary["profile_intervals"] = profile.to_dict()
        if not args.json:
            print(profile.report())
    if args.save:
        atomic_write_json(args.save, summary)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(result.report())
    if not result.success:
        print(f"cohesive fit: the minimiser did not converge: {result.message}", file=sys.stderr)
        return 1
    return 0
