"""`cohesive shear` end to end: a real process killed with SIGKILL and resumed gives the uninterrupted run."""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from cohesive.cli import main
from dem import checkpoint, run

pytestmark = pytest.mark.usefixtures("one_thread")

ARGS = ["--I", "0.1", "--C", "0", "--K", "1e-3", "--N", "300", "--strain", "3.5", "--sample-strain", "0.02",
        "--allow-dirty"]  # tests run from developer trees


def test_kill_and_resume_from_the_command_line(tmp_path, capsys):
    killed, whole = tmp_path / "killed", tmp_path / "whole"
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    process = subprocess.Popen([sys.executable, "-m", "cohesive.cli", "shear", *ARGS, "--out", str(killed),
                                "--checkpoint-every", "0", "--no-progress"], env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    samples = 0
    while samples < 5 and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
        try:
            samples = checkpoint.load_checkpoint(killed / run.CHECKPOINT).progress["samples"]
        except checkpoint.CheckpointError:
            pass  # not written yet
    process.send_signal(signal.SIGKILL)
    process.wait()
    if process.returncode != -signal.SIGKILL:
        pytest.skip(f"the run ended before it could be killed (status {process.returncode})")
    assert not (killed / "result.json").exists()
    assert (killed / "run.lock").exists()  # left behind by the killed run, held by nobody: taken over
    assert main(["shear", "--resume", str(killed), "--no-progress", "--allow-dirty"]) == 0
    assert "wrote" in capsys.readouterr().out and not (killed / "run.lock").exists()
    assert main(["shear", *ARGS, "--out", str(whole), "--no-progress"]) == 0
    a = pd.read_parquet(killed / "timeseries.parquet")
    b = pd.read_parquet(whole / "timeseries.parquet")
    for column in a.columns:
        assert np.array_equal(a[column], b[column], equal_nan=True), column
    pa, pb = pd.read_parquet(killed / "profile.parquet"), pd.read_parquet(whole / "profile.parquet")
    assert np.array_equal(pa.to_numpy(), pb.to_numpy())


def test_command_line_errors_are_one_line(tmp_path, capsys):
    assert main(["shear", "--I", "0.1", "--C", "0", "--K", "1e-3"]) == 2
    assert "needs ['--out']" in capsys.readouterr().err
    assert main(["shear", "--resume", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "checkpoint" in err and "does not exist" in err and err.count("\n") == 1
    (tmp_path / run.CHECKPOINT).write_bytes(b"garbage")
    assert main(["shear", "--resume", str(tmp_path)]) == 2
    assert "unreadable or corrupted" in capsys.readouterr().err
