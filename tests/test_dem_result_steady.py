"""A run's analysis (dem.result) on the files of a shipped run, altered where a test needs it: a run that
lost its pressure is a failure with its reason, never a row, and a run too short to analyse is a row
marked unsteady."""
import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from cohesive.campaign.reanalysis import reanalyse
from cohesive.campaign.spec import Campaign, RunPoint
from dem.inputs import RunInputs
from dem.result import PRESSURE_LOST, FlowFailed, ShearResult

RUN = Path(__file__).resolve().parents[1] / "data" / "dem-n2000" / "I0.07_C0_K0.001_N2000_seed1"


def copy_run(tmp_path, scale_pressure=1.0, keep=None):
    """The shipped run in a campaign folder under tmp_path: P and tau of the shear stages times
    `scale_pressure` (mu unchanged), and only the first `keep` samples."""
    out = tmp_path / "campaign"
    folder = out / RUN.name
    shutil.copytree(RUN, folder)
    ts = pd.read_parquet(folder / "timeseries.parquet")
    shear = ts["stage"] >= 1
    ts.loc[shear, ["P", "tau"]] *= scale_pressure
    if keep is not None:
        ts = ts.iloc[:keep]
    ts.to_parquet(folder / "timeseries.parquet")
    return out, folder


def test_a_run_that_lost_its_pressure_is_a_failure_with_its_reason_never_a_row(tmp_path):
    out, folder = copy_run(tmp_path, scale_pressure=0.5 * PRESSURE_LOST)
    with pytest.raises(FlowFailed, match="lost its pressure"):
        ShearResult.from_folder(folder)
    inputs = json.loads((folder / "result.json").read_text())["inputs"]
    point = RunPoint(RunInputs(**{k: inputs[k] for k in ("I", "C", "K", "N", "seed", "strain", "e", "mu_p")}))
    assert point.folder == RUN.name
    # a second, healthy run (the same files under another seed's folder) keeps the table non-empty
    ok_point = RunPoint(RunInputs(**{k: inputs[k] for k in ("I", "C", "K", "N", "strain", "e", "mu_p")}, seed=2))
    shutil.copytree(RUN, out / ok_point.folder)
    record = json.loads((out / ok_point.folder / "result.json").read_text())
    record["inputs"]["seed"] = 2  # its own result.json names its point (reanalyse gathers no foreign folder)
    (out / ok_point.folder / "result.json").write_text(json.dumps(record))
    table = reanalyse(Campaign((point, ok_point), "test"), out)
    assert list(table["run"]) == [ok_point.folder]
    failures = json.loads((out / "failures.json").read_text())
    assert list(failures) == [RUN.name] and "lost its pressure" in failures[RUN.name]
    record = json.loads((folder / "result.json").read_text())
    assert record["status"] == "failed" and "lost its pressure" in record["reason"]
    assert not (folder / "table_row.csv").exists()


def test_a_healthy_run_keeps_its_row_and_says_which_quantities_are_steady():
    result = ShearResult.from_folder(RUN)
    row = result.table_row().iloc[0]
    assert row["steady"] == (row["steady_mu"] and row["steady_phi"] and row["steady_H"])
    assert row["steady_mu"] == result.window.quantities["mu"]["steady"]
    assert row["mu_err"] >= row["mu_err_blocks"] or not row["mu_err_understated"]


def test_a_run_too_short_to_analyse_gives_a_row_marked_unsteady(tmp_path):
    ts = pd.read_parquet(RUN / "timeseries.parquet")
    first = int((ts["stage"] < 1).sum())
    _, folder = copy_run(tmp_path, keep=first + 5)  # 5 samples after the compaction stage
    result = ShearResult.from_folder(folder)
    row = result.table_row().iloc[0]
    assert not row["steady"] and not row["steady_mu"] and row["steady_decided_by"].startswith("length")
    assert "too short to analyse" in result.window.reason
