"""Campaign specs, and the Dask sweep: skipping, resuming, retrying, reporting failures, gathering."""
import json
from pathlib import Path

import pandas as pd
import pytest

from cohesive.campaign.spec import RUN_DEFAULTS, load_campaign, parse_campaign, spec_hash, with_settings
from cohesive.campaign.sweep import gather_table, sweep
from dem.inputs import RunInputs
from rheology.table import GATHERED

DATA = Path(__file__).resolve().parents[1] / "data"

SPEC = """
[run]
N = 300
strain = 2.0

[[grid]]
I = [0.1, 0.2]
C = [0, 5]
K = [1e-3]

[[points]]
I = 0.1
C = 0
K = 1e-3          # a duplicate of a grid point: counted once

[[points]]
I = 0.05
C = 20
K = 1e-4
strain = 4
seed = 3
"""


def test_parse_grid_points_and_defaults():
    campaign = parse_campaign(SPEC)
    assert len(campaign.points) == 5
    first, last = campaign.points[0], campaign.points[-1]
    got = (first.I, first.C, first.K, first.N, first.strain, first.e, first.mu_p)
    assert got == (0.1, 0.0, 1e-3, 300, 2.0, 0.5, 0.5)
    assert (last.strain, last.seed, last.N) == (4.0, 3, 300)
    assert last.folder == "I0.05_C20_K0.0001_N300_seed3"
    assert len({p.folder for p in campaign.points}) == 5
    assert with_settings(campaign, N=500).points[0].N == 500
    assert parse_campaign("[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]").points[0].N == RUN_DEFAULTS["N"]


@pytest.mark.parametrize("text,match", [
    ("[[grid]]\nI=[0.1]\nC=[0]", r"\[\[grid\]\] #1: missing K"),
    ("[run]\nNN=3\n[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]", r"\[run\]: unknown key\(s\) \['NN'\]"),
    ("[[grid]]\nI=[0.1]\nC=['x']\nK=[1e-3]", r"C = 'x' is not a number"),
    ("[[grid]]\nI=[-0.1]\nC=[0]\nK=[1e-3]",
     r"point I-0.1_C0_K0.001_N2000_seed0: I = -0.1 is out of range; allowed: I in"),
    # the spec's values pass the checks of `cohesive shear` (dem.run.RunInputs), not weaker ones of its own
    ("[[grid]]\nI=[0.1]\nC=[0]\nK=[0.5]", r"K = 0.5 is out of range; allowed: K in \(0.0, 0.1\]"),
    ("[run]\nN=50\n[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]", r"N = 50 is out of range; allowed: an integer N >= 100"),
    ("[run]\nseed=-2\n[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]", r"seed = -2 is out of range"),
    ("[[grid]]\nI=[5.0]\nC=[0]\nK=[1e-3]", r"I = 5.0 is out of range"),
    ("[run]\nsample_strain=1e-9\n[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]",
     r"point I0.1_C0_K0.001_N2000_seed0: sample_strain = 1e-09 is out of range; allowed: sample_strain >= gdot dt"),
    ("allow_dirty = 1\n[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]", r"allow_dirty = 1 is not allowed; allowed: true or false"),
    ("[run]\nN=2.5\n[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]", r"N = 2.5 must be a whole number"),
    ("[run]\nN=100", r"the campaign has no points"),
    ("[[grid]\n", r"not valid TOML"),
    ("[sweep]\nx=1", r"unknown table\(s\) \['sweep'\]"),
    ("[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]\n[[points]]\nI=0.1\nC=0\nK=1e-3\nstrain=20",
     r"point I0.1_C0_K0.001_N2000_seed0 is given twice with different settings \{'strain': \(10.0, 20.0\)\}"),
])
def test_spec_errors_name_table_and_key(text, match):
    with pytest.raises(ValueError, match=match):
        parse_campaign(text, source="spec.toml")


def test_a_point_is_its_run_inputs_and_the_shipped_tables_still_name_their_specs():
    """A point wraps the RunInputs of `cohesive shear`; what a gathered table's mark hashes is the point in
    the spec's terms (RunPoint.as_dict), so the marks of the shipped tables still name their specs (another
    hash would set each of them aside as stale at the next sweep)."""
    point = parse_campaign("[run]\nN=300\nsample_strain=0.02\n[[grid]]\nI=[0.1]\nC=[2]\nK=[1e-3]").points[0]
    assert point.inputs == RunInputs(I=0.1, C=2.0, K=1e-3, N=300, sample_strain=0.02)
    assert (point.I, point.N, point.n_bins) == (0.1, 300, point.inputs.n_bins)
    marked = 0
    for table in sorted(DATA.glob("*/table.parquet")):
        mark = pd.read_parquet(table).attrs.get(GATHERED, {})
        if isinstance(mark, dict) and "spec_sha256" in mark:
            assert mark["spec_sha256"] == spec_hash(load_campaign(table.parent / "campaign.toml")), table
            marked += 1
    assert marked > 0


