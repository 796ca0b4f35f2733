"""`cohesive reduce` on the deck styles of ordinary LAMMPS users (tests/data/lammps_decks, written by its
make_fixtures.py with known shear rates, stiffnesses and mu = 0.35): variables with comments, index and
equal styles, -var given on the command line, fix deform's erate, a manifest of per-file conditions, a
sparse thermo series beside its dense fix ave/time file, and the verdict in plain words."""
from pathlib import Path

import pandas as pd
import pytest

from cohesive.cli import main
from cohesive.reduce.readers import read_series
from cohesive.reduce.reduce import reduce_file, reduce_files
from cohesive.reduce.reduce_spec import load_spec

DECKS = Path(__file__).resolve().parent / "data" / "lammps_decks"
LOG_COLUMNS = ["time=Time", "P=Pyy", "tau=-Pxy"]
AVE_COLUMNS = ["time=TimeStep*0.002", "P=v_Pyy", "tau=-v_Pxy"]
REDUCED = ["pressure=1", "d=1", "rho=1", "dimension=2"]


def spec(columns, settings, **kwargs):
    return load_spec(None, columns=columns, settings=settings + REDUCED, **kwargs)


def test_variables_with_comments_and_index_and_equal_styles_are_read():
    meta = read_series(DECKS / "log.comments").meta
    assert meta["variables"] == {"kn": 1000.0, "gd": 0.05, "P0": 1.0}
    assert meta["erates"] == [0.05, 0.05] or sorted(set(meta["erates"])) == [0.05]
    assert meta["ave_time_files"] == ["shear.avetime"]


def test_command_line_variables_are_found_where_lammps_substituted_them():
    # -var gd 0.04 -var kn 2000: gd has no `variable` line, kn's index line says 1000 and is overridden
    variables = read_series(DECKS / "log.cmdvar").meta["variables"]
    assert variables["gd"] == 0.04 and variables["kn"] == 2000.0
    reduction, _ = reduce_file(DECKS / "log.cmdvar", spec(LOG_COLUMNS, ["shear_rate=${gd}", "k=${kn}"]))
    assert reduction.row["I_imposed"] == pytest.approx(0.04, rel=1e-12)
    assert reduction.row["K_imposed"] == pytest.approx(1 / 2000, rel=1e-12)
    assert reduction.row["mu"] == pytest.approx(0.35, abs=4 * reduction.row["mu_err"])


def test_the_shear_rate_is_read_from_fix_deform_erate_when_the_map_has_none():
    reduction, _ = reduce_file(DECKS / "log.cmdvar", spec(LOG_COLUMNS, ["k=${kn}"]))
    assert reduction.row["I_imposed"] == pytest.approx(0.04, rel=1e-12)
    assert "fix deform erate 0.04" in reduction.row["conversion"]
    # the strain is gdot (t - t0): 600 samples of 250 steps of dt 0.002 at 0.04 span 12 strain
    assert reduction.samples["strain"].iloc[-1] == pytest.approx(0.04 * 599 * 250 * 0.002)


@pytest.mark.parametrize("text, runs", [("runs=[1]", (1,)), ("runs=1", (1,)), ("runs=0,1", (0, 1)),
                                        ("runs=[0, 1]", (0, 1))])
def test_runs_on_the_command_line_takes_a_list_or_numbers(text, runs):
    assert spec(LOG_COLUMNS, [text, "k=1"]).runs == runs


def test_a_bad_runs_value_names_the_option():
    with pytest.raises(ValueError, match="runs = '.x.': expected thermo section numbers"):
        spec(LOG_COLUMNS, ["runs=[x]"])


def test_a_manifest_gives_each_fix_ave_time_file_its_own_shear_rate():
    files = [DECKS / f"rate_{x}.avetime" for x in "abc"]
    table, records = reduce_files(files, spec(AVE_COLUMNS, [], manifest=DECKS / "manifest.csv"))
    assert table["I_imposed"].tolist() == pytest.approx([0.02, 0.05, 0.1], rel=1e-12)
    # each file spans 12 strain at its own rate (one map alone would give the same rate to all three)
    assert [r["strain"] for _, r in table.iterrows()] == pytest.approx([12.0] * 3, rel=0.01)
    assert (abs(table["mu"] - 0.35) <= 4 * table["mu_err"]).all()
    assert [rec["run"]["shear_rate"] for rec in records] == [0.02, 0.05, 0.1]


