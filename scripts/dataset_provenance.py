"""Write PROVENANCE.md for a campaign folder: the spec, the command, and for every run its version,
commit, seed, threads, steps and wall time, read from the runs' own result.json files.

    python scripts/dataset_provenance.py data/dem
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from cohesive.campaign import load_campaign
from rheology.provenance import atomic_write_text


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder")
    args = parser.parse_args(argv)
    folder = Path(args.folder)
    spec = folder / "campaign.toml"
    campaign = load_campaign(spec)
    rows, missing = [], []
    for point in campaign.points:
        result = folder / point.folder / "result.json"
        if not result.exists():
            missing.append(point.folder)
            continue
        r = json.loads(result.read_text())
        p, run = r["provenance"], r["run"]
        rows.append(f"| {point.folder} | {p.get('version')} | {str(p.get('git_commit'))[:10]}{' (dirty)' if p.get('git_dirty') else ''} | "
                    f"{r['inputs']['seed']} | {p.get('threads')} | {run['steps']} | {run['wall_time_s']:.0f} | "
                    f"{run['sessions']} | {r['steady_window']['steady']} |")
    total = sum(json.loads((folder / f / "result.json").read_text())["run"]["wall_time_s"]
                for f in (p.folder for p in campaign.points) if (folder / f / "result.json").exists())
    text = "\n".join([
        f"# Provenance of {folder}",
        "",
        "Every number in this folder was produced by this project's DEM (`dem`), run by",
        "",
        f"    cohesive sweep {spec} --out {folder}",
        "",
        f"from the spec `{spec.name}` (reproduced below), and gathered into `table.parquet` (the fitting",
        "schema of `rheology.table`; rows of runs without a steady window carry `steady = False`). Each run's",
        "folder holds its `result.json` (inputs, derived parameters, averages with errors, steady window,",
        "provenance), `timeseries.parquet`, `profile.parquet` and `table_row.csv`.",
        "",
        f"{len(rows)} of {len(campaign.points)} runs finished; total wall time {total / 3600:.2f} h "
        "(one core per run).",
        "",
        "| run | version | commit | seed | threads | steps | wall time (s) | sessions | steady |",
        "|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        *([f"Not finished yet: {', '.join(missing)}.", ""] if missing else []),
        "## Spec",
        "",
        "```toml",
        spec.read_text().strip(),
        "```",
        "",
    ])
    atomic_write_text(folder / "PROVENANCE.md", text)
    print(f"wrote {folder / 'PROVENANCE.md'} ({len(rows)} runs)")


if __name__ == "__main__":
    main()
