"""A hostile user at the command line: every bad argument is one line on stderr, exit status 2, and leaves no
file behind (each case once gave a traceback, ran the whole job first, or wrote something)."""
import json

import numpy as np
import pytest

from cohesive import cli
from rheology.synthetic import synthetic_table

NEW_RUN = ["shear", "--C", "2", "--K", "1e-3", "--N", "300", "--threads", "1", "--allow-dirty", "--no-progress"]
SPEC = "[run]\nN = 300\nstrain = 2\n[[grid]]\nI = [0.1]\nC = [0]\nK = [1e-3]\n"
MACAULAY = ["predict", "--law", "macaulay", "--I", "0.01", "--C", "20", "--K", "1e-3"]

CASES = [
    # cohesive shear: every documented limit, before any work
    (NEW_RUN + ["--I", "1e300", "--out", "o"], "I = 1e+300 is out of range"),  # was a tqdm TypeError
    (NEW_RUN + ["--I", "nan", "--out", "o"], "I contains NaN"),
    (NEW_RUN + ["--I", "0.1", "--K", "0.5", "--out", "o"], "K = 0.5 is out of range"),
    (NEW_RUN + ["--I", "0.1", "--N", "50", "--out", "o"], "N = 50 is out of range"),
    (NEW_RUN + ["--I", "0.1", "--N", "2000000000", "--out", "o"], "N = 2000000000 is out of range"),
    (NEW_RUN + ["--I", "0.1", "--seed", "-1", "--out", "o"], "seed = -1 is out of range"),
    (NEW_RUN + ["--I", "0.1", "--bins", "1", "--out", "o"], "n_bins = 1 is out of range"),
    (NEW_RUN + ["--I", "0.1", "--bins", "100000", "--out", "o"], "n_bins = 100000 is out of range"),
    (NEW_RUN + ["--I", "0.1", "--e", "0", "--out", "o"], "e = 0.0 is out of range"),
    (NEW_RUN + ["--I", "0.1", "--polydispersity", "1", "--out", "o"], "polydispersity = 1.0 is out of range"),
    (NEW_RUN + ["--I", "0.1", "--sample-strain", "1e-12", "--out", "o"], "sample_strain = 1e-12 is out of range"),
    (NEW_RUN + ["--I", "0.1", "--strain", "-2", "--out", "o"], "strain = -2.0 is out of range"),
    (NEW_RUN + ["--I", "0.1", "--checkpoint-every", "-1", "--out", "o"], "--checkpoint-every = -1.0 is out of range"),
    (["shear", "--I", "0.1", "--C", "0", "--K", "1e-3", "--threads", "100000", "--out", "o"], "--threads 100000"),
    (NEW_RUN + ["--I", "0.1"], "needs ['--out']"),
    (NEW_RUN + ["--I", "0.1", "--out", "A_FILE"], "A_FILE exists and is not a folder"),  # was FileExistsError
    (NEW_RUN + ["--I", "0.1", "--out", "A_FILE/run"], "A_FILE is a file"),
    (NEW_RUN + ["--I", "0.1", "--out", "foreign"], "is not empty and holds no run (notes.txt)"),
    (NEW_RUN + ["--I", "0.1", "--out", "other_run"], "holds the result of another run (I = 0.2 there, 0.1 here"),
    (NEW_RUN + ["--I", "0.1", "--out", "with_checkpoint"], "already holds a run"),
    (["shear", "--resume", "nowhere", "--allow-dirty"], "does not exist"),
    (["shear", "--resume", "with_checkpoint", "--allow-dirty"], "unreadable or corrupted"),
    (["shear", "--resume", "with_checkpoint", "--I", "0.1"], "--resume takes its inputs from the checkpoint"),
    (["shear", "--resume", "with_checkpoint", "--strain", "0"], "--strain = 0.0 is out of range"),
    # cohesive sweep
    (["sweep", "missing.toml", "--out", "c"], "campaign spec not found: missing.toml"),
    (["sweep", "bad.toml", "--out", "c"], "not valid TOML"),
    (["sweep", "soft.toml", "--out", "c"], "K = 0.5 is out of range"),
    (["sweep", "spec.toml", "--out", "c", "--N", "50"], "N = 50 is out of range"),
    (["sweep", "spec.toml", "--out", "c", "--workers", "0"], "--workers = 0 is out of range"),
    (["sweep", "spec.toml", "--out", "A_FILE", "--allow-dirty"], "exists and is not a folder"),
    (["sweep", "spec.toml", "--out", "c", "--allow-dirty", "--scheduler", "tcp://127.0.0.1:1"],
     "cannot connect"),  # was 30 s, then an OSError traceback
    (["sweep", "spec.toml", "--out", "c", "--allow-dirty", "--scheduler", "tcp://nohost"], "expected tcp://HOST:PORT"),
    # cohesive fit and compare
    (["fit", "t.csv", "--law", "macaulay", "--save", "foreign"], "is a folder; give a file name"),  # IsADirectoryError
    (["fit", "t.csv", "--law", "macaulay", "--save", "no/such/fit.json"], "its folder no/such does not exist"),
    (["fit", "t.csv", "--law", "macaulay", "--fix", "mu_s=99"], "mu_s = 99 is out of range; allowed: mu_s in [0, 2]"),
    (["fit", "t.csv", "--law", "macaulay", "--initial", "b=nan"], "b = nan is not finite"),
    (["fit", "t.csv", "--law", "nosuchlaw"], "invalid choice"),
    (["fit", "missing.csv", "--law", "macaulay"], "table file not found"),
    (["compare", "t.csv", "--out", "A_FILE"], "exists and is not a folder"),
    # cohesive predict and map: elements, L against l, law bounds from the registry
    (MACAULAY + ["--elements", "2"], "--elements = 2 is out of range; allowed: 8 to 20000"),
    (MACAULAY + ["--elements", "10000000"], "--elements = 10000000 is out of range"),
    (MACAULAY + ["--L", "1e6", "--l", "0.5"], "--L = 1e+06 is out of range for --l = 0.5"),
    (MACAULAY[:-4] + ["--C", "-1", "--K", "1e-3"], "--C = -1.0 is out of range"),
    (MACAULAY[:-2] + ["--K", "0"], "--K = 0.0 is out of range"),
    (MACAULAY + ["--set", "mu_s=-3"], "mu_s = -3 is out of range; allowed: mu_s in [0, 2]"),
    (["predict", "--law", "gu", "--I", "0.01", "--C", "1", "--K", "1e-3", "--set", "phi=2"], "phi = 2 is out of range"),
    (MACAULAY + ["--out", "A_FILE/x"], "A_FILE is a file"),
    (["map", "--law", "macaulay", "--K", "-1"], "--K = -1.0 is out of range"),
    (["map", "--law", "macaulay", "--K", "1e-3", "--l", "0"], "--l = 0.0 is out of range"),
    # cohesive verify
    (["verify", "missing.parquet", "--out", "v"], "table file not found"),
    (["verify", "t.csv", "--out", "A_FILE"], "exists and is not a folder"),
    (["verify", "t.csv", "--out", "v", "--laws", "bogus"], "unknown law 'bogus'"),  # once left an empty v/
    (["verify", "t.csv", "--out", "v/deeper", "--folds", "1"], "argument --folds: 1 is out of range; allowed: >= 2"),
]


