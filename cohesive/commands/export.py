"""`cohesive export FIT.json --out DIR [--C C ...] [--K K]`: a fitted law for another solver.

Writes DIR/law.json, the versioned record of the law (format, version, equation, citation, parameters with
standard errors and bounds, the extra inputs it needs, the range of I, C and K the fit saw:
`rheology.export.law_record`), and with --C and --K one table per C, DIR/mu_I_C<C>_K<K>.csv, of I, mu,
dmu/dI and the reduced viscosity mu/I at fixed C and K (`rheology.export.tabulate`).  FIT.json is what
`cohesive fit --json` or `--out` writes, or the fits.json of `cohesive compare` and `verify` (then --law
picks the fit; default the first).
"""
from __future__ import annotations

import json
from pathlib import Path

from cohesive.errors import UsageError
from rheology.domain import DataError

from ._common import add_extrapolate_argument, check_fit_domain, parse_assignments


def register(subparsers):
    p = subparsers.add_parser("export", help="write a fitted law as versioned JSON and as tables mu(I)",
                              description=__doc__)
    p.add_argument("fit", metavar="FIT.json", help="a fit (cohesive fit --json) or a fits.json (compare, verify)")
    p.add_argument("--law", help="the law to export from a fits.json holding several (default: the first)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for law.json and the tables")
    p.add_argument("--C", type=float, nargs="+", default=(), help="cohesion numbers of the tables mu(I)")
    p.add_argument("--K", type=float, help="softness of the tables (required with --C)")
    p.add_argument("--I-range", type=float, nargs=2, metavar=("MIN", "MAX"), default=None,
                   help="inertial numbers of the tables, log-spaced (default: the fit's own range)")
    p.add_argument("--n", type=int, default=200, help="rows per table (default 200)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="an extra input held fixed along the tables: phi (Gu's law), alpha (Mandal's)")
    add_extrapolate_argument(p)
    p.set_defaults(func=run)


def load_fit(path, law=None):
    """The FitResult in `path`: a single fit's JSON, or one of the fits of a fits.json; its parameters
    complete and within the law's bounds (cohesive.commands.limits.check_fit_record).

    Parameters
    ----------
    path : path-like
        What `cohesive fit --json` or `--out` writes, or the fits.json of `cohesive compare` and `verify`.
    law : str, optional
        The law whose fit to take from a fits.json (default: its first); for a single fit, the law it must be.

    Returns
    -------
    rheology.fit.FitResult

    Raises
    ------
    rheology.domain.DataError
        The file is not JSON, holds no fit, names an unknown law, or its parameters are incomplete, unknown,
        not numbers or out of the law's bounds (bad data: exit 1).
    UsageError
        `law` is not among the file's fits, or disagrees with the file's law (bad usage: exit 2).
    """
    from cohesive.commands.limits import check_fit_record
    from rheology.fit import FitResult
    from rheology.laws import LAWS

    try:
        record = json.loads(Path(path).read_text())
    except json.JSONDecodeError as exc:
        raise DataError(f"{path}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    if isinstance(record, dict) and isinstance(record.get("fits"), dict):
        fits = record["fits"]
        if not fits:
            raise DataError(f"{path}: holds no fit")
        name = law or next(iter(fits))
        if name not in fits:
            raise UsageError(f"--law {name}: {path} holds fits of {', '.join(fits)}")
        record = fits[name]
    if not isinstance(record, dict) or "law" not in record or not isinstance(record.get("params"), dict):
        raise DataError(f"{path}: expected a fit result with keys 'law' and 'params' (cohesive fit --json)")
    if law is not None and record["law"] != law:
        raise UsageError(f"--law {law} disagrees with {path}, a fit of law {record['law']!r}")
    if record["law"] not in LAWS:
        raise DataError(f"{path}: unknown law {record['law']!r}; allowed: {', '.join(sorted(LAWS))}")
    check_fit_record(LAWS[record["law"]], record["params"], f"{path}:")
    return FitResult.from_dict(record)


def run(args) -> int:
    from cohesive.commands.limits import check_numbers
    from cohesive.commands.preflight import check_output_folder, output_folder
    from rheology.export import law_record, tabulate
    from rheology.provenance import atomic_write_csv, atomic_write_json

    fit = load_fit(args.fit, args.law)
    inputs = parse_assignments(args.set, "--set")
    if args.C and args.K is None:
        raise UsageError("--C needs --K: the softness of the tables")
    for C in args.C:
        check_numbers(C, args.K)
    if args.I_range is not None and not 0 < args.I_range[0] < args.I_range[1]:
        raise UsageError(f"--I-range {args.I_range[0]:g} {args.I_range[1]:g} is out of range; allowed: 0 < MIN < MAX")
    if not 2 <= args.n <= 100000:
        raise UsageError(f"--n = {args.n} is out of range; allowed: 2 to 100000")
    if args.C:
        import pandas as pd

        I_ends = args.I_range if args.I_range is not None else fit.data_range.get("I")
        if I_ends is not None:
            points = pd.DataFrame([{"I": i, "C": C, "K": args.K} for i in I_ends for C in args.C])
            for name in fit._law().extra_inputs:
                if name not in inputs:
                    raise UsageError(f"law {fit.law} needs --set {name}=VALUE for its tables")
                points[name] = inputs[name]
            check_fit_domain(fit, points, extrapolate=args.extrapolate,
                             what=f"the tables over I {I_ends[0]:g}-{I_ends[1]:g} at C = "
                                  f"{', '.join(f'{c:g}' for c in args.C)}, K = {args.K:g}")
    check_output_folder(args.out)
    record = law_record(fit)
    with output_folder(args.out) as out:
        written = [atomic_write_json(out / "law.json", record)]
        for C in args.C:
            table = tabulate(fit, C, args.K, n=args.n, inputs=inputs, I_range=args.I_range)
            written.append(atomic_write_csv(out / f"mu_I_C{C:g}_K{args.K:g}.csv", table))
    print(f"{fit.law}: {record['equation']}")
    print("wrote " + ", ".join(str(p) for p in written))
    return 0
