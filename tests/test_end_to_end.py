"""A tiny real campaign through sweep -> table -> fit -> continuum predictions -> report."""
import dataclasses
import json
import os
import signal

import numpy as np
import pandas as pd
import pytest

from cohesive.campaign.spec import parse_campaign
from cohesive.campaign.sweep import sweep
from cohesive.verification.verify import verify
from dem.run import run_shear
from dem.stop import RunInterrupted

SPEC = """
[run]
N = 300
strain = 8.0
seed = 0
min_window = 0.5

[[grid]]
I = [0.3, 0.25, 0.2, 0.15]
C = [0, 5]
K = [1e-3]
"""


def test_tiny_campaign_end_to_end(tmp_path):
    campaign = parse_campaign(SPEC)
    runs = tmp_path / "runs"
    # one point was interrupted in an earlier session (SIGTERM, as a batch system sends at its walltime):
    # its folder holds a checkpoint and no result
    first = campaign.points[0]

    def terminate_after_30_samples(run, row):
        if run.progress["samples"] == 30:
            os.kill(os.getpid(), signal.SIGTERM)

    with pytest.raises(RunInterrupted):
        run_shear(dataclasses.replace(first.inputs, strain=0.5), out=runs / first.folder,
                  on_sample=terminate_after_30_samples)
    assert (runs / first.folder / "checkpoint.npz").exists() and not (runs / first.folder / "result.json").exists()

    report = sweep(campaign, runs, n_workers=2, progress=False)
    assert not report.failed and len(report.finished) == len(campaign.points) == 8
    resumed = json.loads((runs / first.folder / "result.json").read_text())
    assert [s["session"] for s in resumed["run"]["sessions"]] == [1, 2]  # continued, not restarted

    table = pd.read_parquet(runs / "table.parquet")
    assert len(table) == 8
    by_I = table.pivot_table(index="I_imposed", columns="C_imposed", values="mu")
    assert (by_I[5.0] > by_I[0.0]).all()  # cohesion raises friction at every inertial number
    dry = table[table["C_imposed"] == 0].sort_values("I")
    # mu(I) rises without cohesion: over I = 0.15 to 0.3 by ~0.1, against a scatter of ~0.02 between these
    # short N = 300 runs, so the fitted slope is positive (one pair of neighbours may still swap)
    assert np.polyfit(dry["I"], dry["mu"], 1)[0] > 0
    assert ((dry["mu"] > 0.2) & (dry["mu"] < 0.7)).all()

    # every row says why it is (not) steady and how its flow is classified
    assert table["steady_decided_by"].str.len().gt(0).all()
    assert set(table["banding_class"]) <= {"homogeneous", "banded", "intermittent", "unresolved"}
    assert (table["homogeneous"] <= table["steady_mu"]).all()  # homogeneous implies mu steady
    # N = 300 runs of a few strain units rarely pass every steady test (converged errors, no trend, the
    # barostat identity): the rest of the loop is exercised on all rows, marked as the fits require
    table = table.assign(steady=True, steady_mu=True, homogeneous=True, banding_class="homogeneous")
    out = tmp_path / "verify"
    result = verify(table, out, laws=["macaulay", "rognon"], folds=4, progress=False)
    assert set(result.comparison["law"]) == {"macaulay", "rognon"}
    study = result.banding_study  # every row compared, or left out with its reason (mu or class not measured)
    assert len(study.rows) + len(study.dropped) == len(table) and (study.dropped["reason"] != "").all()
    assert (result.banding.loc[result.banding["kind"] == "law", "reason"] == "").all()
    assert result.banding["delta_v_dem"].notna().all()
    assert "## Banding: continuum prediction against the DEM" in (out / "report.md").read_text()
