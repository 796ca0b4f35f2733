"""Fault suite (issue 21), one gate for input files and options: each bad file or option gives one line on
stderr naming the file, the column or option, the value and what is allowed, before any work; never a
plausible result."""
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cohesive.cli import main
from rheology.synthetic import synthetic_table

ROOT = Path(__file__).resolve().parents[1]
LAMMPS = ROOT / "examples" / "lammps"
REDUCE = Path(__file__).parent / "data" / "reduce"


@pytest.fixture(scope="module")
def table():
    return synthetic_table("macaulay", dict(b=0.3, I_1=0.03), I=np.geomspace(0.005, 0.3, 6),
                           C=[0.0, 5.0, 20.0, 40.0], K=[1e-3], noise=0.01, seed=1)


@pytest.fixture(scope="module")
def fit_file(table, tmp_path_factory):
    folder = tmp_path_factory.mktemp("fit")
    table.to_csv(folder / "t.csv", index=False)
    assert main(["fit", str(folder / "t.csv"), "--law", "macaulay", "--bootstrap", "0",
                 "--out", str(folder / "fit.json")]) == 0
    return folder / "fit.json"


def _error(capsys, argv, status=2):
    """One line on stderr and exit status `status`: 1 for a file whose content cannot be used
    (rheology.domain.DataError), 2 for a bad option (cohesive.cli.EXIT_STATUS)."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own one-line errors
        code = exc.code
    assert code == status
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def _edited_fit(fit_file, tmp_path, edit):
    record = json.loads(fit_file.read_text())
    edit(record["params"])
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(record))
    return path


def test_a_fit_file_without_a_parameter_is_refused_not_filled_with_the_default(fit_file, tmp_path, capsys):
    path = _edited_fit(fit_file, tmp_path, lambda params: params.pop("I_1"))
    for argv in (["export", str(path), "--out", str(tmp_path / "x")],
                 ["predict", "--params", str(path), "--I", "0.1", "--C", "5", "--K", "1e-3"]):
        err = _error(capsys, argv, status=1)  # the file's content: bad data
        assert "has no value of I_1" in err and str(path) in err
    assert not (tmp_path / "x").exists()


def test_a_fit_file_with_a_parameter_out_of_bounds_is_refused(fit_file, tmp_path, capsys):
    path = _edited_fit(fit_file, tmp_path, lambda params: params.update(I_0=-1.0))
    err = _error(capsys, ["export", str(path), "--out", str(tmp_path / "x")], status=1)
    assert "I_0 = -1 is out of range; allowed: I_0 in [0.0001, 10]" in err


@pytest.mark.parametrize("argv, message", [
    (["verify", "t.csv", "--length", "-1"], "argument --length: -1 is out of range; allowed: a finite number > 0"),
    (["verify", "t.csv", "--bootstrap", "0"], "argument --bootstrap: 0 is out of range; allowed: >= 1"),
    (["fit", "t.csv", "--law", "macaulay", "--bootstrap", "-5"], "argument --bootstrap: -5 is out of range"),
    (["fit", "t.csv", "--law", "macaulay", "--seed", "-1"], "argument --seed: -1 is out of range; allowed: 0 to"),
    (["compare", "t.csv", "--folds", "1"], "argument --folds: 1 is out of range; allowed: >= 2"),
])
def test_numeric_options_are_checked_before_any_work(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    assert message in _error(capsys, argv)  # t.csv does not even exist: nothing was read or run
    assert not (tmp_path / "out").exists()


def test_verify_help_says_what_bootstrap_allows(capsys):
    with pytest.raises(SystemExit):
        main(["verify", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "at least 1" in help_text and "0: none" not in help_text


def test_a_datetime_or_text_column_is_refused_not_converted(table, tmp_path, capsys):
    dated = table.assign(I=pd.Timestamp("2026-01-01") + pd.to_timedelta(table["I"] * 1e3, unit="s"))
    dated.to_parquet(tmp_path / "dated.parquet")
    err = _error(capsys, ["fit", str(tmp_path / "dated.parquet"), "--law", "macaulay", "--bootstrap", "0"], status=1)
    assert "dated.parquet: column 'I' holds datetime64" in err and "allowed: numbers" in err
    table.assign(mu=table["mu"].map(repr)).to_parquet(tmp_path / "text.parquet")
    err = _error(capsys, ["fit", str(tmp_path / "text.parquet"), "--law", "macaulay", "--bootstrap", "0"], status=1)
    assert "column 'mu' row 0:" in err and "not a number" in err


def test_a_flag_holding_text_is_refused_not_read_as_false(table, tmp_path, capsys):
    flagged = table.assign(steady=["yes"] * len(table), homogeneous=True)
    flagged.to_csv(tmp_path / "flags.csv", index=False)
    err = _error(capsys, ["fit", str(tmp_path / "flags.csv"), "--law", "macaulay", "--bootstrap", "0"], status=1)
    assert "column 'steady' row 0: 'yes' is not a flag; allowed: True or False" in err


def test_a_table_with_every_row_twice_is_refused(table, tmp_path, capsys):
    pd.concat([table, table]).to_csv(tmp_path / "twice.csv", index=False)
    err = _error(capsys, ["fit", str(tmp_path / "twice.csv"), "--law", "macaulay", "--bootstrap", "0"], status=1)
    assert f"twice.csv: rows 0 and {len(table)} are the same" in err
    table.assign(run="a").to_csv(tmp_path / "runs.csv", index=False)
    err = _error(capsys, ["fit", str(tmp_path / "runs.csv"), "--law", "macaulay", "--bootstrap", "0"], status=1)
    assert "column 'run' row 1: run 'a' has more than one row" in err


def test_one_log_given_twice_to_reduce_is_refused(tmp_path, capsys):
    log = sorted((LAMMPS / "runs").glob("*/log.plane_shear"))[0]
    shutil.copy(log, tmp_path / "copy.log")
    err = _error(capsys, ["reduce", str(log), str(tmp_path / "copy.log"), "--map", str(LAMMPS / "map.toml"),
                          "--assume-homogeneous", "--save", str(tmp_path / "t.csv")], status=1)
    assert "copy.log: the same time series as" in err and not (tmp_path / "t.csv").exists()


def test_an_empty_csv_is_named(tmp_path, capsys):
    (tmp_path / "empty.csv").write_text("")
    err = _error(capsys, ["fit", str(tmp_path / "empty.csv"), "--law", "macaulay"], status=1)
    assert f"{tmp_path / 'empty.csv'}: the file is empty" in err


def test_a_where_that_is_no_condition_gives_a_short_line(tmp_path, capsys):
    text = (REDUCE / "dimensional_2d.toml").read_text()
    (tmp_path / "map.toml").write_text('where = "t_ms"\n' + text)
    err = _error(capsys, ["reduce", str(REDUCE / "dimensional_2d.csv"), "--map", str(tmp_path / "map.toml"),
                          "--save", str(tmp_path / "t.csv")], status=1)
    assert "where = 't_ms' is not a condition" in err and len(err) < 400
    (tmp_path / "map.toml").write_text('where = "t_ms +"\n' + text)
    err = _error(capsys, ["reduce", str(REDUCE / "dimensional_2d.csv"), "--map", str(tmp_path / "map.toml"),
                          "--save", str(tmp_path / "t.csv")], status=1)
    assert "cannot be applied (SyntaxError" in err and len(err) < 500


def test_a_toml_that_is_not_utf8_is_named(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_bytes("# Kohäsion\n[run]\nN = 300\n".encode("latin-1"))
    err = _error(capsys, ["sweep", str(spec), "--out", str(tmp_path / "c"), "--dry-run"])
    assert f"{spec}: not UTF-8 text" in err
    (tmp_path / "map.toml").write_bytes("# Kohäsion\n".encode("latin-1"))
    err = _error(capsys, ["reduce", str(REDUCE / "dimensional_2d.csv"), "--map", str(tmp_path / "map.toml"),
                          "--save", str(tmp_path / "t.csv")])
    assert "map.toml: not UTF-8 text" in err
