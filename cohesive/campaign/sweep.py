"""Running a DEM campaign on Dask, and gathering its results into one table in the fitting schema.

    report = sweep(load_campaign("campaign.toml"), "runs/campaign")          # LocalCluster, 1 worker/core
    report = sweep(campaign, out, scheduler="tcp://host:8786")              # an existing cluster

Each point runs in its own folder (``RunPoint.folder``).  A point is done when its folder holds a result of
the point's inputs with a finished status, run to at least the strain the spec asks, beside a readable
``table_row.csv`` (:func:`not_done` says why a point is not).  Other points run: one whose folder holds a
checkpoint resumes from it (to a larger strain, if the spec asks for more), the others start (again).
A point that raises, or returns without being done, is retried once, then reported with its reason
(``failures.json``, one line each) and never lost from the report.  The done points' ``table_row.csv``
gather into ``table.parquet``, written atomically.  The campaign folder is locked (``sweep.lock``) while a
sweep runs; Ctrl-C stops the workers (:class:`SweepInterrupted`, whose report says which points are done).

On SLURM or PBS, start the cluster with dask-jobqueue and pass its scheduler address (README).
"""
from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import pandas as pd

from dem.inputs import RunInputs
from dem.run_folder import (
    FINISHED_STATUSES,
    FolderLock,
    RunFolderError,
    differing_inputs,
    read_result,
    remove_stale_temporaries,
)
from rheology.provenance import atomic_write_json, atomic_write_parquet, provenance
from rheology.table import validate_table

from .cost import work_done
from .spec import Campaign, RunPoint, set_aside_stale_table, stamp_gathered

logger = logging.getLogger(__name__)

RESULT = "result.json"
ROW = "table_row.csv"
SWEEP_LOCK = "sweep.lock"
CONNECT_TIMEOUT = "20s"  # to an existing Dask scheduler


def read_row(folder) -> pd.DataFrame:
    """The run's table_row.csv: one row in the table schema.

    Parameters
    ----------
    folder : path-like
        The run folder.

    Returns
    -------
    pandas.DataFrame
        One row, validated (rheology.table.validate_table).

    Raises
    ------
    ValueError
        The file is missing, cannot be read, holds other than one row, or fails the schema; the message
        names the file.
    """
    path = Path(folder) / ROW
    if not path.is_file():
        raise ValueError(f"{path} is missing")
    try:
        row = pd.read_csv(path)
    except (OSError, UnicodeDecodeError, ValueError) as exc:  # pandas' ParserError is a ValueError
        raise ValueError(f"{path} cannot be read ({' '.join(str(exc).split())})") from None
    if len(row) != 1:
        raise ValueError(f"{path} holds {len(row)} rows; a run's row file holds one")
    return validate_table(row, source=str(path))


def not_done(point: RunPoint, folder) -> str | None:
    """None when `folder` holds a finished run of `point`, else the reason it does not.

    Parameters
    ----------
    point : RunPoint
        The point the spec asks for.
    folder : path-like
        Its run folder.

    Returns
    -------
    str or None
        One line: no result, an aborted or failed run, other inputs, a smaller strain, looser targets of a
        run stopped once measured, or an unreadable table_row.csv; None when the point is done.
    """
    folder = Path(folder)
    try:
        record = read_result(folder)
    except RunFolderError as exc:
        return str(exc)
    if record is None:
        return "no result yet"
    status = record.get("status")
    if status == "aborted":
        return f"the run aborted: {record.get('reason', 'no reason given')}"
    if status == "failed":
        return f"the run measured no point: {record.get('reason', 'no reason given')}"
    if status not in FINISHED_STATUSES:
        return f"{folder / RESULT} has status {status!r}, not a finished run"
    saved, asked = record["inputs"], point.inputs
    differ = differing_inputs(saved, point.identity())
    if differ:
        shown = ", ".join(f"{k} = {a!r}, the spec asks {b!r}" for k, (a, b) in differ.items())
        return f"{folder / RESULT} is the result of other inputs ({shown})"
    strain = saved.get("strain")
    if not isinstance(strain, (int, float)) or strain < asked.strain:
        return f"run to strain {strain!r}, the spec asks {asked.strain:g}"
    stop = str(record.get("run", {}).get("stop_reason", ""))
    if stop.startswith("measured"):  # stopped early: only as good as the targets it was measured to
        error, window = saved.get("target_error", 0.0), saved.get("min_window", 0.0)
        if asked.target_error == 0 or error > asked.target_error or window < asked.min_window:
            return (f"measured to target_error {error:g}, min_window {window:g}; the spec asks "
                    + ("the full strain" if asked.target_error == 0 else
                       f"target_error {asked.target_error:g}, min_window {asked.min_window:g}"))
    try:
        read_row(folder)
    except ValueError as exc:
        return str(exc)
    return None


