"""Fit your table and compare the laws.

Fits Macaulay's law to a table of steady flows (here the synthetic table shipped with the project:
Macaulay's law plus 1 % noise), prints its lmfit-style report, ranks the six laws on the same rows by
AICc with grouped cross-validation, and draws the flow curves and the weighted residuals into axes of
your own.

    python examples/fit_and_compare.py            # prints the report and the ranking, shows the figures
"""
from pathlib import Path

from rheology.compare import compare
from rheology.fit import fit_law
from rheology.selection import select_rows
from rheology.table import load_table

TABLE = Path(__file__).resolve().parents[1] / "data" / "synthetic_macaulay.csv"


def main(path=TABLE, laws=("macaulay", "rognon", "roy", "berger")):
    """(the Macaulay fit, the ranking) on the steady homogeneous rows of the table at `path`."""
    table, dropped = select_rows(load_table(path))   # the rows a local law is fitted to
    fit = fit_law(table, "macaulay")                  # mu_err plus a relative floor fitted by max. likelihood
    ranking = compare(table, list(laws))              # AICc, Akaike weights, cross-validation by series
    return fit, ranking


if __name__ == "__main__":
    import matplotlib.pyplot as plt

    from rheology.fit import fit_law as _fit
    from rheology.plots import plot_flow_curves, plot_residuals

    fit, ranking = main()
    print(fit.report())
    print(ranking[["law", "nvarys", "aicc", "akaike_weight", "cv_rmse"]].to_string(index=False))
    table, _ = select_rows(load_table(TABLE))
    fits = {"macaulay": fit, "roy": _fit(table, "roy")}
    fig, axes = plt.subplots(2, 2, figsize=(7, 5.5), layout="constrained")
    plot_flow_curves(table, fits, ax=axes[0])          # one panel per law, into your axes
    plot_residuals(table, fits, ax=axes[1])
    plt.show()