# a file whose content cannot be used is bad data (exit 1), not bad usage, and is named with its problem
DATA_CASES = [
    (MACAULAY + ["--params", "wild_fit.json"], "wild_fit.json: I_0 = 1e+06 is out of range"),
    (["export", "wild_fit.json", "--out", "x"], "wild_fit.json: I_0 = 1e+06 is out of range"),
    (["export", "empty_fits.json", "--out", "x"], "empty_fits.json: holds no fit"),
]

def _tree(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.fixture()
def workplace(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "A_FILE").write_text("")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "notes.txt").write_text("mine")
    (tmp_path / "other_run").mkdir()
    inputs = dict(I=0.2, C=2.0, K=1e-3, N=300, strain=2.0, e=0.5, mu_p=0.5, seed=0, polydispersity=0.2,
                  sample_strain=0.01, n_bins=9, compaction_eta_b=1.0)
    (tmp_path / "other_run" / "result.json").write_text(json.dumps({"status": "steady", "inputs": inputs}))
    (tmp_path / "with_checkpoint").mkdir()
    (tmp_path / "with_checkpoint" / "checkpoint.npz").write_bytes(b"garbage")
    (tmp_path / "spec.toml").write_text(SPEC)
    (tmp_path / "bad.toml").write_text("[[grid]\n")
    (tmp_path / "soft.toml").write_text(SPEC.replace("K = [1e-3]", "K = [0.5]"))
    from rheology.laws import LAWS

    wild = dict(LAWS["macaulay"].defaults, I_0=1e6)  # a fit file holds every parameter of its law
    (tmp_path / "wild_fit.json").write_text(json.dumps({"law": "macaulay", "params": wild}))
    (tmp_path / "empty_fits.json").write_text(json.dumps({"fits": {}}))
    synthetic_table("macaulay", {}, I=np.geomspace(0.01, 0.3, 5), C=[0.0, 5.0], K=[1e-3], noise=0.0,
                    seed=1).to_csv(tmp_path / "t.csv", index=False)
    return tmp_path


def _main(argv):
    try:
        return cli.main(argv)
    except SystemExit as exc:  # argparse's own errors
        return exc.code


@pytest.mark.parametrize("argv, message", CASES, ids=[" ".join(a[:1] + a[-2:]) for a, _ in CASES])
def test_bad_arguments_give_one_line_status_2_and_leave_nothing(workplace, capsys, argv, message):
    before = _tree(workplace)
    assert _main(argv) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert _tree(workplace) == before


@pytest.mark.parametrize("argv, message", DATA_CASES, ids=[" ".join(a[:1] + a[-2:]) for a, _ in DATA_CASES])
def test_a_fit_file_of_bad_content_gives_one_line_status_1_and_leaves_nothing(workplace, capsys, argv, message):
    before = _tree(workplace)
    assert _main(argv) == 1
    err = capsys.readouterr().err
    assert message in err, err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert _tree(workplace) == before


def test_verify_names_the_default_table_as_given_not_by_this_machines_path(workplace, monkeypatch):
    import cohesive.verification.verify

    seen = {}

    def fake_verify(table, out, *, source, **kwargs):
        seen["source"], seen["rows"] = source, len(table)
        raise ValueError("stop here")

    monkeypatch.setattr(cohesive.verification.verify, "verify", fake_verify)
    assert _main(["verify", "--out", "v"]) == 2
    assert seen["source"] == "data/dem/table.parquet" and seen["rows"] > 0  # the shipped table, named relatively
    assert not (workplace / "v").exists()  # and the failed verify left no empty folder
