"""`cohesive compare TABLE [--out DIR]`: fit every law to a table, rank them, write the table and figures."""
from __future__ import annotations

from rheology.laws import LAWS


def register(subparsers):
    p = subparsers.add_parser("compare", help="fit and rank all laws on a table", description=__doc__)
    p.add_argument("table", help="CSV or Parquet file in the table schema (see ARCHITECTURE.md)")
    p.add_argument("--laws", nargs="+", choices=sorted(LAWS), help="laws to compare (default: all six)")
    p.add_argument("--folds", type=int, default=5, help="folds of the cross-validation (default 5)")
    p.add_argument("--seed", type=int, default=0, help="seed of the cross-validation folds (default 0)")
    p.add_argument("--out", metavar="DIR", help="write comparison.csv, fits.json and figures into DIR")
    p.set_defaults(func=run)


def run(args) -> int:
    import pandas as pd

    from cohesive.preflight import check_output_folder, output_folder
    from rheology.compare import compare
    from rheology.table import load_table

    if args.out:
        check_output_folder(args.out)
    table = load_table(args.table)
    fits = {}
    frame = compare(table, args.laws, folds=args.folds, seed=args.seed, fits=fits)
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.precision", 4):
        print(frame.to_string(index=False))
    print(f"\nregimes split at I_1 = {frame.attrs['I_1']:.4g} (Macaulay fit); ranked by AIC")
    if not args.out:
        return 0
    with output_folder(args.out) as out:
        _write(args, out, table, frame, fits)
    return 0


def _write(args, out, table, frame, fits):
    from rheology.enhancement import fit_cohesion_slopes
    from rheology.plots import plot_enhancement, plot_flow_curves, plot_residuals
    from rheology.provenance import atomic_write_csv, atomic_write_json, provenance

    atomic_write_csv(out / "comparison.csv", frame)
    atomic_write_json(out / "fits.json", {"table": str(args.table), "provenance": provenance(seed=args.seed),
                                          "fits": {k: v.to_dict() for k, v in fits.items()}})
    written = [out / "comparison.csv", out / "fits.json",
               plot_flow_curves(table, fits, out / "flow_curves.png"),
               plot_residuals(table, fits, out / "residuals.png")]
    try:
        slope_fit = fit_cohesion_slopes(table)
    except ValueError as exc:  # the table cannot support the figure-1 analysis: say why, keep the rest
        print(f"figure 1 (g against C) not drawn: {exc}")
    else:
        written.append(plot_enhancement(table, slope_fit, out / "enhancement.png"))
        print(f"figure 1: b = {slope_fit.b:.4g} +/- {slope_fit.b_err or float('nan'):.2g}, "
              f"I_1 = {slope_fit.I_1:.4g} +/- {slope_fit.I_1_err or float('nan'):.2g}, R^2 = {slope_fit.r_squared:.4f}")
    print("wrote " + ", ".join(str(p) for p in written))
