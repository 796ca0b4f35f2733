"""The rheology commands of `cohesive`: round trip against the API, one-line errors with status 2."""
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from cohesive.cli import main
from rheology.fit import fit_law
from rheology.synthetic import synthetic_table


@pytest.fixture()
def table_file(tmp_path):
    table = synthetic_table("macaulay", dict(b=0.3, I_1=0.04), I=np.geomspace(0.005, 0.3, 6),
                            C=[0.0, 5.0, 20.0, 40.0], K=[1e-3], noise=0.01, seed=1)
    path = tmp_path / "t.csv"
    table.to_csv(path, index=False)
    return path


def test_fit_round_trip_gives_the_api_numbers(table_file, tmp_path, capsys):
    assert main(["fit", str(table_file), "--law", "macaulay", "--json", "--bootstrap", "20",
                 "--out", str(tmp_path / "fit.json")]) == 0
    printed = json.loads(capsys.readouterr().out)
    api = fit_law(pd.read_csv(table_file), "macaulay").to_dict()
    for key in ("chisqr", "aic", "aicc", "bic", "ndata", "nvarys", "floor"):
        assert printed[key] == pytest.approx(api[key], rel=1e-12)
    assert printed["bootstrap"]["B"] == 20 and set(printed["intervals"]) == set(api["params"]) | {"floor"}
    for name, value in api["params"].items():
        assert printed["params"][name] == pytest.approx(value, rel=1e-12)
    assert json.loads((tmp_path / "fit.json").read_text())["params"] == printed["params"]


def test_compare_writes_table_and_figures(table_file, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(table_file), "--laws", "macaulay", "roy", "berger", "--folds", "3",
                 "--out", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "kept all 24 rows"  # a table without steady/homogeneous columns keeps every row
    assert lines[2].split()[0] == "macaulay"  # ranked first (by AICc) on its own data
    frame = pd.read_csv(out / "comparison.csv")
    assert list(frame["law"])[0] == "macaulay" and len(frame) == 3
    for name in ("flow_curves.png", "residuals.png", "enhancement.png", "fits.json"):
        assert (out / name).stat().st_size > 0


def test_laws_lists_every_law(capsys):
    assert main(["laws"]) == 0
    text = capsys.readouterr().out
    for name in ("macaulay", "rognon", "roy", "berger", "mandal", "gu"):
        assert f"{name}: " in text
    assert "1.47" in text


@pytest.mark.parametrize("argv,match", [
    (["fit", "missing.csv", "--law", "roy"], "table file not found: missing.csv"),
    (["fit", "{table}", "--law", "roy", "--fix", "a"], "expected NAME=VALUE"),
    (["fit", "{table}", "--law", "roy", "--fix", "zz=1"], r"unknown parameter"),
    (["fit", "{table}", "--law", "nope"], "invalid choice: 'nope'"),
])
def test_bad_arguments_give_one_line_and_status_2(argv, match, table_file):
    argv = [a.replace("{table}", str(table_file)) for a in argv]
    proc = subprocess.run([sys.executable, "-m", "cohesive.cli", *argv], capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert lines and "Traceback" not in proc.stderr
    import re
    assert re.search(match, lines[-1])


def test_bad_file_content(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("I,C,K,mu\n0.1,0,1e-3,0.3\n-1,0,1e-3,0.3\n")
    proc = subprocess.run([sys.executable, "-m", "cohesive.cli", "fit", str(bad), "--law", "roy"],
                          capture_output=True, text=True)
    assert proc.returncode == 1 and "column 'I' row 1: -1.0 is out of range" in proc.stderr  # bad data: 1