def is_done(point: RunPoint, folder) -> bool:
    """The folder holds a finished run of `point` (:func:`not_done` is None).

    Parameters
    ----------
    point : RunPoint
    folder : path-like
        Its run folder.

    Returns
    -------
    bool
    """
    return not_done(point, folder) is None


def run_point(point: dict, folder: str, threads: int = 1) -> str:
    """Run (or resume) one DEM point in `folder`; executed on a Dask worker.  A point already done is not
    run again; a folder holding a checkpoint resumes from it.

    Parameters
    ----------
    point : dict
        The point as ``RunPoint.as_dict()`` gives it.
    folder : str
        Its run folder.
    threads : int
        Numba threads of the run.

    Returns
    -------
    str
        The folder.

    Raises
    ------
    RuntimeError
        The run returned without the point being done (the reason named); an error of the run itself
        propagates.
    """
    import numba

    from dem.run import CHECKPOINT, resume_shear, run_shear

    numba.set_num_threads(threads)
    folder, p = Path(folder), RunPoint(RunInputs(**point))
    if is_done(p, folder):
        return str(folder)
    campaign = (folder.parent,)  # other points' files do not make this run's source tree dirty
    inputs = p.inputs
    if (folder / CHECKPOINT).exists():
        resume_shear(folder, strain=inputs.strain, target_error=inputs.target_error, min_window=inputs.min_window,
                     expect=inputs, exclude=campaign)
    else:
        run_shear(inputs, out=folder, exclude=campaign)
    reason = not_done(p, folder)
    if reason is not None:
        raise RuntimeError(f"the run ended, but the point is not done: {reason}")
    return str(folder)


@dataclass
class SweepReport:
    """What a sweep did: points done before, run now, failed (with their errors), and the gathered table.

    Attributes
    ----------
    skipped : list of str
        The folders of the points done before the sweep started.
    finished : list of str
        The folders of the points this sweep ran to done.
    failed : dict
        ``folder -> one-line reason`` of the points that failed twice.
    table : pandas.DataFrame or None
        The gathered table (:func:`gather_table`), None when no point is done.
    wall_time_s : float
        The sweep's wall time, in seconds.
    interrupted : bool
        Whether Ctrl-C or SIGTERM stopped the sweep.
    stopped_by : str
        After an interrupt: "SIGINT" (Ctrl-C) or "SIGTERM"; else empty.
    unfinished : list of str
        After an interrupt: the folders of the points not done.
    stale_table : pathlib.Path or None
        Where a table.parquet of another spec was renamed aside (table.stale.parquet), else None.
    """

    skipped: list = field(default_factory=list)
    finished: list = field(default_factory=list)
    failed: dict = field(default_factory=dict)  # folder -> one-line reason
    table: pd.DataFrame | None = None
    wall_time_s: float = 0.0
    interrupted: bool = False
    stopped_by: str = ""  # after an interrupt: "SIGINT" (Ctrl-C) or "SIGTERM"
    unfinished: list = field(default_factory=list)  # after an interrupt: the points not done
    stale_table: Path | None = None  # a table.parquet of another spec, renamed aside (table.stale.parquet)


class SweepInterrupted(Exception):
    """Ctrl-C (or SIGTERM) stopped a sweep; `report` says which points finished before.

    Parameters
    ----------
    report : SweepReport
        The interrupted sweep's report (``interrupted`` true, ``unfinished`` listed); kept as ``self.report``.
    """

    def __init__(self, report: SweepReport):
        self.report = report
        super().__init__(f"interrupted: {len(report.finished)} run(s) finished, {len(report.unfinished)} not")


