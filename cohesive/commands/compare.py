"""`cohesive compare TABLE [--out DIR]`: fit every law to a table, rank them, write the table and figures.

Rows with steady = False or homogeneous = False are dropped (--all-rows keeps them).  Every law is fitted
under one error model (default: mu_err plus a relative floor fitted per law), ranked by AICc, and
cross-validated by holding out whole (C, K) series; --bootstrap B adds parameter intervals and how often
each law wins (lowest AICc) over B resamples of the runs.
"""
from __future__ import annotations

from rheology.laws import LAWS

from ._common import (
    Bars,
    add_format_argument,
    add_model_arguments,
    add_progress_argument,
    error_model,
    integer,
    progress_wanted,
    selected_rows,
)


def register(subparsers):
    p = subparsers.add_parser("compare", help="fit and rank all laws on a table", description=__doc__)
    p.add_argument("table", help="CSV or Parquet file in the table schema (see ARCHITECTURE.md)")
    p.add_argument("--laws", nargs="+", choices=sorted(LAWS),
                   help="laws to compare (default: every registered law the table can evaluate)")
    p.add_argument("--folds", type=integer(2), default=None,
                   help="folds of whole (C, K) series in the cross-validation (default: one series per fold)")
    p.add_argument("--out", metavar="DIR", help="write comparison.csv, fits.json and figures into DIR")
    add_model_arguments(p, bootstrap=0)
    add_format_argument(p)
    add_progress_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import pandas as pd

    from cohesive.commands.preflight import check_output_folder, output_folder
    from rheology.bootstrap import aicc_of, bootstrap_laws, win_shares
    from rheology.compare import compare
    from rheology.selection import select_rows
    from rheology.table import load_table

    if args.out:
        check_output_folder(args.out)
    full = load_table(args.table)
    table = selected_rows(full, args)
    args.left_out = None if args.all_rows else select_rows(full)[1].drop(columns="reason")
    model = error_model(args)
    fits = {}
    bars = Bars(progress_wanted(args))
    frame = compare(table, args.laws, folds=args.folds, seed=args.seed, fits=fits, error_model=model,
                    progress=bars.stage("cross-validation"))
    if args.bootstrap > 0:
        runs = bootstrap_laws(table, fits, error_model=model, B=args.bootstrap, seed=args.seed,
                              progress=bars.stage("bootstrap"))
        shares = win_shares(aicc_of(runs))
        frame["win_share"] = [shares.get(law, float("nan")) for law in frame["law"]]
    shown = [c for c in frame.columns if c not in ("rmse_strength", "rmse_energy", "bic", "aic")]
    with pd.option_context("display.width", 250, "display.max_columns", 30, "display.precision", 4):
        print(frame[shown].to_string(index=False))
    print(f"\nerror model: {frame.attrs['error_model']}; ranked by AICc; cross-validation: {frame.attrs['folds']}; "
          f"regimes split at I_1 = {frame.attrs['I_1']:.4g} (Macaulay fit)")
    for law, reason in frame.attrs.get("skipped", {}).items():
        print(f"{law}: not ranked: the table {reason}")
    for law, fit in fits.items():
        for warning in fit.warnings:
            print(f"{law}: {warning}")
    if not args.out:
        return 0
    with output_folder(args.out) as out:
        _write(args, out, table, frame, fits, model)
    return 0


def _write(args, out, table, frame, fits, model):
    from rheology.enhancement import figure_one
    from rheology.plots import plot_enhancement, plot_flow_curves, plot_residuals
    from rheology.provenance import atomic_write_csv, atomic_write_json, atomic_write_text, provenance, save_figure

    atomic_write_csv(out / "comparison.csv", frame)
    atomic_write_json(out / "fits.json", {"table": str(args.table), "provenance": provenance(seed=args.seed),
                                          "error_model": model.label(),
                                          "fits": {k: v.to_dict() for k, v in fits.items()}})
    atomic_write_text(out / "fit_reports.txt", "\n\n".join(fit.report() for fit in fits.values()) + "\n")
    written = [out / "comparison.csv", out / "fits.json", out / "fit_reports.txt",
               *save_figure(plot_flow_curves(table, fits, left_out=getattr(args, "left_out", None)),
                            out / "flow_curves.png", args.format),
               *save_figure(plot_residuals(table, fits), out / "residuals.png", args.format)]
    try:
        slope_fit = figure_one(table)  # the method of `cohesive dataset` and `cohesive verify`: stat errors
    except ValueError as exc:  # the table cannot support the figure-1 analysis: say why, keep the rest
        print(f"figure 1 (g against C) not drawn: {exc}")
    else:
        written.extend(save_figure(plot_enhancement(table, slope_fit), out / "enhancement.png", args.format))
        print(f"figure 1: b = {slope_fit.b:.4g} +/- {slope_fit.b_err or float('nan'):.2g}, "
              f"I_1 = {slope_fit.I_1:.4g} +/- {slope_fit.I_1_err or float('nan'):.2g} (weighted by the block errors "
              f"times {slope_fit.error_scale:.3g}, the replica check's)")
    print("wrote " + ", ".join(str(p) for p in written))
