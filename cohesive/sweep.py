"""Running a DEM campaign on Dask, and gathering its results into one table in the fitting schema.

    report = sweep(load_campaign("campaign.toml"), "runs/campaign")          # LocalCluster, 1 worker/core
    report = sweep(campaign, out, scheduler="tcp://host:8786")              # an existing cluster

Each point runs in its own folder (``RunPoint.folder``).  A point whose folder holds ``result.json`` for at
least the strain the spec asks is done and skipped; one whose folder holds a checkpoint resumes from it
(to a larger strain, if the spec now asks for more); a point that raises is retried once,
then reported (``failures.json``, with its error) and never lost from the report.  The finished points'
``table_row.csv`` gather into ``table.parquet``, written atomically.

On SLURM or PBS, start the cluster with dask-jobqueue and pass its scheduler address (README).
"""
from __future__ import annotations

import json
import os
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from rheology.provenance import atomic_write_json, atomic_write_parquet, provenance
from rheology.table import validate_table

from .campaign import Campaign, RunPoint

RESULT = "result.json"
ROW = "table_row.csv"


def is_done(point: RunPoint, folder) -> bool:
    """The folder holds a result of `point` run to at least the strain it asks for."""
    result = Path(folder) / RESULT
    if not result.exists():
        return False
    return json.loads(result.read_text())["inputs"]["strain"] >= point.strain


def run_point(point: dict, folder: str, threads: int = 1) -> str:
    """Run (or resume) one DEM point in `folder`; returns the folder.  Executed on a Dask worker."""
    import numba

    from dem.run import CHECKPOINT, resume_shear, run_shear

    numba.set_num_threads(threads)
    folder = Path(folder)
    if is_done(RunPoint(**point), folder):
        return str(folder)
    targets = {"target_error": point.get("target_error", 0.0), "min_window": point.get("min_window", 5.0)}
    if (folder / CHECKPOINT).exists():
        resume_shear(folder, strain=point["strain"], **targets)
    else:
        run_shear(point["I"], point["C"], point["K"], N=point["N"], strain=point["strain"], e=point["e"],
                  mu_p=point["mu_p"], seed=point["seed"], out=folder, **targets)
    return str(folder)


@dataclass
class SweepReport:
    """What a sweep did: points done before, run now, failed (with their errors), and the gathered table."""

    skipped: list = field(default_factory=list)
    finished: list = field(default_factory=list)
    failed: dict = field(default_factory=dict)  # folder -> error text
    table: pd.DataFrame | None = None
    wall_time_s: float = 0.0


def gather_table(campaign: Campaign, out) -> pd.DataFrame:
    """The rows of every finished point, in campaign order, validated against the fitting schema."""
    out = Path(out)
    rows = []
    for point in campaign.points:
        row_file = out / point.folder / ROW
        if is_done(point, out / point.folder) and row_file.exists():
            row = pd.read_csv(row_file)
            row["run"] = point.folder
            rows.append(row)
    if not rows:
        raise ValueError(f"{out}: no finished run to gather yet")
    return validate_table(pd.concat(rows, ignore_index=True), source=f"{out} (gathered rows)")


def _client(scheduler, n_workers):
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1,
                           processes=True, dashboard_address=":0")
    return Client(cluster), cluster


def sweep(campaign: Campaign, out, *, scheduler=None, n_workers=None, runner=run_point,
          progress=True) -> SweepReport:
    """Run every unfinished point of `campaign` under `out` on Dask and gather the table.

    `runner(point_dict, folder)` runs one point (default :func:`run_point`); it is retried once on error.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.time()
    report = SweepReport()
    todo = []
    for point in campaign.points:
        if is_done(point, out / point.folder):
            report.skipped.append(point.folder)
        else:
            todo.append(point)
    if todo:
        _run_all(todo, out, scheduler, n_workers, runner, progress, report)
    report.wall_time_s = time.time() - start
    atomic_write_json(out / "sweep.json", {
        "source": campaign.source, "points": [p.as_dict() | {"folder": p.folder} for p in campaign.points],
        "skipped": report.skipped, "finished": report.finished, "failed": report.failed,
        "wall_time_s": report.wall_time_s, "provenance": provenance(),
    })
    if report.failed:
        atomic_write_json(out / "failures.json", report.failed)
    elif (out / "failures.json").exists():
        (out / "failures.json").unlink()
    if report.skipped or report.finished:
        report.table = gather_table(campaign, out)
        atomic_write_parquet(out / "table.parquet", report.table)
    return report


def _run_all(todo: list[RunPoint], out, scheduler, n_workers, runner, progress, report):
    from dask.distributed import as_completed

    client, cluster = _client(scheduler, n_workers)
    try:
        futures = {client.submit(runner, p.as_dict(), str(out / p.folder), key=f"run-{p.folder}",
                                 retries=1, pure=False): p for p in todo}
        bar = tqdm(total=len(todo), desc="runs", unit="run", disable=not progress)
        for future in as_completed(futures):
            point = futures[future]
            if future.status == "finished":
                report.finished.append(point.folder)
            else:
                exc = future.exception()
                report.failed[point.folder] = "".join(traceback.format_exception_only(type(exc), exc)).strip()
            bar.update(1)
            bar.set_postfix(done=len(report.finished), failed=len(report.failed))
        bar.close()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
