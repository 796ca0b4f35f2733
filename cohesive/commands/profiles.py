"""`cohesive profiles RUN_OR_CAMPAIGN ... --out DIR`: the Kolmogorov comparison (cohesive.verification.forced_profiles).

    cohesive profiles data/dem-kolmogorov --out out/profiles
    cohesive profiles runs/k1 runs/k2 --fits out/compare/fits.json --table data/dem/table.parquet --out out/p

Reads every forced run (body_force > 0) in the folders given or their sub-folders; for each run and law
solves the fluidity model under the run's momentum-balance stress at each l of --l-grid and its local law
(l -> 0), and writes DIR/report.md (the laws ranked by their rms profile error at their l fitted per C, the
fitted l, per run the flowing-zone widths and the creep decay lengths against the (mu_s - mu)^(-1/2)
scaling), runs.csv, errors.csv, fitted_l.csv, ranking.csv and one figure per run (profile_<run>.png: DEM and
continuum v(y), and mu(y)).  The laws take their shipped defaults, or with --fits a fits.json of
`cohesive compare` or `verify`; with --fits and --table (a plane-shear table, and --banded-table for its
banded runs run further) the l that the plane-shear bands give (cohesive.verification.forced_profiles.band_length:
Delta v of every banded run, for the best-ranked law) is set beside the fitted l.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from cohesive.errors import UsageError
from rheology.domain import DataError

from ._common import add_format_argument


def register(subparsers):
    p = subparsers.add_parser("profiles", help="Kolmogorov flow: DEM profiles of forced runs against the "
                              "fluidity model of every law", description=__doc__)
    p.add_argument("runs", nargs="+", metavar="FOLDER", help="forced run folders, or folders holding them")
    p.add_argument("--laws", nargs="+", metavar="LAW", help="laws to compare (default: every registered law)")
    p.add_argument("--fits", metavar="FITS.json", help="fitted parameters (fits.json of cohesive compare/verify)")
    p.add_argument("--table", metavar="TABLE", help="a plane-shear table: the l of its band widths (with --fits)")
    p.add_argument("--banded-table", dest="banded_table", metavar="TABLE",
                   help="rows of the banded runs run further (data/dem-banded/table.parquet), replacing --table's rows "
                        "of those runs")
    p.add_argument("--l-grid", dest="l_grid", type=float, nargs="+", metavar="L",
                   help="regularisation lengths to fit l over, in d (default 0.1 ... 3)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for report.md, the tables and figures")
    add_format_argument(p)
    p.set_defaults(func=run)


def _laws(args):
    from rheology.laws import LAWS

    params = {}
    if args.fits:
        try:
            record = json.loads(Path(args.fits).read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise UsageError(f"--fits {args.fits}: {exc}") from None
        fits = record.get("fits") if isinstance(record, dict) else None
        if not isinstance(fits, dict):
            raise UsageError(f"--fits {args.fits}: expected a fits.json of cohesive compare or verify")
        params = {name: fit.get("params") for name, fit in fits.items()}
    names = args.laws or (list(params) if params else list(LAWS))
    unknown = [n for n in names if n not in LAWS]
    if unknown:
        raise UsageError(f"--laws {' '.join(unknown)}: unknown; allowed: {', '.join(LAWS)}")
    return {name: params.get(name) for name in names}


def run(args) -> int:
    from cohesive.commands.preflight import check_output_folder
    from cohesive.verification.forced_profiles import (
        DEFAULT_L_GRID,
        compare_profiles,
        find_forced_runs,
        load_forced_run,
        plot_run,
        pooled_creep_sentence,
        report_text,
        yield_sentence,
    )
    from rheology.domain import check_positive
    from rheology.provenance import atomic_write_csv, atomic_write_text, save_figure

    out = check_output_folder(args.out)
    laws = _laws(args)
    l_grid = tuple(args.l_grid or DEFAULT_L_GRID)
    for l in l_grid:
        check_positive("--l-grid", l)
    if args.banded_table and not args.table:
        raise UsageError("--banded-table needs --table (it replaces rows of that table)")
    if args.table and not args.fits:
        raise UsageError("--table needs --fits (the band-width l is that of a fitted law)")
    try:
        folders = find_forced_runs(args.runs)
    except FileNotFoundError as exc:
        raise UsageError(str(exc)) from None
    if not folders:
        raise UsageError(f"no finished forced run (body_force > 0) in {' '.join(args.runs)}")
    runs = [load_forced_run(f) for f in folders]
    report = compare_profiles(runs, laws, l_grid)
    if args.table:
        from cohesive.verification.forced_profiles import band_length
        from rheology.fit import FitResult
        from rheology.table import load_table

        top = report.ranking["law"].iloc[0]
        fits = json.loads(Path(args.fits).read_text())["fits"]
        if top not in fits:
            raise UsageError(f"--fits {args.fits} holds no fit of {top}, the law that predicts the profiles best")
        banded = load_table(args.banded_table) if args.banded_table else None
        try:
            calibration = band_length(load_table(args.table), FitResult.from_dict(fits[top]), banded_table=banded)
        except ValueError as exc:
            raise DataError(f"--table {args.table}: {exc}") from None
        report.band_l, report.band_l_source = calibration.l, f"{top}, {calibration.source}"
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_csv(out / "runs.csv", report.runs)
    atomic_write_csv(out / "errors.csv", report.errors)
    atomic_write_csv(out / "fitted_l.csv", report.fitted_l)
    atomic_write_csv(out / "ranking.csv", report.ranking)
    figures = []
    for r in runs:
        figures += save_figure(plot_run(r, report), out / f"profile_{r.name}.png", args.format)
    atomic_write_text(out / "report.md", report_text(report, args.runs))
    for _, row in report.runs.iterrows():
        print(f"{row['run']}: C = {row['C']:g}, F = {row['body_force']:g}, mu_0 = {row['mu_0']:.3g}, "
              f"v_peak = {row['v_peak']:.3g}; {row['best_law']} at l = {row['l_fit']:g} d: profile error "
              f"{row['error_best']:.1%}; flowing zone {row['width_dem']:.3g} d (DEM), "
              f"{row['width_continuum']:.3g} d (continuum); creep A = {row['creep_A']:.3g} d, exponent "
              f"{row['creep_exponent']:.3g} over {row['creep_bins']} bins")
    print(pooled_creep_sentence(report.creep))
    print(yield_sentence(report.yield_test))
    best = report.ranking.iloc[0]
    print(f"best law on this flow: {best['law']} (mean error {best['error_common']:.1%} at its fitted l over the "
          f"{int(best['runs_common'])} runs every law solved, {best['error_fitted_l']:.1%} over its own "
          f"{int(best['runs_solved'])}, "
          f"{best['error_local']:.1%} with the local law)" + ("" if math.isnan(report.band_l) else
          f"; band-width l = {report.band_l:.3g} d"))
    print(f"wrote {out}/report.md, runs.csv, errors.csv, fitted_l.csv, ranking.csv and {len(figures)} figures")
    return 0
