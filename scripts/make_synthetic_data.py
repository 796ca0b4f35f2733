"""Write data/synthetic_macaulay.csv: a SYNTHETIC table (Macaulay's law plus 1 % noise), not DEM data.

It stands in as the default dataset until this project's DEM campaign replaces it.  The generating
parameters, the seed, the command and the package version are written beside it in
data/synthetic_macaulay.json.

    python scripts/make_synthetic_data.py
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

import rheology
from rheology.provenance import atomic_write_csv, atomic_write_json, provenance
from rheology.synthetic import synthetic_table

LAW = "macaulay"
PARAMS = dict(mu_s=0.27, mu_2=0.75, I_0=0.4, b=0.05, I_1=0.03)
NOISE = 0.01
SEED = 20261214
GRIDS = [
    dict(I=np.geomspace(0.005, 0.3, 9), C=[0.0, 2.0, 5.0, 10.0, 20.0, 30.0, 40.0, 50.0], K=[1e-3]),
    dict(I=np.geomspace(0.005, 0.3, 9), C=[0.0, 10.0, 40.0], K=[1e-4, 1e-2]),
]


DATA = Path(__file__).resolve().parents[1] / "data"


def main(folder=DATA):
    parts = [synthetic_table(LAW, PARAMS, **grid, noise=NOISE, seed=SEED + i) for i, grid in enumerate(GRIDS)]
    table = pd.concat(parts, ignore_index=True)
    atomic_write_csv(folder / "synthetic_macaulay.csv", table)
    atomic_write_json(folder / "synthetic_macaulay.json", {
        "what": "SYNTHETIC data: Macaulay's law (ESI eqs 4-5) times (1 + noise N(0,1)); not DEM data",
        "law": LAW, "params": PARAMS, "relative_noise": NOISE, "seed": SEED,
        "grids": [{k: list(map(float, v)) for k, v in g.items()} for g in GRIDS],
        "phi": "made-up phi = 0.81 - 0.3 I - 0.002 C (rheology.synthetic.synthetic_solid_fraction)",
        "rows": len(table), "command": "python scripts/make_synthetic_data.py",
        "version": rheology.__version__, "provenance": provenance(seed=SEED),
    })
    print(f"wrote {len(table)} rows to {folder / 'synthetic_macaulay.csv'}")


if __name__ == "__main__":
    main()
