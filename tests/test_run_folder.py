"""Run folders (dem.run_folder): one run at a time, nothing else reused, result files replaced as one set."""
import errno
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cohesive.cli import main
from dem import run, run_folder

pytestmark = pytest.mark.usefixtures("one_thread")

ROOT = Path(__file__).resolve().parents[1]
RUN = ["shear", "--I", "0.002", "--C", "2", "--K", "1e-3", "--N", "300", "--strain", "2", "--threads", "1",
       "--checkpoint-every", "1e9", "--allow-dirty", "--no-progress"]


def cohesive(*argv, **kwargs):
    """`cohesive ...` in a process of its own, running this tree's code."""
    env = dict(os.environ, NUMBA_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    return subprocess.Popen([sys.executable, "-m", "cohesive.cli", *argv], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


def wait_for(path, process, seconds=120):
    deadline = time.monotonic() + seconds
    while not path.exists() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert path.exists(), process.communicate()


def test_a_second_run_into_a_folder_in_use_is_refused(tmp_path, capsys):
    out = tmp_path / "dup"
    first = cohesive(*RUN, "--out", str(out))
    try:
        wait_for(out / run_folder.LOCK, first)
        holder = json.loads((out / run_folder.LOCK).read_text())
        assert holder["pid"] == first.pid and holder["host"] and holder["started"]
        # once both exited 0, printed "wrote dup/result.json", and one set of results remained
        assert main(RUN + ["--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"{out} is in use by another run (pid {first.pid} on host" in err and err.count("\n") == 1
        assert main(["shear", "--resume", str(out), "--allow-dirty"]) == 2  # resuming it as well
        assert "in use by another run" in capsys.readouterr().err
    finally:
        first.terminate()
        first.communicate(timeout=120)
    assert first.returncode == 143  # SIGTERM: checkpointed and stopped, the lock released
    assert not (out / run_folder.LOCK).exists() and (out / run.CHECKPOINT).exists()


def test_lock_is_exclusive_and_released(tmp_path):
    with run_folder.FolderLock(tmp_path):
        probe = subprocess.run([sys.executable, "-c", "import sys; from dem.run_folder import FolderLock\n"
                                "try:\n FolderLock(sys.argv[1]).acquire()\nexcept ValueError as e: print(e)",
                                str(tmp_path)], cwd=ROOT, capture_output=True, text=True,
                               env=dict(os.environ, PYTHONPATH=str(ROOT)))
        assert f"is in use by another run (pid {os.getpid()}" in probe.stdout, probe.stderr
    assert not (tmp_path / run_folder.LOCK).exists()
    with run_folder.FolderLock(tmp_path):  # free again
        pass


def test_a_stale_lock_is_taken_over_and_reported(tmp_path, caplog):
    # what a SIGKILLed run leaves: the lock file, held by nobody
    (tmp_path / run_folder.LOCK).write_text(json.dumps({"host": "elsewhere", "pid": 1, "started": "yesterday"}))
    with caplog.at_level("WARNING", logger="dem.run_folder"):
        with run_folder.FolderLock(tmp_path) as lock:
            assert json.loads((tmp_path / run_folder.LOCK).read_text()) == lock.record
    assert "took over the stale lock of pid 1 on host elsewhere, started yesterday" in caplog.text


def test_without_file_locks_a_lock_of_another_host_says_how_to_clear_it(tmp_path, monkeypatch):
    import fcntl

    def no_locks(fd, operation):
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(fcntl, "flock", no_locks)
    (tmp_path / run_folder.LOCK).write_text(json.dumps({"host": "node7", "pid": 4242, "started": "t"}))
    with pytest.raises(run_folder.RunFolderError, match=rf"cannot tell whether that run is alive; if it has "
                                                        rf"ended, clear the lock with: rm {tmp_path}/run.lock"):
        run_folder.FolderLock(tmp_path).acquire()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    import socket
    (tmp_path / run_folder.LOCK).write_text(json.dumps({"host": socket.gethostname(), "pid": int(dead.stdout),
                                                        "started": "t"}))
    with run_folder.FolderLock(tmp_path):  # same host, process gone: stale, taken over
        pass


def test_output_set_is_replaced_whole_or_not_at_all(tmp_path, monkeypatch):
    run_folder.write_output_set(tmp_path, {"a.parquet": b"old a", "result.json": "old"})
    replaced = []
    real_replace = os.replace

    def failing_replace(src, dst):
        if Path(dst).name == "result.json":
            raise OSError(errno.EIO, "I/O error")
        replaced.append(Path(dst).name)
        real_replace(src, dst)

    monkeypatch.setattr(run_folder.os, "replace", failing_replace)
    with pytest.raises(OSError, match="I/O error"):
        run_folder.write_output_set(tmp_path, {"result.json": "new", "a.parquet": b"new a"})
    assert replaced == ["a.parquet"]  # result.json comes last ...
    assert not (tmp_path / "result.json").exists()  # ... and the old one was retired first: no mix
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.parquet"]  # no temporary left
    monkeypatch.setattr(run_folder.os, "replace", real_replace)
    (tmp_path / "result.json").mkdir()
    with pytest.raises(run_folder.RunFolderError, match="result.json: it is a folder"):
        run_folder.write_output_set(tmp_path, {"a.parquet": b"newer", "result.json": "x"})
    assert (tmp_path / "a.parquet").read_bytes() == b"new a"  # refused before anything was written


def test_a_resume_whose_result_cannot_be_replaced_is_refused_before_any_work(tmp_path):
    inputs = run.RunInputs(I=0.1, C=0.5, K=1e-3, N=120, strain=0.1, seed=3, sample_strain=0.02)
    run.ShearRun.start(inputs, out=tmp_path).run()
    before = (tmp_path / run.CHECKPOINT).read_bytes()
    (tmp_path / "result.json").mkdir()  # once: new parquet files beside a stale result.json
    with pytest.raises(run_folder.RunFolderError, match="cannot replace .*result.json: it is a folder"):
        run.resume_shear(tmp_path, strain=0.2)
    assert (tmp_path / run.CHECKPOINT).read_bytes() == before
    assert not (tmp_path / "timeseries.parquet").exists()


def test_an_output_folder_under_a_file_is_refused_before_any_work(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(run_folder.RunFolderError, match="file is a file, not a folder"):
        run.run_shear(run.RunInputs(I=0.1, C=0.0, K=1e-3, N=120, strain=0.1), out=tmp_path / "file" / "run")


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="root writes into read-only folders; the folder-under-a-file test covers root")
def test_a_read_only_folder_is_refused_before_any_work(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        with pytest.raises(run_folder.RunFolderError, match="cannot write into"):
            run.run_shear(run.RunInputs(I=0.1, C=0.0, K=1e-3, N=120, strain=0.1), out=folder)
    finally:
        folder.chmod(0o755)


@pytest.mark.parametrize("content, match", [
    ({"notes.txt": "x"}, r"is not empty and holds no run \(notes.txt\)"),
    ({"timeseries.parquet": "x"}, r"holds files of a run of unknown inputs \(timeseries.parquet\)"),
    ({"result.json": "{not json"}, r"result.json cannot be read"),
    ({"result.json": json.dumps({"status": "steady", "inputs": {"I": 0.3}})}, r"holds the result of another run"),
])
def test_a_folder_holding_anything_but_a_run_of_the_same_inputs_is_refused(tmp_path, content, match):
    for name, text in content.items():
        (tmp_path / name).write_text(text)
    inputs = run.RunInputs(I=0.1, C=0.0, K=1e-3, N=120, strain=0.1)
    with pytest.raises(run_folder.RunFolderError, match=match):
        run_folder.check_new_run_folder(tmp_path, inputs.identity())


def test_a_run_of_the_same_inputs_may_start_again_in_its_folder(tmp_path):
    inputs = run.RunInputs(I=0.1, C=0.0, K=1e-3, N=120, strain=0.1)
    record = {"status": "aborted", "reason": "blew up", "inputs": {**inputs.identity(), "strain": 0.1}}
    (tmp_path / "result.json").write_text(json.dumps(record))
    (tmp_path / "timeseries.parquet").write_text("x")
    before = {path.name: path.read_bytes() for path in tmp_path.iterdir()}
    run_folder.check_new_run_folder(tmp_path, inputs.identity())  # no error, and the folder as it was
    assert {path.name: path.read_bytes() for path in tmp_path.iterdir()} == before
