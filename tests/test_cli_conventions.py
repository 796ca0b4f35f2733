"""The command line's conventions (issue 22): --version; -v before or after the command; progress bars
only on a terminal, and --no-progress on every long command; one meaning per option name (--out a folder,
--save a file, --format figure formats) with the old spellings kept and a deprecation message; exit 1 for
bad data and 2 for bad usage; FitResult.save / load_fit, load_law_record(path) and profile intervals."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from cohesive.cli import build_parser, main
from rheology.export import law_record, load_law_record
from rheology.fit import FitResult, fit_law, load_fit
from rheology.synthetic import synthetic_table

ROOT = Path(__file__).resolve().parents[1]
TABLE = ROOT / "data" / "synthetic_macaulay.csv"
LONG_COMMANDS = ("fit", "compare", "verify", "shear", "sweep")


def subcommands():
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return action.choices


def test_version_is_printed_and_matches_the_package(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"cohesive-rheology {version('cohesive-rheology')}"


@pytest.mark.parametrize("argv", [["-v", "laws"], ["laws", "-v"], ["-v", "laws", "-v"]])
def test_verbose_counts_before_and_after_the_command(argv, monkeypatch):
    seen = []
    monkeypatch.setattr("cohesive.cli.configure", lambda verbose=0: seen.append(verbose))
    assert main(argv) == 0
    assert seen == [argv.count("-v")]


def test_every_long_command_takes_no_progress_and_progress():
    choices = subcommands()
    for name in LONG_COMMANDS:
        options = {s for a in choices[name]._actions for s in a.option_strings}
        assert {"--no-progress", "--progress"} <= options, name


def test_progress_bars_follow_the_terminal_unless_told(monkeypatch):
    from cohesive.commands._common import progress_wanted

    parser = build_parser()
    for tty in (True, False):
        monkeypatch.setattr(sys.stderr, "isatty", lambda tty=tty: tty)
        assert progress_wanted(parser.parse_args(["fit", "t.csv", "--law", "macaulay"])) is tty
        assert progress_wanted(parser.parse_args(["fit", "t.csv", "--law", "macaulay", "--no-progress"])) is False
        assert progress_wanted(parser.parse_args(["fit", "t.csv", "--law", "macaulay", "--progress"])) is True


def test_no_carriage_return_reaches_a_log_file(tmp_path):
    # stderr to a file (not a terminal): the bootstrap's bars stay off
    run = subprocess.run([sys.executable, "-m", "cohesive.cli", "fit", str(TABLE), "--law", "macaulay",
                          "--bootstrap", "5"], capture_output=True, text=True, cwd=tmp_path,
                         env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
    assert run.returncode == 0, run.stderr
    assert "bootstrap          = 5 resamples of runs" in run.stdout  # the resampling ran, without its bars
    assert "\r" not in run.stderr and "resample" not in run.stderr


def test_out_names_a_folder_everywhere_and_files_are_save():
    for name, parser in subcommands().items():
        for action in parser._actions:
            if "--out" in action.option_strings and action.help != "==SUPPRESS==":
                assert action.metavar == "DIR", f"cohesive {name} --out {action.metavar}"
            if "--format" in action.option_strings and action.help != "==SUPPRESS==":
                assert set(action.choices) == {"png", "pdf", "svg"}, f"cohesive {name} --format"


def test_fit_save_writes_what_load_fit_reads_and_the_old_out_still_works(tmp_path, capsys):
    saved = tmp_path / "fit.json"
    assert main(["fit", str(TABLE), "--law", "macaulay", "--bootstrap", "0", "--save", str(saved)]) == 0
    fit = load_fit(saved)
    assert isinstance(fit, FitResult) and fit.law == "macaulay" and fit.params["b"] == pytest.approx(0.05, rel=0.05)
    old = tmp_path / "old.json"
    assert main(["fit", str(TABLE), "--law", "macaulay", "--bootstrap", "0", "--out", str(old)]) == 0
    assert "--out is deprecated here, use --save" in capsys.readouterr().err
    assert json.loads(old.read_text())["params"] == json.loads(saved.read_text())["params"]


def test_fitresult_save_and_load_fit_round_trip(tmp_path):
    table = synthetic_table("macaulay", {"b": 0.05, "I_1": 0.03}, I=[0.005, 0.02, 0.08, 0.3], C=[0.0, 5.0, 20.0],
                            K=[1e-3], noise=0.01, seed=1)
    fit = fit_law(table, "macaulay")
    loaded = load_fit(fit.save(tmp_path / "f.json"))
    assert loaded.params == fit.params and loaded.aicc == pytest.approx(fit.aicc)
    assert loaded.predict(table) == pytest.approx(fit.predict(table))
    (tmp_path / "bad.json").write_text("{\"x\": 1}")
    with pytest.raises(ValueError, match="holds no fit result"):
        load_fit(tmp_path / "bad.json")


def test_load_law_record_takes_a_path(tmp_path):
    table = synthetic_table("macaulay", {"b": 0.05, "I_1": 0.03}, I=[0.005, 0.02, 0.08, 0.3], C=[0.0, 5.0, 20.0],
                            K=[1e-3], noise=0.01, seed=1)
    fit = fit_law(table, "macaulay")
    path = tmp_path / "law.json"
    path.write_text(json.dumps(law_record(fit)))
    law, values = load_law_record(path)
    assert law.name == "macaulay" and values == pytest.approx(fit.params)
    assert load_law_record(str(path))[1] == values == load_law_record(law_record(fit))[1]


def test_profile_intervals_bound_a_deviance_of_chi2_and_match_the_curvature_when_quadratic():
    from rheology.profile_likelihood import deviance_at, profile_intervals

    table = synthetic_table("macaulay", {"b": 0.05, "I_1": 0.03}, I=[0.005, 0.01, 0.02, 0.05, 0.08, 0.15, 0.3],
                            C=[0.0, 5.0, 20.0], K=[1e-3], noise=0.01, seed=2)
    fit = fit_law(table, "macaulay")
    profile = profile_intervals(table, fit, names=["b", "mu_s"])
    for name in ("b", "mu_s"):
        low, high = profile.intervals[name]
        assert low < fit.params[name] < high
        assert deviance_at(table, fit, name, low) == pytest.approx(3.841, abs=0.01)
        assert deviance_at(table, fit, name, high) == pytest.approx(3.841, abs=0.01)
        # a nearly linear parameter: the interval is close to +-1.96 standard errors
        assert (high - low) / (2 * 1.96 * fit.stderr[name]) == pytest.approx(1.0, rel=0.25)


def test_fit_profile_option_prints_and_saves_the_intervals(tmp_path, capsys):
    saved = tmp_path / "fit.json"
    assert main(["fit", str(TABLE), "--law", "rognon", "--bootstrap", "0", "--profile", "--save", str(saved)]) == 0
    assert "[[Profile-likelihood intervals]]" in capsys.readouterr().out
    intervals = json.loads(saved.read_text())["profile_intervals"]["intervals"]
    assert set(intervals) == set(load_fit(saved).params) - set(load_fit(saved).fixed)


def test_exit_status_is_1_for_bad_data_and_2_for_bad_usage(tmp_path, capsys):
    bad_table = tmp_path / "t.csv"
    bad_table.write_text("I,C,K,mu\n-0.1,0,0.001,0.3\n0.1,0,0.001,0.4\n")
    assert main(["fit", str(bad_table), "--law", "macaulay", "--bootstrap", "0"]) == 1  # data
    assert main(["fit", str(TABLE), "--law", "macaulay", "--floor", "abc"]) == 2  # usage: an option's value
    assert main(["fit", str(TABLE), "--law", "macaulay", "--fix", "b"]) == 2
    with pytest.raises(SystemExit) as stop:
        main(["fit", str(TABLE), "--law", "nosuchlaw"])  # argparse
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
