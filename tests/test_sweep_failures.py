"""A sweep counts a point done only when it is: aborted, corrupt and partial points are retried and reported,
never counted as finished (cohesive.campaign.sweep.not_done), and Ctrl-C stops the workers and says what finished."""
import json
import os
import signal
import time
from pathlib import Path

import pytest
from test_campaign_sweep import _fake_dem

from cohesive.campaign.spec import parse_campaign
from cohesive.campaign.sweep import SweepInterrupted, not_done, sweep
from cohesive.cli import main

# the reproduction of issue 12: once "2 run(s) finished, 0 failed", exit 0
ABORTING = """
[run]
N = 100
strain = 2

[[points]]
I = 0.1
C = 1e300
K = 1e-3

[[points]]
I = 0.01
C = 2
K = 1e-3
"""


def test_an_aborted_point_is_retried_reported_and_never_counted_as_finished(tmp_path, capfd):
    spec, out = tmp_path / "ab.toml", tmp_path / "camp"
    spec.write_text(ABORTING)
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--allow-dirty"]) == 1
    captured = capfd.readouterr()  # at file-descriptor level: the Dask workers' output too
    assert "1 run(s) finished, 0 already done, 1 failed" in captured.out
    aborted = "I0.1_C1e+300_K0.001_N100_seed0"
    failures = [line for line in captured.err.splitlines() if line.startswith("failed: ")]
    assert failures == [line for line in captured.err.splitlines() if aborted in line]
    assert len(failures) == 1 and "RunAborted: the state became NaN/inf" in failures[0]
    assert "Traceback" not in captured.err and "Compute Failed" not in captured.err
    assert "RunAborted" in json.loads((out / "failures.json").read_text())[aborted]
    point = parse_campaign(ABORTING).points[0]
    assert not_done(point, out / aborted).startswith("the run aborted: the state became NaN/inf")
    assert main(["sweep", str(spec), "--out", str(out), "--dry-run"]) == 0
    assert f"{aborted:45s} strain 2  to run  (the run aborted" in capfd.readouterr().out
    # a later sweep retries it, rather than skipping it as done
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--allow-dirty"]) == 1
    assert "0 run(s) finished, 1 already done, 1 failed" in capfd.readouterr().out


def _done_folder(tmp_path, **changes):
    point = parse_campaign("[run]\nN=300\n[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]").points[0]
    folder = tmp_path / point.folder
    _fake_dem()(point.as_dict(), str(folder))
    assert not_done(point, folder) is None
    record = json.loads((folder / "result.json").read_text())
    record.update(changes)
    (folder / "result.json").write_text(json.dumps(record))
    return point, folder


@pytest.mark.parametrize("damage, reason", [
    (lambda f: (f / "table_row.csv").write_text('I,C\n"x'), "table_row.csv cannot be read"),
    (lambda f: (f / "table_row.csv").unlink(), "table_row.csv is missing"),
    (lambda f: (f / "table_row.csv").write_text("I,C,K,mu\n0.1,0,0.001,0.3\n0.1,0,0.001,0.3\n"), "holds 2 rows"),
    (lambda f: (f / "table_row.csv").write_text("I,C,K,mu\n-0.1,0,0.001,0.3\n"), "table_row.csv: column 'I'"),
    (lambda f: (f / "result.json").write_text('{"status": "steady", "inp'), "result.json cannot be read"),
    (lambda f: (f / "result.json").write_text('{"status": "running", "inputs": {}}'), "status 'running'"),
])
def test_corrupt_or_partial_points_are_not_done(tmp_path, damage, reason):
    point, folder = _done_folder(tmp_path)
    damage(folder)
    assert reason in not_done(point, folder)


def test_a_result_of_other_inputs_or_a_shorter_run_is_not_done(tmp_path):
    point, folder = _done_folder(tmp_path)
    record = json.loads((folder / "result.json").read_text())
    (folder / "result.json").write_text(json.dumps(dict(record, inputs=dict(record["inputs"], e=0.9))))
    assert "other inputs (e = 0.9, the spec asks 0.5)" in not_done(point, folder)
    (folder / "result.json").write_text(json.dumps(dict(record, inputs=dict(record["inputs"], strain=1.0))))
    assert "run to strain 1.0, the spec asks 10" in not_done(point, folder)


def test_a_corrupt_row_is_run_again_and_a_runner_that_leaves_none_fails(tmp_path):
    campaign = parse_campaign("[run]\nN=300\n[[grid]]\nI=[0.1]\nC=[0, 1]\nK=[1e-3]")
    assert len(sweep(campaign, tmp_path, runner=_fake_dem(), n_workers=1, progress=False).finished) == 2
    first = tmp_path / campaign.points[0].folder
    (first / "table_row.csv").write_text('I,C\n"x')  # once: exit 0, one row fewer in the table
    report = sweep(campaign, tmp_path, runner=_fake_dem(), n_workers=1, progress=False)
    assert report.finished == [first.name] and (first / "calls").read_text() == "xx"
    assert len(report.table) == 2

    def rowless(point, folder):
        _fake_dem()(point, folder)
        Path(folder, "table_row.csv").unlink()
        return folder

    longer = parse_campaign("[run]\nN=300\nstrain=20\n[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]")
    report = sweep(longer, tmp_path, runner=rowless, n_workers=1, progress=False)
    assert "the run ended, but the point is not done" in report.failed[first.name]
    assert "table_row.csv is missing" in report.failed[first.name]


