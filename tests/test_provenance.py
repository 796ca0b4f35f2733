"""Atomic result files and the provenance record (rheology.provenance)."""
import json
import os

import numpy as np
import pandas as pd
import pytest

import rheology
from rheology import provenance as prov


def test_json_round_trip_converts_numpy_types(tmp_path):
    path = tmp_path / "r.json"
    prov.atomic_write_json(path, {"a": np.float64(0.1), "b": np.arange(3), "c": (np.int32(4), True)})
    assert json.loads(path.read_text()) == {"a": 0.1, "b": [0, 1, 2], "c": [4, True]}


def test_json_refuses_nan_and_names_where(tmp_path):
    with pytest.raises(ValueError, match=r"\['mu'\].*not finite"):
        prov.atomic_write_json(tmp_path / "r.json", {"averages": {"mu": float("nan")}})
    assert not (tmp_path / "r.json").exists()


def test_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "r.json"
    prov.atomic_write_json(path, {"old": 1})

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(prov.os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        prov.atomic_write_json(path, {"new": 2})
    assert json.loads(path.read_text()) == {"old": 1}
    assert os.listdir(tmp_path) == ["r.json"]


def test_missing_folder_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        prov.atomic_write_text(tmp_path / "nowhere" / "x.txt", "x")


@pytest.mark.parametrize("writer, reader, name", [
    (prov.atomic_write_parquet, pd.read_parquet, "t.parquet"),
    (prov.atomic_write_csv, pd.read_csv, "t.csv"),
])
def test_tables_round_trip_bit_for_bit(tmp_path, writer, reader, name):
    rng = np.random.default_rng(1)
    frame = pd.DataFrame({"x": rng.random(50), "n": np.arange(50), "tiny": rng.random(50) * 1e-300})
    writer(tmp_path / name, frame)
    back = reader(tmp_path / name)
    for column in frame:
        assert np.array_equal(back[column].to_numpy(), frame[column].to_numpy())


def test_provenance_record(tmp_path):
    import numba

    record = prov.provenance(seed=3, threads=2, wall_time_s=1.5)
    assert record["version"] == rheology.__version__
    assert record["seed"] == 3 and record["threads"] == 2 and record["wall_time_s"] == 1.5
    assert record["numba"] == numba.__version__ and record["numpy"] == np.__version__
    json.dumps(record)  # plain JSON


def test_git_commit_outside_a_repository_is_none(tmp_path):
    assert prov.git_commit(tmp_path) == (None, None)


def test_git_commit_inside_a_repository(tmp_path):
    import subprocess
    try:
        subprocess.run(["git", "init", "-q"], cwd=tmp_path, check=True)
        (tmp_path / "f").write_text("x")
        subprocess.run(["git", "add", "f"], cwd=tmp_path, check=True)
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "x"],
                       cwd=tmp_path, check=True)
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("git not usable here")
    commit, dirty = prov.git_commit(tmp_path)
    assert len(commit) == 40 and dirty is False
    (tmp_path / "f").write_text("y")
    assert prov.git_commit(tmp_path) == (commit, True)


def test_atomic_write_figure_leaves_a_whole_png_and_no_temporary(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rheology.provenance import atomic_write_figure

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    path = atomic_write_figure(tmp_path / "f.png", fig, tight=True)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["f.png"]
    assert not plt.fignum_exists(fig.number)  # closed


def test_atomic_writes_honour_the_umask(tmp_path):
    """mkstemp creates 0600 files whatever the umask; a result must be as readable as any new file."""
    import os

    from dem.run_folder import write_output_set

    old = os.umask(0o022)
    try:
        text = prov.atomic_write_text(tmp_path / "a.txt", "x")
        write_output_set(tmp_path, {"result.json": "{}", "b.csv": "y\n"})
        os.umask(0o027)
        group_only = prov.atomic_write_text(tmp_path / "c.txt", "x")
    finally:
        os.umask(old)
    assert (text.stat().st_mode & 0o777) == 0o644
    assert ((tmp_path / "b.csv").stat().st_mode & 0o777) == 0o644
    assert ((tmp_path / "result.json").stat().st_mode & 0o777) == 0o644
    assert (group_only.stat().st_mode & 0o777) == 0o640


def test_provenance_lists_every_package_that_shapes_a_result():
    from importlib.metadata import version

    record = prov.provenance()
    for name in ("numpy", "numba", "scipy", "lmfit", "scikit-fem", "pandas", "pyarrow", "matplotlib"):
        assert record[name] == version(name), name
