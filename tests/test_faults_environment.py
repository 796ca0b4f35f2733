"""Fault suite (issue 21), the environment: a read-only file system, a full disk, a scheduler address that is
not Dask, a checkpoint of absurd geometry, Ctrl-C at any moment and too little memory each end in one line
on stderr and a non-zero status, never a traceback; what was written before is kept."""
import dataclasses
import errno
import os
import socket
import tempfile
import threading

import numpy as np
import pandas as pd
import pytest
from test_faults_campaign import _copy

import cohesive.cli
import cohesive.commands.preflight
import dem.run_folder
import rheology.provenance
from cohesive.cli import UsageError, main
from cohesive.commands.preflight import check_scheduler
from dem.checkpoint import load_checkpoint, save_checkpoint
from dem.state_check import check_state
from rheology.synthetic import synthetic_table

pytestmark = pytest.mark.usefixtures("one_thread")


class _Failing:
    """The os (or tempfile) module with one function failing as a full or read-only disk makes it fail."""

    def __init__(self, module, name, code):
        self.module, self.name, self.code = module, name, code

    def __getattr__(self, attribute):
        if attribute == self.name:
            def fail(*args, **kwargs):
                raise OSError(self.code, os.strerror(self.code))
            return fail
        return getattr(self.module, attribute)


@pytest.fixture()
def full_disk(monkeypatch):
    """Every atomic write fails at its rename with ENOSPC (what a full disk or quota gives)."""
    for module in (rheology.provenance, dem.run_folder):
        monkeypatch.setattr(module, "os", _Failing(os, "replace", errno.ENOSPC))


@pytest.fixture()
def read_only(monkeypatch):
    """Every new file fails with EROFS (a read-only file system)."""
    for module in (rheology.provenance, dem.run_folder, cohesive.commands.preflight):
        monkeypatch.setattr(module, "tempfile", _Failing(tempfile, "mkstemp", errno.EROFS))


@pytest.fixture(scope="module")
def table_file(tmp_path_factory):
    table = synthetic_table("macaulay", dict(b=0.3, I_1=0.03), I=np.geomspace(0.005, 0.3, 6),
                            C=[0.0, 5.0, 20.0, 40.0], K=[1e-3], noise=0.01, seed=1)
    path = tmp_path_factory.mktemp("table") / "t.csv"
    table.to_csv(path, index=False)
    assert main(["fit", str(path), "--law", "macaulay", "--bootstrap", "0", "--save",
                 str(path.with_name("fit.json"))]) == 0
    return path


def _one_line(capsys, argv, status=1):
    assert main(argv) == status
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def test_a_read_only_file_system_is_one_line(table_file, tmp_path, capsys, read_only):
    err = _one_line(capsys, ["fit", str(table_file), "--law", "macaulay", "--bootstrap", "0",
                             "--save", str(tmp_path / "fit.json")])
    assert f"cannot write {tmp_path / 'fit.json'}: Read-only file system; nothing already written" in err
    err = _one_line(capsys, ["dataset", str(table_file), "--out", str(tmp_path / "d")])
    assert f"cohesive dataset: error: cannot write {tmp_path / 'd'}" in err and "Read-only file system" in err


def test_reduce_on_a_read_only_file_system_is_one_line(tmp_path, capsys, read_only):
    from test_faults_inputs import LAMMPS

    log = sorted((LAMMPS / "runs").glob("*/log.plane_shear"))[0]
    err = _one_line(capsys, ["reduce", str(log), "--map", str(LAMMPS / "map.toml"), "--assume-homogeneous",
                             "--save", str(tmp_path / "t.csv")])
    assert f"cannot write {tmp_path / 't.csv'}: Read-only file system" in err


