"""Fit every registered law to a DEM table and write rheology/fitted_defaults.json, their new default parameters.

    python scripts/fit_defaults.py data/dem/table.parquet

The laws are fitted to the steady homogeneous rows (as `cohesive verify` does).  Published constants
(Roy's a = 1.47) are kept; every other default becomes the fitted value (a parameter that ends on a bound,
which the data do not determine, is not written: the law's own default stands for it), and
`cohesive laws` then names this dataset, the command and the version as its source.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import rheology
from cohesive.verification.verify import split_rows
from rheology.fit import fit_law
from rheology.laws import FITTED_DEFAULTS, LAWS
from rheology.provenance import atomic_write_json, git_commit
from rheology.table import load_table


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("table")
    args = parser.parse_args(argv)
    table, banded, unsteady = split_rows(load_table(args.table))  # steady homogeneous rows, as verify fits
    print(f"fitting {len(table)} steady homogeneous rows ({len(banded)} banded and {len(unsteady)} unsteady left out)")
    laws = {}
    for name, law in LAWS.items():
        if any(k not in table.columns for k in law.extra_inputs):
            print(f"{name}: skipped, the table lacks {law.extra_inputs}", file=sys.stderr)
            continue
        fixed = {p.name: p.default for p in law.parameter_specs if p.source.startswith("published")}
        result = fit_law(table, name, fixed=fixed)
        at_bound = [k for k in result.params if k not in fixed
                    and any(w.startswith(f"WARNING: {k} = ") and "bound" in w for w in result.warnings)]
        if at_bound:  # not determined by the data: not written, so the law's own default stands for them
            print(f"{name}: {at_bound} ended on a bound; not written (the law's own default stands)", file=sys.stderr)
        laws[name] = {k: v for k, v in result.params.items() if k not in fixed and k not in at_bound}
        print(f"{name}: " + ", ".join(f"{k} = {v:.4g} +/- {result.stderr[k] or float('nan'):.2g}"
                                      for k, v in laws[name].items()))
    commit, dirty = git_commit()
    target = Path(rheology.__file__).with_name(FITTED_DEFAULTS)
    atomic_write_json(target, {"dataset": args.table, "rows": "steady homogeneous rows (Delta v <= 0.15)",
                               "command": "python scripts/fit_defaults.py " + args.table,
                               "version": rheology.__version__, "commit": commit, "git_dirty": dirty,
                               "laws": laws})
    print(f"wrote {target}")


if __name__ == "__main__":
    main()
