"""Export a fitted law for another solver.

Fits Macaulay's law, then writes it two ways: as a table mu(I) (with dmu/dI and the reduced viscosity
mu/I) at fixed C and K, and as a versioned JSON record that states the law's equation, its parameters
with their errors and bounds, and the range of I, C and K the fit saw.

    python examples/export_law.py out/export      # writes law.json and mu_I_C10_K0.001.csv
"""
import json
import sys
from pathlib import Path

from rheology.export import law_record, load_law_record, tabulate
from rheology.fit import fit_law
from rheology.table import load_table

TABLE = Path(__file__).resolve().parents[1] / "data" / "synthetic_macaulay.csv"


def main(out=None, C=10.0, K=1e-3):
    """(table mu(I), JSON record) of the Macaulay fit; with `out`, both are written there."""
    fit = fit_law(load_table(TABLE), "macaulay")
    table = tabulate(fit, C, K)
    record = law_record(fit)
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "law.json").write_text(json.dumps(record, indent=2) + "\n")
        table.to_csv(out / f"mu_I_C{C:g}_K{K:g}.csv", index=False)
    return table, record


if __name__ == "__main__":
    table, record = main(sys.argv[1] if len(sys.argv) > 1 else None)
    law, values = load_law_record(record)          # what another program does with law.json
    print(record["equation"], values)
    print(table.iloc[::40].to_string(index=False))