def test_reanalyse_on_a_read_only_file_system_is_one_line(finished_run, tmp_path, capsys, read_only):
    _copy(finished_run, tmp_path / "I0.1_C0_K0.001_N100_seed0")
    spec = tmp_path / "spec.toml"
    spec.write_text("[run]\nN = 100\nstrain = 3\n[[points]]\nI = 0.1\nC = 0\nK = 1e-3\n")
    assert main(["reanalyse", str(spec), "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "cohesive reanalyse: error: cannot write " in err and "Read-only file system" in err
    assert "Traceback" not in err and (tmp_path / "I0.1_C0_K0.001_N100_seed0" / "result.json").exists()


@pytest.mark.parametrize("command", ["compare", "predict", "export"])
def test_a_full_disk_is_one_line(table_file, tmp_path, capsys, full_disk, command):
    out = tmp_path / "out"
    argv = {"compare": ["compare", str(table_file), "--laws", "macaulay", "roy", "--out", str(out)],
            "predict": ["predict", "--params", str(table_file.with_name("fit.json")), "--I", "0.05", "--C", "5",
                        "--K", "1e-3", "--L", "20", "--out", str(out)],
            "export": ["export", str(table_file.with_name("fit.json")), "--out", str(out)]}[command]
    err = _one_line(capsys, argv)
    assert f"cohesive {command}: error: cannot write {out}" in err and "No space left on device" in err


def test_a_full_disk_during_a_run_keeps_its_checkpoint(finished_run, tmp_path, capsys, full_disk):
    run = _copy(finished_run, tmp_path / "run")
    before = (run / "checkpoint.npz").read_bytes()
    err = _one_line(capsys, ["shear", "--resume", str(run), "--strain", "3.2", "--allow-dirty", "--no-progress"])
    assert "No space left on device; nothing of the run is lost; resume with: cohesive shear --resume" in err
    assert (run / "checkpoint.npz").read_bytes() == before


def _server(reply: bytes):
    """A TCP server on 127.0.0.1 that accepts, sends `reply` (maybe nothing) and keeps the connection open."""
    server = socket.create_server(("127.0.0.1", 0))
    held = []

    def serve():
        while True:
            try:
                connection, _ = server.accept()
            except OSError:
                return
            held.append(connection)
            if reply:
                connection.sendall(reply)

    threading.Thread(target=serve, daemon=True).start()
    return server


@pytest.mark.parametrize("reply, heard", [(b"", "no answer"),
                                          (b"HTTP/1.1 400 Bad Request\r\n\r\n", "an answer that is not Dask's")])
def test_a_scheduler_address_that_is_not_dask_fails_within_the_timeout(reply, heard):
    server = _server(reply)
    try:
        address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
        with pytest.raises(UsageError, match=heard) as info:
            check_scheduler(address, timeout=0.5)
        assert "within 0.5 s; this is not a Dask scheduler" in str(info.value)
    finally:
        server.close()


def test_a_checkpoint_of_absurd_geometry_is_refused_by_the_state_gate(finished_run, tmp_path, capsys):
    run = _copy(finished_run, tmp_path / "run")
    saved = load_checkpoint(run / "checkpoint.npz")
    for field in ("width", "height"):
        with pytest.raises(ValueError, match="solid fraction"):
            check_state(dataclasses.replace(saved.state, **{field: 1e9}))
    save_checkpoint(run / "checkpoint.npz", dataclasses.replace(saved.state, width=1e9), params=saved.params,
                    accumulators=saved.accumulators, progress=saved.progress)
    err = _one_line(capsys, ["shear", "--resume", str(run), "--allow-dirty", "--no-progress"], status=2)
    assert "width = 1e+09" in err and "solid fraction" in err


def test_ctrl_c_at_any_moment_and_too_little_memory_are_one_line(monkeypatch, capsys):
    def interrupted():
        raise KeyboardInterrupt  # during the imports of the sub-commands, before any of them runs

    monkeypatch.setattr(cohesive.cli, "build_parser", interrupted)
    assert main(["fit", "t.csv"]) == 130
    assert capsys.readouterr().err == "cohesive: interrupted\n"
    monkeypatch.undo()

    def too_big(args):
        raise MemoryError

    import types

    parser = types.SimpleNamespace(parse_args=lambda argv: types.SimpleNamespace(command="laws", verbose=0,
                                                                                 func=too_big))
    monkeypatch.setattr(cohesive.cli, "build_parser", lambda: parser)
    assert main(["laws"]) == 1
    assert capsys.readouterr().err == ("cohesive laws: error: out of memory; the input asks for more than this "
                                       "machine has\n")


def test_the_adhesion_figure_takes_any_number_of_inertial_numbers():
    import matplotlib

    matplotlib.use("Agg")
    from cohesive.reports.energy_collapse import NUMBERS, plot_collapse

    rows = pd.DataFrame([{"contact": "hookean", "adhesion": "constant", "series": f"K={K:g}", "I": I, "C": C,
                          "homogeneous": True, "g": 1 + 0.1 * C, "g_err": 0.01,
                          **{n: C * K**0.5 / I for n in NUMBERS}}
                         for I in (0.01, 0.02, 0.04, 0.1, 0.2) for K in (1e-4, 1e-3) for C in (1.0, 5.0)])
    figure = plot_collapse(rows, "hookean", "constant")
    colours = {line.get_color() for axis in figure.axes for line in axis.get_lines()}
    assert len(colours) == 5  # one colour per I
