"""Ctrl-C and SIGTERM (dem.stop): a checkpoint before stopping, whatever the period, and a message that is
true about it.  Before, a short run interrupted before its first periodic checkpoint was lost, and the
message said to resume."""
import signal

import numpy as np
import pandas as pd
import pytest
from test_run_folder import cohesive, wait_for

from cohesive.cli import main
from dem import checkpoint, run, run_folder

pytestmark = pytest.mark.usefixtures("one_thread")

ARGS = ["--I", "0.002", "--C", "2", "--K", "1e-3", "--N", "300", "--threads", "1", "--allow-dirty",
        "--no-progress"]


@pytest.mark.parametrize("signum, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_before_the_first_checkpoint_writes_one_and_says_resume(tmp_path, signum, status):
    out = tmp_path / "k2"
    process = cohesive("shear", *ARGS, "--strain", "2", "--checkpoint-every", "1e9", "--out", str(out))
    wait_for(out / run_folder.LOCK, process)  # the handlers are in place before the lock is taken
    process.send_signal(signum)
    _, err = process.communicate(timeout=120)
    assert process.returncode == status, err
    last = err.strip().splitlines()[-1]
    assert f"stopped by {signal.Signals(signum).name}" in last
    assert last.endswith(f"resume with: cohesive shear --resume {out} --allow-dirty")
    saved = checkpoint.load_checkpoint(out / run.CHECKPOINT)
    assert saved.progress["stage"] == "compaction" and saved.progress["checkpoints"] == 1
    assert not (out / "result.json").exists() and not (out / run_folder.LOCK).exists()
    if signum == signal.SIGTERM:  # and the resumed run is the uninterrupted one, bit for bit
        assert main(["shear", "--resume", str(out), "--strain", "0.6", "--allow-dirty", "--no-progress"]) == 0
        whole = run.ShearRun.start(run.RunInputs(I=0.002, C=2.0, K=1e-3, N=300, strain=0.6)).run()
        resumed = pd.read_parquet(out / "timeseries.parquet")
        for column in ("step", "P", "tau", "H"):
            assert np.array_equal(resumed[column], whole.timeseries()[column]), column


def test_an_interrupt_with_nothing_saved_says_so_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    from cohesive.commands import shear

    def interrupted(self, run, row):  # Ctrl-C pressed twice during the first sample: no checkpoint yet
        raise KeyboardInterrupt

    monkeypatch.setattr(shear.ProgressBar, "__call__", interrupted)
    out = tmp_path / "fresh"
    argv = ["shear", *ARGS, "--strain", "2", "--out", str(out)]
    assert main(argv) == 130
    err = capsys.readouterr().err
    assert err.strip().endswith("nothing was saved; start again with: cohesive " + " ".join(argv))
    assert not out.exists()


def test_the_first_checkpoint_comes_when_the_compaction_stage_ends(tmp_path):
    inputs = run.RunInputs(I=0.002, C=0.5, K=1e-3, N=120, strain=0.1, seed=3, sample_strain=0.002)
    seen = []
    run.ShearRun.start(inputs, out=tmp_path).run(
        checkpoint_every_s=1e9, on_sample=lambda r, row: seen.append((row["stage"], r.progress["stage"],
                                                                      r.progress["checkpoints"])))
    first = next(i for i, (_, _, count) in enumerate(seen) if count == 1)
    assert seen[first][1] != "compaction" and all(stage == "compaction" for _, stage, _ in seen[:first])
    assert all(count == 0 for _, _, count in seen[:first]) and len(seen) - first > 3


def test_a_stop_request_checkpoints_at_the_next_sample(tmp_path):
    class Requested:
        signal = signal.SIGTERM

    inputs = run.RunInputs(I=0.1, C=0.5, K=1e-3, N=120, strain=0.3, seed=3, sample_strain=0.02)
    shear = run.ShearRun.start(inputs, out=tmp_path)
    shear.run(max_samples=2, checkpoint_every_s=1e9)
    with pytest.raises(run.RunInterrupted, match="stopped by SIGTERM") as info:
        shear.run(checkpoint_every_s=1e9, stop=Requested())
    assert info.value.exit_status == 143 and info.value.checkpoint == tmp_path / run.CHECKPOINT
    assert checkpoint.load_checkpoint(tmp_path / run.CHECKPOINT).progress["samples"] == 2