def _fake_dem(fail_C=None):
    """A stand-in for the DEM that writes what a finished run writes; raises for C == fail_C.

    Built as a closure so that Dask ships it to its worker processes by value."""
    def runner(point, folder):
        import dataclasses
        import json
        from pathlib import Path

        import pandas as pd

        from dem.inputs import RunInputs

        if point["C"] == fail_C:
            raise RuntimeError(f"overlap blew up at C = {point['C']}")
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "calls").open("a").write("x")
        pd.DataFrame([{"I": point["I"], "C": point["C"], "K": point["K"], "mu": 0.3 + 0.01 * point["C"]}]).to_csv(
            folder / "table_row.csv", index=False)
        inputs = dataclasses.asdict(RunInputs(**point))  # every input, as a run's result.json holds them
        (folder / "result.json").write_text(json.dumps({"status": "steady", "inputs": inputs}))
        return str(folder)
    return runner


def test_sweep_on_a_local_cluster_reports_failures_skips_done_and_gathers(tmp_path):
    campaign = parse_campaign(SPEC)
    report = sweep(campaign, tmp_path, runner=_fake_dem(fail_C=5.0), n_workers=2, progress=False)
    assert len(report.finished) == 3 and not report.skipped
    assert set(report.failed) == {"I0.1_C5_K0.001_N300_seed0", "I0.2_C5_K0.001_N300_seed0"}
    assert "overlap blew up at C = 5.0" in report.failed["I0.1_C5_K0.001_N300_seed0"]
    failures = json.loads((tmp_path / "failures.json").read_text())
    assert set(failures) == set(report.failed)  # reported on disk, not lost
    table = pd.read_parquet(tmp_path / "table.parquet")
    assert len(table) == 3 and list(table["run"]) == [p.folder for p in campaign.points if p.C != 5]
    # the same command again: finished runs are skipped, the failed ones are tried again (and now succeed)
    again = sweep(campaign, tmp_path, runner=_fake_dem(fail_C=None), n_workers=1, progress=False)
    assert sorted(again.skipped) == sorted(report.finished) and len(again.finished) == 2 and not again.failed
    assert not (tmp_path / "failures.json").exists()
    for point in campaign.points:  # each finished run ran exactly once
        assert (tmp_path / point.folder / "calls").read_text() == "x"
    assert len(gather_table(campaign, tmp_path)) == 5
    # asking for more strain makes every run unfinished again
    longer = with_settings(campaign, strain=10.0)
    assert not sweep(longer, tmp_path, runner=_fake_dem(), n_workers=1, progress=False).skipped


def test_gather_without_results_is_an_error(tmp_path):
    with pytest.raises(ValueError, match="no finished run to gather yet"):
        gather_table(parse_campaign(SPEC), tmp_path)


def test_a_run_that_fails_once_is_retried(tmp_path):
    fake = _fake_dem()

    def flaky(point, folder):
        from pathlib import Path

        marker = Path(folder).with_suffix(".tried")
        if not marker.exists():
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.write_text("1")
            raise OSError("worker lost its disk for a moment")
        return fake(point, folder)

    campaign = parse_campaign("[run]\nN=300\n[[grid]]\nI=[0.1]\nC=[0, 1]\nK=[1e-3]")
    report = sweep(campaign, tmp_path, runner=flaky, n_workers=1, progress=False)
    assert len(report.finished) == 2 and not report.failed


def test_the_sweep_reports_its_work_in_particle_steps(tmp_path):
    """work(run, planned) starts at nothing run (no checkpoint yet) and ends with every finished point's
    steps, N strain/(gdot dt) each; a point that failed adds none."""
    from cohesive.campaign.cost import planned_steps

    campaign = parse_campaign(SPEC)
    calls = []
    sweep(campaign, tmp_path, runner=_fake_dem(fail_C=5.0), n_workers=1, progress=False,
          work=lambda run, planned: calls.append((run, planned)))
    planned = sum(p.N * planned_steps(p) for p in campaign.points)
    finished = sum(p.N * planned_steps(p) for p in campaign.points if p.C != 5)
    assert calls[0] == (0.0, pytest.approx(planned))
    assert calls[-1] == (pytest.approx(finished), pytest.approx(planned))
    assert all(b[0] >= a[0] for a, b in zip(calls, calls[1:]))
