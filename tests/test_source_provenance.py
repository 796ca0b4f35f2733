"""Provenance you can rebuild from: the git state of the code (rheology.provenance.source_tree), the refusal
to run from a dirty tree at the command line (--allow-dirty), the sessions of a run with their diffs
(dem.session), and PROVENANCE.md with every commit and the totals (scripts/dataset_provenance.py)."""
import importlib.util
import json
import subprocess
from pathlib import Path

import pytest

from cohesive.cli import main
from dem import checkpoint, run, session
from rheology import provenance as prov

pytestmark = pytest.mark.usefixtures("one_thread")

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture()
def repo(tmp_path):
    def git(*args):
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path, check=True,
                       capture_output=True)
    try:
        git("init", "-q")
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("git not usable here")
    (tmp_path / ".gitignore").write_text(".venv/\nout/\n")
    (tmp_path / "code.py").write_text("x = 1\n")
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "result.json").write_text("{}\n")
    git("add", ".")
    git("commit", "-qm", "start")
    return tmp_path


def test_a_clean_tree_ignores_ignored_files(repo):
    (repo / ".venv").mkdir()
    (repo / ".venv" / "lib.py").write_text("")
    (repo / "out").mkdir()
    (repo / "out" / "report.md").write_text("")
    tree = prov.source_tree(repo)
    assert len(tree.commit) == 40 and tree.dirty is False and tree.diff == ""


def test_a_dirty_tree_gives_its_diff_and_its_untracked_files(repo):
    (repo / "code.py").write_text("x = 2\n")
    (repo / "notes.txt").write_text("new\n")
    tree = prov.source_tree(repo)
    assert tree.dirty and "-x = 1\n+x = 2" in tree.diff and tree.untracked == ("notes.txt",)
    assert tree.summary() == "code.py, notes.txt"
    text = tree.diff_text("session 1")
    assert text.startswith("# session 1\n") and "untracked files, not in this diff: notes.txt" in text
    applied = subprocess.run(["git", "apply", "--check", "-R", "-"], cwd=repo, input=text, text=True,
                             capture_output=True)
    assert applied.returncode == 0, applied.stderr  # the file is a patch git reads


def test_a_runs_own_output_folder_does_not_make_the_tree_dirty(repo):
    (repo / "data" / "result.json").write_text('{"new": 1}\n')  # a campaign writing into data/
    (repo / "data" / "run").mkdir()
    (repo / "data" / "run" / "checkpoint.npz").write_text("")
    assert prov.source_tree(repo).dirty
    tree = prov.source_tree(repo, exclude=[repo / "data"])
    assert tree.dirty is False and tree.diff == ""
    assert prov.source_tree(repo, exclude=[repo.parent / "elsewhere"]).dirty  # outside the tree: no effect


DIRTY = prov.SourceTree("c0ffee" * 6 + "c0ff", True, (" M dem/run.py",), "diff --git a/x b/x\n", ("new.py",))


@pytest.fixture()
def dirty_tree(monkeypatch):
    from cohesive.commands import preflight

    for module in (preflight, session):  # where the command line and the run ask
        monkeypatch.setattr(module, "source_tree", lambda *a, **k: DIRTY)