def test_a_manifest_row_overrides_the_map_and_a_missing_row_is_an_error(tmp_path):
    manifest = tmp_path / "m.csv"
    manifest.write_text(f"file,shear_rate\n{DECKS / 'rate_a.avetime'},0.02\n")
    one = spec(AVE_COLUMNS, ["shear_rate=0.5", "k=1000"], manifest=manifest)
    reduction, _ = reduce_file(DECKS / "rate_a.avetime", one)
    assert reduction.row["I_imposed"] == pytest.approx(0.02, rel=1e-12)
    with pytest.raises(ValueError, match="the manifest has no row for .*rate_b.avetime"):
        reduce_files([DECKS / "rate_a.avetime", DECKS / "rate_b.avetime"], one)
    manifest.write_text("file,gdot\nx,1\n")
    with pytest.raises(ValueError, match=r"unknown manifest column\(s\) \['gdot'\]"):
        spec(AVE_COLUMNS, ["k=1"], manifest=manifest)


def test_a_sparse_log_warns_and_names_the_dense_file_the_run_wrote():
    reduction, record = reduce_file(DECKS / "log.comments",
                                    spec(LOG_COLUMNS, ["runs=[1]", "shear_rate=${gd}", "k=${kn}"]))
    assert len(reduction.samples) == 50
    assert any("sparse series" in w and str(DECKS / "shear.avetime") in w for w in reduction.warnings)
    assert record["warnings"] == list(reduction.warnings)
    dense, _ = reduce_file(DECKS / "shear.avetime", spec(AVE_COLUMNS, ["shear_rate=0.05", "k=1000"]))
    assert dense.row["steady"] and dense.row["mu_err_converged"] and not dense.warnings
    assert dense.row["mu_err"] < reduction.row["mu_err"]


def test_the_verdict_on_mu_does_not_depend_on_mapping_h_and_a_failure_is_said_in_words():
    settings = ["runs=[1]", "shear_rate=${gd}", "k=${kn}"]
    without_h, _ = reduce_file(DECKS / "log.comments", spec(LOG_COLUMNS, settings))
    with_h, _ = reduce_file(DECKS / "log.comments", spec(LOG_COLUMNS + ["H=Ly"], settings))
    assert without_h.row["steady_mu"] == with_h.row["steady_mu"] is True
    # the window starts where mu's transient ends, whether H is mapped or not; the slow H fails its own tests
    assert without_h.window.start == with_h.window.start
    assert without_h.row["steady"] and not with_h.row["steady"]
    assert with_h.row["steady_H"] is False and with_h.row["steady_decided_by"].startswith("H: ")
    verdict = with_h.row["steady_verdict"]
    assert verdict.startswith("NOT steady: the cell height H") and "still drifts" in verdict
    assert "against P0 = 1" in verdict  # the barostat's mirror of H's drift, in the H test
    assert "steady_mu = True" in verdict and "steady_H" not in verdict


def test_cli_reduces_the_manifest_and_the_old_format_option_still_works(tmp_path, capsys):
    out = tmp_path / "rates.csv"
    args = ["reduce", *[str(DECKS / f"rate_{x}.avetime") for x in "abc"], "--manifest", str(DECKS / "manifest.csv"),
            *sum((["--col", c] for c in AVE_COLUMNS), []),
            *sum((["--set", s] for s in ["d=1", "rho=1", "dimension=2"]), []),
            "--format", "ave-time", "--out", str(out)]
    assert main(args) == 0
    captured = capsys.readouterr()
    assert "--format is deprecated here, use --input-format" in captured.err
    assert pd.read_csv(out)["I_imposed"].tolist() == pytest.approx([0.02, 0.05, 0.1])


def test_cli_a_variable_the_log_lacks_is_bad_data_exit_1(tmp_path, capsys):
    args = ["reduce", str(DECKS / "log.comments"), *sum((["--col", c] for c in LOG_COLUMNS), []),
            *sum((["--set", s] for s in REDUCED + ["runs=1", "k=${stiffness}"]), []), "--out", str(tmp_path / "t.csv")]
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "the file has no value 'stiffness'" in err and "--manifest" in err