def gather_table(campaign: Campaign, out) -> pd.DataFrame:
    """The rows of every done point, in campaign order, validated against the fitting schema.

    Parameters
    ----------
    campaign : Campaign
    out : path-like
        The campaign folder.

    Returns
    -------
    pandas.DataFrame
        One row per done point, its ``run`` column the point's folder name.

    Raises
    ------
    ValueError
        No point is done yet, or a row fails the schema.
    """
    out = Path(out)
    rows = []
    for point in campaign.points:
        if is_done(point, out / point.folder):
            row = read_row(out / point.folder)
            row["run"] = point.folder
            rows.append(row)
    if not rows:
        raise ValueError(f"{out}: no finished run to gather yet")
    return validate_table(pd.concat(rows, ignore_index=True), source=f"{out} (gathered rows)")


def _client(scheduler, n_workers):
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout=CONNECT_TIMEOUT), None
        except (OSError, TimeoutError) as exc:
            raise ValueError(f"cannot connect to the Dask scheduler at {scheduler} ({exc})") from None
    # silence_logs: a failing point is reported once, in one line, not as the workers' tracebacks.
    # worker-ttl off: a Numba kernel (its compilation, or a long call) holds the worker's GIL, so its heartbeat
    # stops; with Dask's default TTL (5 minutes) the scheduler then drops a worker that is busy computing, and
    # the sweep, left without workers, stopped as if SIGTERM had ended them.  A local worker that really dies
    # closes its connection, which the scheduler sees without a TTL.
    import dask

    with dask.config.set({"distributed.scheduler.worker-ttl": None}):
        cluster = LocalCluster(n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=":0", silence_logs=logging.CRITICAL)
    for nanny in cluster.workers.values():  # a worker that dies (SIGTERM, SIGKILL) is not restarted to
        with contextlib.suppress(AttributeError):  # retake the freed locks and start its runs again
            nanny.close_gracefully(reason="cohesive sweep: workers are never restarted")
    return Client(cluster), cluster


def _workers_left(client) -> int:
    try:
        return len(client.scheduler_info(n_workers=-1)["workers"])
    except TypeError:  # older distributed: no n_workers argument
        return len(client.scheduler_info()["workers"])


WORK_POLL_S = 30.0  # how often a sweep reads its runs' checkpoints for the work-progress callback


def _completed(futures, client, poll_s=0.2, check_every_s=2.0, on_tick=None, tick_every_s=WORK_POLL_S):
    """The futures in the order they end; KeyboardInterrupt("workers gone") when no worker is left to run
    the others (every worker of a local cluster, `client` given, was stopped, e.g. by a SIGTERM to the
    process group).  `on_tick()` is called at the start and every `tick_every_s` while waiting."""
    pending, checked, ticked = list(futures), time.monotonic(), -float("inf")
    while pending:
        ended = [f for f in pending if f.done()]
        for future in ended:
            pending.remove(future)
            yield future
        if ended or not pending:
            continue
        if on_tick is not None and time.monotonic() - ticked >= tick_every_s:
            ticked = time.monotonic()
            on_tick()
        time.sleep(poll_s)
        if client is not None and time.monotonic() - checked > check_every_s:
            checked = time.monotonic()
            if _workers_left(client) == 0:
                raise KeyboardInterrupt("SIGTERM: every worker was stopped")


