"""Fault suite (issue 21), campaign bookkeeping: a table always says what produced it, a row's labels come
from its folder's own result.json, a resume never shortens a run, a rerun never replaces a longer result
unasked, every file of a run is a run file, and temporary files of a killed write are removed."""
import json
import shutil

import pandas as pd
import pytest
from test_campaign_sweep import _fake_dem

from cohesive.campaign.spec import parse_campaign, spec_hash
from cohesive.campaign.sweep import gather_table, sweep
from cohesive.cli import main
from dem.run_folder import OUTPUTS, RunFolderError, check_new_run_folder, claimed
from rheology.table import load_table

pytestmark = pytest.mark.usefixtures("one_thread")

RUN = ["--C", "0", "--K", "1e-3", "--N", "100", "--sample-strain", "0.02", "--allow-dirty", "--no-progress"]
SPEC = "[run]\nN = 100\nstrain = 3\n[[points]]\nI = 0.1\nC = 0\nK = 1e-3\n[[points]]\nI = 0.2\nC = 0\nK = 1e-3\n"


def _copy(run, where):
    shutil.copytree(run, where)
    return where


def test_a_swapped_folder_is_never_gathered_under_the_name_it_sits_in(finished_run, tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    campaign = parse_campaign(SPEC)
    first, second = (tmp_path / p.folder for p in campaign.points)
    _copy(finished_run, first)
    _copy(finished_run, second)  # the I = 0.1 run sits in the folder of the I = 0.2 point
    assert main(["reanalyse", str(spec), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert f"{second.name}: skipped: " in out and "I = 0.1 there, the spec asks 0.2" in out
    table = pd.read_parquet(tmp_path / "table.parquet")
    assert list(table["run"]) == [first.name] and table["I_imposed"].tolist() == [0.1]


def test_a_table_of_another_spec_is_set_aside_and_a_changed_folder_makes_it_stale(tmp_path, capsys):
    campaign = parse_campaign("[run]\nN=300\ne=0.5\n[[grid]]\nI=[0.1]\nC=[0, 1]\nK=[1e-3]")
    sweep(campaign, tmp_path, runner=_fake_dem(), n_workers=1, progress=False)
    assert len(load_table(tmp_path / "table.parquet")) == 2 == len(gather_table(campaign, tmp_path))
    mark = pd.read_parquet(tmp_path / "table.parquet").attrs["gathered_from"]  # what produced the table
    assert mark["spec_sha256"] == spec_hash(campaign) and list(mark["results"]) == [p.folder for p in campaign.points]
    # a run's result changes after the table was gathered: the table no longer says what produced it
    result = tmp_path / campaign.points[0].folder / "result.json"
    result.write_text(result.read_text().replace('"status": "steady"', '"status": "not steady"'))
    with pytest.raises(ValueError, match=f"stale: the result.json of {campaign.points[0].folder} changed"):
        load_table(tmp_path / "table.parquet")
    # the spec now asks e = 0.9: no point is done, and the e = 0.5 table must not stay beside it unmarked
    (tmp_path / ".table.parquet.k3j2.tmp").write_bytes(b"half a table")  # a write killed midway
    spec = tmp_path / "e09.toml"
    spec.write_text("[run]\nN=300\ne=0.9\n[[grid]]\nI=[0.1]\nC=[0, 1]\nK=[1e-3]\n")
    other = parse_campaign(spec.read_text())
    assert spec_hash(other) != spec_hash(campaign)

    def refused(point, folder):  # what the DEM says of a folder holding a run of other inputs
        raise ValueError(f"{folder} holds the result of another run (e = 0.5 there, 0.9 here)")

    report = sweep(other, tmp_path, runner=refused, n_workers=1, progress=False)
    assert len(report.failed) == 2
    assert report.stale_table == tmp_path / "table.stale.parquet" and report.table is None
    assert not (tmp_path / "table.parquet").exists() and (tmp_path / "table.stale.parquet").exists()
    assert not (tmp_path / ".table.parquet.k3j2.tmp").exists()


def test_a_resume_to_a_smaller_strain_is_refused_and_changes_nothing(finished_run, tmp_path, capsys):
    run = _copy(finished_run, tmp_path / "run")
    before = (run / "result.json").read_text()
    assert main(["shear", "--resume", str(run), "--strain", "2", "--allow-dirty", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "a resume to strain 2 would extend nothing" in err and err.count("\n") == 1
    assert (run / "result.json").read_text() == before


def test_a_rerun_never_replaces_a_longer_result_without_force(finished_run, tmp_path, capsys):
    run = _copy(finished_run, tmp_path / "run")
    for name in ("checkpoint.npz", "banding.parquet", "bins.npz"):
        (run / name).unlink()
    before = (run / "result.json").read_text()
    assert main(["shear", "--I", "0.1", *RUN, "--strain", "2", "--out", str(run)]) == 2
    err = capsys.readouterr().err
    assert "holds a result run to strain 3; a new run to strain 2 would replace it" in err and "--force" in err
    assert (run / "result.json").read_text() == before
    identity = json.loads(before)["inputs"]
    check_new_run_folder(run, {k: identity[k] for k in ("I", "C", "K", "N")}, strain=2, force=True)


def test_every_file_of_a_finished_run_is_a_run_file(finished_run, tmp_path):
    run = _copy(finished_run, tmp_path / "run")
    (run / "checkpoint.npz").unlink()  # a rerun of the same inputs may start over the rest
    from dem.run_folder import _is_run_file

    assert all(_is_run_file(p.name) for p in run.iterdir()) and {"banding.parquet", "bins.npz"} <= set(OUTPUTS)
    record = json.loads((run / "result.json").read_text())["inputs"]
    check_new_run_folder(run, {k: record[k] for k in ("I", "C", "K", "N")}, strain=3)
    (run / "notes.txt").write_text("mine")
    with pytest.raises(RunFolderError, match="holds no run"):
        check_new_run_folder(run, {}, strain=3)


def test_temporary_files_of_a_killed_write_are_removed_on_the_next_start(finished_run, tmp_path):
    run = _copy(finished_run, tmp_path / "run")
    for name in (".result.json.a1b2.tmp", ".checkpoint.npz.c3d4.tmp"):
        (run / name).write_bytes(b"partial")
    with claimed(run, create=False):
        left = sorted(p.name for p in run.iterdir() if p.name.endswith(".tmp"))
    assert left == []
    assert (run / "checkpoint.npz").exists() and (run / "result.json").exists()
