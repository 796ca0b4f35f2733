"""Re-analysing a campaign from its run folders with the current analysis, without a single new step.

    table = reanalyse(load_campaign("data/dem/campaign.toml"), "data/dem")

Every point whose folder holds a finished run is analysed anew from its files
(:meth:`dem.result.ShearResult.from_folder`: result.json, timeseries.parquet and the bin sums of bins.npz
or of its checkpoint), its result files are rewritten, and the rows are gathered into table.parquet, with
each cohesive row's C = 0 baseline beside it (:func:`dem.shear_bands.baseline_check`).  A run's own
provenance is kept; the re-analysis adds its own under ``provenance.reanalysis``.

A run whose analysis finds that it measured no point (:class:`dem.result.FlowFailed`: its grains lost the
imposed pressure) is a failure, never a row: its result.json gets status "failed" with the reason (its
samples and bin sums stay, for a later analysis), and out/failures.json lists it beside the runs that
aborted, one reason each.
"""
from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pandas as pd

from dem.result import FlowFailed, ShearResult
from dem.run_folder import RunFolderError, differing_inputs, read_result, write_output_set
from dem.shear_bands import baseline_check
from rheology.provenance import atomic_write_json, atomic_write_parquet, json_text, provenance
from rheology.table import validate_table

from .spec import Campaign, set_aside_stale_table, stamp_gathered


def reanalyse(campaign: Campaign, out, *, on_run=None) -> pd.DataFrame:
    """Re-analyse every finished run of `campaign` under folder `out`, rewrite its result files, gather
    and write out/table.parquet and out/failures.json (the runs that aborted or measured no point, with
    their reasons).  Points without a finished run are skipped.

    Parameters
    ----------
    campaign : Campaign
        The points whose run folders are re-analysed (:func:`cohesive.campaign.spec.load_campaign`).
    out : path-like
        The campaign folder: one sub-folder per point; a table.parquet of another spec is set aside first
        (:func:`cohesive.campaign.spec.set_aside_stale_table`).
    on_run : callable, optional
        ``on_run(folder_name, outcome)`` after each point (progress): `outcome` is the
        :class:`dem.result.ShearResult`, or a str saying why the point gave no row.

    Returns
    -------
    pandas.DataFrame
        The validated table of the re-analysed rows, with the C = 0 baseline columns
        (:func:`dem.shear_bands.baseline_check`), as written to out/table.parquet.

    Raises
    ------
    ValueError
        No point of `campaign` has a finished run to re-analyse under `out`.
    """
    out = Path(out)
    set_aside_stale_table(campaign, out)
    rows, failures = [], {}
    for point in campaign.points:
        folder = out / point.folder
        reason = _foreign(point, folder)
        if reason is not None:
            if on_run is not None:
                on_run(point.folder, reason)
            continue
        record = json.loads((folder / "result.json").read_text())
        if record.get("status") == "aborted":
            failures[point.folder] = f"RunAborted: {record.get('reason', 'no reason given')}"
        try:
            result = ShearResult.from_folder(folder, exclude=(out,))
        except FlowFailed as exc:
            failures[point.folder] = f"FlowFailed: {exc}"
            _mark_failed(folder, record, str(exc), out)
            if on_run is not None:
                on_run(point.folder, f"failed: {exc}")
            continue
        except ValueError as exc:
            if on_run is not None:
                on_run(point.folder, str(exc))
            continue
        result.write(folder)
        row = result.table_row()
        row["run"] = point.folder
        rows.append(row)
        if on_run is not None:
            on_run(point.folder, result)
    if not rows:
        raise ValueError(f"{out}: no finished run to re-analyse")
    table = baseline_check(validate_table(pd.concat(rows, ignore_index=True), source=f"{out} (re-analysed rows)"))
    atomic_write_parquet(out / "table.parquet", stamp_gathered(table, campaign, out))
    if failures:
        atomic_write_json(out / "failures.json", failures)
    elif (out / "failures.json").exists():
        (out / "failures.json").unlink()
    return table


def _mark_failed(folder: Path, record: dict, reason: str, out: Path) -> None:
    """The run's result.json as status "failed" with `reason`; its row and derived files removed."""
    failed = {k: v for k, v in record.items() if k in ("inputs", "physical", "run", "provenance")}
    failed["provenance"] = dict(failed.get("provenance", {}), reanalysis=provenance(
        seed=record.get("inputs", {}).get("seed"), exclude=(out,)))
    write_output_set(folder, {"result.json": json_text({"status": "failed", "reason": reason, **failed})},
                     remove=("table_row.csv", "profile.parquet", "banding.parquet"))


def _foreign(point, folder):
    """Why `folder` holds no run of `point` to re-analyse (None: it does).  The labels of a row come from
    the folder's own result.json: a folder holding another point's run (two folders swapped, a copy) is
    never gathered under this point's name."""
    try:
        record = read_result(folder)
    except RunFolderError as exc:
        return str(exc)
    if record is None:
        return "no result.json: not run yet"
    differ = differing_inputs(record["inputs"], point.identity())
    if differ:
        shown = ", ".join(f"{k} = {a!r} there, the spec asks {b!r}" for k, (a, b) in differ.items())
        return f"{folder / 'result.json'} is the result of another point ({shown}); not gathered"
    return None


def class_counts(table: pd.DataFrame) -> dict:
    """Rows per (steady, banding class).

    Parameters
    ----------
    table : pandas.DataFrame
        A gathered table with the columns ``steady`` (bool) and ``banding_class``.

    Returns
    -------
    dict
        ``("steady" or "not steady", banding class) -> number of rows``.
    """
    return dict(Counter(zip(table["steady"].map({True: "steady", False: "not steady"}), table["banding_class"])))