def _one_line(exc) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def sweep(campaign: Campaign, out, *, scheduler: str | None = None, n_workers: int | None = None,
          runner: Callable = run_point, progress: Callable[[int, int], None] | None = None,
          work: Callable[[float, float], None] | None = None) -> SweepReport:
    """Run every unfinished point of `campaign` under `out` on Dask and gather the table.

    Parameters
    ----------
    campaign : Campaign
        The points and their settings (:func:`cohesive.campaign.spec.load_campaign`).
    out : path-like
        The campaign folder: one sub-folder per point, then ``table.parquet``.
    scheduler : str, optional
        Address of an existing Dask scheduler; None starts a LocalCluster.
    n_workers : int, optional
        Workers of the LocalCluster (default: one per core).
    runner : callable
        ``runner(point_dict, folder)`` runs one point (default :func:`run_point`); retried once on error.
    progress : callable, optional
        ``progress(done, total)`` after each point that ends (the command line draws a bar from it);
        a bool is accepted and ignored (the library draws no bar itself).
    work : callable, optional
        ``work(run, planned)``: the particle-steps of the points to run that are done and planned
        (:func:`cohesive.campaign.cost.work_done`, from their checkpoints), at the start, every
        :data:`WORK_POLL_S` seconds and after each point that ends; hour-long runs show progress by it.

    Returns
    -------
    SweepReport
        Which points were skipped, finished or failed, and the gathered table.

    Raises
    ------
    SweepInterrupted
        On Ctrl-C, after stopping the workers and writing sweep.json.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with FolderLock(out, SWEEP_LOCK), _stop_on_signals():
        remove_stale_temporaries(out)
        return _sweep(campaign, out, scheduler, n_workers, runner, progress, work)


def _raise_interrupt(signum, _frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


@contextlib.contextmanager
def _stop_on_signals():
    """SIGINT and SIGTERM raise KeyboardInterrupt in the sweep's main thread, whatever disposition the process
    inherited: a sweep started in the background from a non-interactive shell gets SIGINT ignored, and
    Ctrl-C (or ``kill -INT``) must still stop it.  Elsewhere than the main thread nothing is installed."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signum: signal.signal(signum, _raise_interrupt) for signum in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _sweep(campaign, out, scheduler, n_workers, runner, progress, work=None):
    start = time.time()
    report = SweepReport()
    report.stale_table = set_aside_stale_table(campaign, out)
    todo = []
    for point in campaign.points:
        if is_done(point, out / point.folder):
            report.skipped.append(point.folder)
        else:
            todo.append(point)
    if todo:
        _run_all(todo, out, scheduler, n_workers, runner, progress, report, work)
    if report.interrupted:  # what is on disk is what finished
        report.finished = [p.folder for p in todo if is_done(p, out / p.folder)]
        report.unfinished = [p.folder for p in todo if p.folder not in report.finished]
        report.failed = {k: v for k, v in report.failed.items() if k in report.unfinished}
    report.wall_time_s = time.time() - start
    atomic_write_json(out / "sweep.json", {
        "source": campaign.source, "points": [p.as_dict() | {"folder": p.folder} for p in campaign.points],
        "skipped": report.skipped, "finished": report.finished, "failed": report.failed,
        "interrupted": report.interrupted, "stopped_by": report.stopped_by, "unfinished": report.unfinished,
        "wall_time_s": report.wall_time_s, "provenance": provenance(),
    })
    if report.failed:
        atomic_write_json(out / "failures.json", report.failed)
    elif (out / "failures.json").exists() and not report.interrupted:
        (out / "failures.json").unlink()
    if report.skipped or report.finished:
        report.table = gather_table(campaign, out)
        atomic_write_parquet(out / "table.parquet", stamp_gathered(report.table, campaign, out))
    if report.interrupted:
        raise SweepInterrupted(report)
    return report


def _run_all(todo: list[RunPoint], out, scheduler, n_workers, runner, progress, report, work=None):
    client, cluster = _client(scheduler, n_workers)
    futures = {}
    tick = (lambda: work(*work_done(todo, out))) if callable(work) else None
    try:
        futures = {client.submit(runner, p.as_dict(), str(out / p.folder), key=f"run-{p.folder}",
                                 retries=1, pure=False): p for p in todo}
        for done, future in enumerate(_completed(futures, client if cluster else None, on_tick=tick), start=1):
            point = futures[future]
            if future.status == "finished":
                reason = not_done(point, out / point.folder)
                if reason is None:
                    report.finished.append(point.folder)
                else:
                    report.failed[point.folder] = f"the run ended, but the point is not done: {reason}"
            else:
                report.failed[point.folder] = _one_line(future.exception())
                logger.info("point %s failed: %s", point.folder, report.failed[point.folder])
            if callable(progress):
                progress(done, len(todo))
            if tick is not None:
                tick()
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM turned into one by the command line
        report.interrupted, report.stopped_by = True, "SIGTERM" if "SIGTERM" in str(exc) else "SIGINT"
        with contextlib.suppress(Exception):
            client.cancel(list(futures))
    finally:
        with contextlib.suppress(Exception):
            client.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()