def test_the_command_line_refuses_a_dirty_tree_unless_told(dirty_tree, tmp_path, capsys):
    argv = ["shear", "--I", "0.1", "--C", "0", "--K", "1e-3", "--N", "300", "--out", str(tmp_path / "x")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "the source tree has uncommitted changes (dem/run.py)" in err and "--allow-dirty" in err
    assert err.count("\n") == 1 and not (tmp_path / "x").exists()
    spec = tmp_path / "spec.toml"
    spec.write_text("[[grid]]\nI = [0.1]\nC = [0]\nK = [1e-3]\n")
    sweep = ["sweep", str(spec), "--out", str(tmp_path / "c"), "--scheduler", "tcp://127.0.0.1:1"]
    assert main(sweep) == 2 and "uncommitted changes" in capsys.readouterr().err
    for allowed in (sweep + ["--allow-dirty"], None):
        if allowed is None:  # the spec may allow it instead
            spec.write_text("allow_dirty = true\n" + spec.read_text())
            allowed = sweep
        assert main(allowed) == 2  # past the tree check: the scheduler is what stops it now
        assert "cannot connect" in capsys.readouterr().err


def test_each_session_records_its_commit_and_stores_the_diff(dirty_tree, tmp_path):
    inputs = run.RunInputs(I=0.1, C=0.5, K=1e-3, N=120, strain=0.2, seed=3, sample_strain=0.02)
    run.ShearRun.start(inputs, out=tmp_path).run(max_samples=3)
    resumed = run.ShearRun.resume(tmp_path)
    resumed.run(max_samples=2)
    sessions = checkpoint.load_checkpoint(tmp_path / run.CHECKPOINT).progress["sessions"]
    assert [s["session"] for s in sessions] == [1, 2]
    for s, steps in zip(sessions, (3 * resumed.steps_per_sample, 2 * resumed.steps_per_sample)):
        assert s["commit"] == DIRTY.commit and s["dirty"] is True and s["diff"] == f"session-{s['session']}.diff"
        assert s["steps"] == steps and s["wall_time_s"] > 0 and s["threads"] == 1 and s["started"]
        assert "diff --git a/x b/x" in (tmp_path / s["diff"]).read_text()


def test_a_result_carries_its_sessions_and_the_git_state_they_ran_on(dirty_tree, tmp_path):
    result = run.run_shear(run.RunInputs(I=0.1, C=0.0, K=1e-3, N=150, strain=3.5), out=tmp_path, checkpoint_every_s=1e9)
    record = json.loads((tmp_path / "result.json").read_text())
    assert record["run"]["sessions"][0]["diff"] == "session-1.diff" and (tmp_path / "session-1.diff").exists()
    assert record["provenance"]["git_commit"] == DIRTY.commit and record["provenance"]["git_dirty"] is True
    assert result.provenance["git_diff"] == "session-1.diff"


def _script():
    spec = importlib.util.spec_from_file_location("dataset_provenance", ROOT / "scripts" / "dataset_provenance.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_provenance_md_lists_every_commit_and_the_totals(tmp_path):
    (tmp_path / "campaign.toml").write_text("[run]\nN = 2000\n[[grid]]\nI = [0.1, 0.2, 0.3]\nC = [0]\nK = [1e-3]\n")
    folders = [f"I{I}_C0_K0.001_N2000_seed0" for I in (0.1, 0.2, 0.3)]
    two_sessions = [{"session": 1, "commit": "a" * 40, "dirty": False, "diff": None, "threads": 2,
                     "wall_time_s": 1800.0, "steps": 1000},
                    {"session": 2, "commit": "b" * 40, "dirty": True, "diff": "session-2.diff", "threads": 1,
                     "wall_time_s": 3600.0, "steps": 500}]
    legacy = 3  # a result written before sessions were recorded: their count only
    for folder, sessions, steps in ((folders[0], two_sessions, 1500), (folders[1], legacy, 100)):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "result.json").write_text(json.dumps({
            "status": "steady", "inputs": {"N": 2000, "seed": 0}, "steady_window": {"steady": True},
            "run": {"steps": steps, "wall_time_s": 5400.0 if sessions is two_sessions else 360.0,
                    "sessions": sessions},
            "provenance": {"version": "0.1.0", "git_commit": "c" * 40, "git_dirty": False, "threads": 4}}))
    (tmp_path / folders[2]).mkdir()
    (tmp_path / folders[2] / "result.json").write_text(json.dumps({"status": "aborted", "reason": "blew up",
                                                                   "inputs": {}}))
    _script().main([str(tmp_path)])
    text = (tmp_path / "PROVENANCE.md").read_text()
    assert "aaaaaaaaaa (session 1), bbbbbbbbbb (session 2; dirty: session-2.diff)" in text
    assert "cccccccccc (sessions 1-3, the last one's commit)" in text
    # core-hours: 0.5 h x 2 + 1 h x 1 = 2, and 0.1 h x 4 = 0.4; particle-steps 2000 x (1500 + 100)
    assert "2 of 3 runs finished; total wall time 1.60 h, 2.40 core-hours" in text
    assert "3.2e+06 particle-steps (N x steps)" in text
    assert f"Aborted: {folders[2]} (blew up)." in text
