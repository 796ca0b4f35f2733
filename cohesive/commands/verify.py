"""`cohesive verify [TABLE] [--out DIR]`: the main job, the whole DEM -> law -> continuum loop on a table.

Fits every registered law to the steady homogeneous rows and ranks them by how well they predict held-out
rows (leave one softness, one inertial number, one (C, K) series out; intervals from a bootstrap over
series), with the in-sample AICc beside; measures the softness exponent beta; decides each of the seed's
section-3 claims by a statistic's 95 % interval, with a sensitivity table over fixed error floors and
leave-one-series-out; reproduces the seed's figure 1 on the stat errors; predicts with the best-predicting
law and the continuum solver the Delta v of every DEM point beside the DEM's own, and writes a Markdown
report with its figures into DIR (default out/verify).
"""
from __future__ import annotations

from pathlib import Path

from continuum.steady import DEFAULT_LENGTH

from ._common import (
    Bars,
    add_format_argument,
    add_model_arguments,
    add_progress_argument,
    error_model,
    integer,
    positive_number,
    progress_wanted,
)

DEFAULT_NAME = "data/dem/table.parquet"  # how reports name the default table: never this machine's path
DEFAULT_TABLE = Path(__file__).resolve().parents[2] / DEFAULT_NAME
BANDED_NAME, HEIGHT_NAME = "data/dem-banded/table.parquet", "data/dem-height/table.parquet"


def _companion(given, name, default_table):
    """The table given, else (with the shipped table only) the shipped companion table when it exists."""
    if given:
        return Path(given)
    path = Path(__file__).resolve().parents[2] / name
    return path if default_table and path.exists() else None


def register(subparsers):
    p = subparsers.add_parser("verify",
                              help="fit, compare, decide the claims, predict banding and report (the main job)",
                              description=__doc__)
    p.add_argument("table", nargs="?", default=None,
                   help="CSV or Parquet table (default: the shipped DEM dataset, data/dem/table.parquet)")
    p.add_argument("--out", default="out/verify", metavar="DIR", help="output folder (default out/verify)")
    p.add_argument("--length", type=positive_number, default=None,
                   help="continuum regularisation length l in d (default: measured from the DEM's band widths, "
                        f"else {DEFAULT_LENGTH:g})")
    p.add_argument("--folds", type=integer(2), default=None,
                   help="cross-validation folds of whole (C, K) series (default: one series per fold)")
    p.add_argument("--banded-table", default=None, metavar="TABLE",
                   help="the banded runs to a larger strain, replacing the table's rows of the same runs (default "
                        f"with the shipped table: {BANDED_NAME} when present)")
    p.add_argument("--height-table", default=None, metavar="TABLE",
                   help=f"the cell-height runs (default with the shipped table: {HEIGHT_NAME} when present)")
    p.add_argument("--laws", nargs="+", metavar="LAW",
                   help="laws to compare (default: every registered law the table can evaluate)")
    p.add_argument("--banding-laws", nargs="+", metavar="LAW", default=None,
                   help="the laws whose continuum the banding comparison runs beside the DEM's own flow curve "
                        "(default: the best-predicting law and macaulay; 'all': every fitted law; each costs a "
                        "continuum solve per DEM row)")
    add_model_arguments(p, bootstrap=200, min_bootstrap=1)
    add_format_argument(p)
    add_progress_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import pandas as pd

    from cohesive.commands.preflight import check_output_folder, output_folder
    from cohesive.verification.banding import DATA_SOURCE, scores
    from cohesive.verification.verify import verify
    from rheology.table import load_table

    check_output_folder(args.out)
    source = args.table or DEFAULT_NAME  # as given (relative), for report.md and fits.json
    table = load_table(args.table or DEFAULT_TABLE)
    banded_path = _companion(args.banded_table, BANDED_NAME, args.table is None)
    height_path = _companion(args.height_table, HEIGHT_NAME, args.table is None)
    banded = load_table(banded_path) if banded_path is not None else None
    height = load_table(height_path) if height_path is not None else None
    with output_folder(args.out) as out:
        report = verify(table, out, source=source, laws=args.laws, folds=args.folds, length=args.length,
                        seed=args.seed, bootstrap=args.bootstrap, error_model=error_model(args),
                        homogeneous_only=not args.all_rows, steady_only=not args.all_rows,
                        progress=Bars(progress_wanted(args)), formats=args.format, banded_table=banded,
                        height_table=height, banding_laws=args.banding_laws)
    dropped = len(report.left_out) + len(report.banded)
    print(f"{len(table) - dropped} of {len(table)} rows fitted; dropped {len(report.left_out)} unsteady and "
          f"{len(report.banded)} banded" + ("" if args.all_rows else " (--all-rows keeps them)"))
    print(report.headline.replace("**", ""))
    if report.prediction is not None:
        shown = report.prediction.overall[["law", "error_pct", "error_pct_low", "error_pct_high"]]
        with pd.option_context("display.width", 200, "display.max_columns", 20, "display.precision", 3):
            print(shown.rename(columns={"error_pct": "held-out error %", "error_pct_low": "low",
                                        "error_pct_high": "high"}).to_string(index=False))
    print(report.aicc_headline.replace("**", "") + " (in sample)")
    if report.analysis is not None and report.analysis.softness is not None:
        lo, hi = report.analysis.softness.intervals.get("beta", (float("nan"), float("nan")))
        print(f"softness exponent beta = {report.analysis.beta:.3g} [95 %: {lo:.3g}, {hi:.3g}] (1/2: Macaulay's W, "
              f"1/3: Hertz/DMT)")
    if report.slope_fit is not None and report.reconciliation is not None:
        s = report.slope_fit
        print(f"figure 1 at K = {s.K:g}: b = {s.b:.4g}, I_1 = {s.I_1:.4g}; "
              f"{'agrees' if report.reconciliation.agree else 'disagrees'} with the full Macaulay fit "
              f"({report.reconciliation.reason})")
    for v in report.claims:
        print(f"{v.verdict:>9}: {v.name}: {v.statistic_text()}")
    if report.agreement is not None and report.banding_study is not None:
        study = report.banding_study
        how = study.length.source.split(":")[0]  # calibrated (on the calibration half), set or assumed
        sc = scores(report.confusion)
        print(f"continuum ({study.sources[0]}, l = {study.length.l:.3g} d, {how}) and DEM agree on banding for "
              f"{100 * report.agreement:.0f} % of the decided non-calibration rows, predicting no band anywhere "
              f"for {100 * sc['no_band_agreement']:.0f} %; balanced accuracy {sc['balanced_accuracy']:.2f}, 0.5 for "
              f"no band anywhere (report.md: every law and the DEM's own flow curve)")
        for source in dict.fromkeys([study.sources[0], DATA_SOURCE]):
            print(f"banding, any l: {study.best_length(source)['sentence']}")
        outcome = study.height_outcome()
        if outcome is not None:
            for sentence in outcome.loc[outcome["source"].isin([study.sources[0], DATA_SOURCE]), "outcome"]:
                print(f"height test: {sentence}")
    print(f"report: {Path(args.out) / 'report.md'} ({report.seconds['total']:.0f} s)")
    return 0