@pytest.fixture(params=["default", "ignored"])
def sigint_disposition(request):
    """SIGINT as a terminal gives it (Python's KeyboardInterrupt) and as a background start from a
    non-interactive shell does (ignored): the sweep must stop on Ctrl-C under both."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler if request.param == "default"
                             else signal.SIG_IGN)
    yield request.param
    signal.signal(signal.SIGINT, previous)


def test_ctrl_c_stops_the_workers_and_says_which_points_finished(tmp_path, sigint_disposition):
    campaign = parse_campaign("[run]\nN=300\n[[grid]]\nI=[0.1]\nC=[0, 1]\nK=[1e-3]")
    fake, parent = _fake_dem(), os.getpid()
    done_first = tmp_path / campaign.points[0].folder / "table_row.csv"
    never = tmp_path / "never-released"

    def runner(point, folder):
        if point["C"] == 1.0:  # wait until the other point is done, then press Ctrl-C in the sweep
            while not done_first.exists():
                time.sleep(0.05)
            os.kill(parent, signal.SIGINT)
            while not never.exists():  # still running when the workers are stopped
                time.sleep(0.05)
        return fake(point, folder)

    with pytest.raises(SweepInterrupted) as info:
        sweep(campaign, tmp_path, runner=runner, n_workers=2, progress=False)
    report = info.value.report
    assert report.interrupted and report.finished == [campaign.points[0].folder]
    assert report.unfinished == [campaign.points[1].folder]
    assert report.stopped_by == "SIGINT"
    record = json.loads((tmp_path / "sweep.json").read_text())
    assert record["interrupted"] and record["finished"] == report.finished
    assert not (tmp_path / "sweep.lock").exists()
    assert signal.getsignal(signal.SIGINT) is (signal.default_int_handler if sigint_disposition == "default"
                                               else signal.SIG_IGN)  # the sweep's handler is gone again


def test_a_worker_stopped_by_sigterm_is_not_restarted_to_run_its_point_again(tmp_path):
    campaign = parse_campaign("[run]\nN=300\n[[grid]]\nI=[0.1]\nC=[0, 1]\nK=[1e-3]")
    fake = _fake_dem()
    starts = tmp_path / "starts"

    def runner(point, folder):
        if point["C"] == 1.0:  # the batch system's SIGTERM reaches the worker running this point
            with open(starts, "a") as handle:
                handle.write("x")
            os.kill(os.getpid(), signal.SIGTERM)
            while True:
                time.sleep(0.05)
        return fake(point, folder)

    with pytest.raises(SweepInterrupted) as info:
        sweep(campaign, tmp_path, runner=runner, n_workers=1, progress=False)
    assert starts.read_text() == "x"  # no restarted worker took the point up again
    assert info.value.report.stopped_by == "SIGTERM"
    assert info.value.report.finished == [campaign.points[0].folder]
    assert info.value.report.unfinished == [campaign.points[1].folder]


@pytest.mark.parametrize("stopped_by, status", [("SIGINT", 130), ("SIGTERM", 143)])
def test_the_command_line_says_which_points_finished_when_interrupted(tmp_path, monkeypatch, capsys,
                                                                      stopped_by, status):
    import cohesive.campaign.sweep
    from cohesive.campaign.sweep import SweepReport

    def interrupted(campaign, out, **kwargs):
        raise SweepInterrupted(SweepReport(finished=["I0.1_C0"], unfinished=["I0.1_C1"], interrupted=True,
                                           stopped_by=stopped_by))

    monkeypatch.setattr(cohesive.campaign.sweep, "sweep", interrupted)
    spec = tmp_path / "spec.toml"
    spec.write_text("[run]\nN=300\n[[grid]]\nI=[0.1]\nC=[0, 1]\nK=[1e-3]\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "c"), "--allow-dirty"]) == status
    err = capsys.readouterr().err
    assert err == ("cohesive sweep: interrupted; 1 run(s) finished in this sweep (I0.1_C0), 1 not; run the same "
                   "command to continue them\n")


def _hold_the_gil(seconds):
    """One compiled call that keeps the GIL for about `seconds` (as a DEM kernel or its compilation does)."""
    import numba

    @numba.njit(cache=False)
    def spin(n):
        s = 0.0
        for i in range(n):
            s += (i % 7) * 1e-9
        return s

    spin(10)
    start = time.monotonic()
    spin(10_000_000)
    rate = 10_000_000 / max(time.monotonic() - start, 1e-6)
    spin(int(seconds * rate))


def test_a_worker_busy_in_compiled_code_longer_than_dasks_heartbeat_ttl_is_not_dropped(tmp_path):
    # the reproduction: with worker-ttl at its default, a point whose kernel held the GIL past the TTL lost its
    # worker, and the sweep stopped "interrupted ... SIGTERM" with nothing run; a 2 s TTL makes it quick
    import dask

    def runner(point, folder):
        _hold_the_gil(12.0)
        return _fake_dem()(point, folder)

    campaign = parse_campaign("[run]\nN=300\n[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]")
    with dask.config.set({"distributed.scheduler.worker-ttl": "2s"}):
        report = sweep(campaign, tmp_path, runner=runner, n_workers=1, progress=False)
    assert report.finished == [campaign.points[0].folder] and not report.interrupted
