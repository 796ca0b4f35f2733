"""Re-analyse finished DEM runs with the current analysis code, without new steps, and gather the table.

    python scripts/reanalyse_runs.py data/dem/campaign.toml data/dem

Each run is resumed from its final checkpoint to the strain it already reached (so no step is taken) and
its result.json, profile.parquet and table_row.csv are written anew; then table.parquet is gathered.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from cohesive.campaign import load_campaign
from cohesive.sweep import gather_table, is_done
from dem.run import CHECKPOINT, resume_shear
from rheology.provenance import atomic_write_parquet


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("spec")
    parser.add_argument("folder")
    args = parser.parse_args(argv)
    campaign, folder = load_campaign(args.spec), Path(args.folder)
    for point in campaign.points:
        run = folder / point.folder
        if is_done(point, run) and (run / CHECKPOINT).exists():
            result = resume_shear(run, exclude=(folder,))  # the campaign's own files are not a dirty tree
            print(f"{point.folder}: mu = {result.averages['mu'].mean:.4f} +- {result.averages['mu'].error:.4f}, "
                  f"steady = {result.steady}")
    table = gather_table(campaign, folder)
    atomic_write_parquet(folder / "table.parquet", table)
    print(f"gathered {len(table)} rows into {folder / 'table.parquet'}")


if __name__ == "__main__":
    main()
