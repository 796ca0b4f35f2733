"""The toolkit as a library: figures into the caller's axes, results that report themselves, a law for
another solver, each law's own guess, and no backend chosen on import."""
import json
import re
import subprocess
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from rheology.fit import fit_law, guess  # noqa: E402
from rheology.laws import LAWS, Law, Parameter, mu_d  # noqa: E402
from rheology.table import load_table  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SYNTHETIC = ROOT / "data" / "synthetic_macaulay.csv"


@pytest.fixture(scope="module")
def table():
    t = load_table(SYNTHETIC)
    return t[np.isclose(t["K"], 1e-3)].reset_index(drop=True)


@pytest.fixture(scope="module")
def fits(table):
    return {name: fit_law(table, name) for name in ("macaulay", "roy")}


def test_no_library_module_chooses_a_backend():
    offenders = [str(p.relative_to(ROOT)) for package in ("rheology", "dem", "continuum", "cohesive")
                 for p in (ROOT / package).rglob("*.py") if "matplotlib.use(" in p.read_text()
                 and p.relative_to(ROOT).as_posix() != "cohesive/cli.py"]
    assert offenders == []
    code = ("import matplotlib; import rheology.plots, continuum.plots, cohesive.verification.verify; "
            "print(matplotlib.get_backend())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         env={"MPLBACKEND": "svg", "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "svg"  # what the user chose survives the imports


def test_flow_curves_draw_every_law_over_the_whole_range_into_given_axes(table, fits):
    from rheology.plots import plot_flow_curves

    one = table[(table["C"] != 20) | (table["I"] == table["I"].max())]  # C = 20 held by one row only
    fig, axes = plt.subplots(1, 2)
    left_out = table[(table["C"] == 20) & (table["I"] < table["I"].max())]
    assert plot_flow_curves(one, fits, left_out=left_out, ax=axes) is fig
    lines = [line for line in axes[0].get_lines() if len(line.get_xdata()) > 50]  # the law curves
    assert len(lines) == table["C"].nunique()
    span = table["I"].min(), table["I"].max()
    for line in lines:
        x = line.get_xdata()
        assert x.min() <= span[0] and x.max() >= span[1]  # every C over the whole I range
    faint = [line for line in axes[0].get_lines() if line.get_alpha() is not None and line.get_alpha() < 1]
    assert sum(len(line.get_xdata()) for line in faint) == len(left_out)
    plt.close(fig)


def test_residuals_are_the_weighted_ones_the_fit_minimised(table, fits):
    from rheology.plots import plot_residuals

    fig, axes = plt.subplots(1, 2)
    plot_residuals(table, fits, ax=axes)
    points = np.concatenate([line.get_ydata() for line in axes[0].get_lines() if line.get_linestyle() == "None"])
    assert np.allclose(np.sort(points), np.sort(fits["macaulay"].residuals))
    plt.close(fig)


def test_plots_return_figures_and_fit_plots_itself(table, fits):
    from continuum import example_flow_curve, solve_steady
    from continuum.plots import plot_profile
    from rheology.enhancement import fit_cohesion_slopes
    from rheology.plots import plot_enhancement, plot_fit

    fig = plot_enhancement(table, fit_cohesion_slopes(table))
    assert len(fig.axes) == 2 and fig.axes[1].get_ylabel()
    profile = solve_steady(example_flow_curve(), 0.02, 40.0, 0.5, n_elements=400).profile
    fig2 = plot_profile(profile, title="example")
    assert "Delta v" in fig2._suptitle.get_text() and fig2.axes[1].get_legend() is not None
    fig3, ax = plt.subplots()
    assert plot_fit(fits["macaulay"], table, ax=ax) is fig3
    for f in (fig, fig2, fig3):
        plt.close(f)


def test_save_figure_writes_each_format_readable_by_the_group(tmp_path, fits, table):
    import os

    from rheology.plots import plot_residuals
    from rheology.provenance import save_figure

    old = os.umask(0o022)
    try:
        written = save_figure(plot_residuals(table, fits), tmp_path / "r.png", ["png", "pdf", "svg"])
    finally:
        os.umask(old)
    assert [p.suffix for p in written] == [".png", ".pdf", ".svg"]
    assert written[1].read_bytes().startswith(b"%PDF")
    assert all((p.stat().st_mode & 0o777) == 0o644 for p in written)


def test_each_law_owns_its_guess(table):
    calls = []

    def dry_guess(I, mu, law):
        calls.append(len(I))
        return {"a": float(np.mean(mu))}

    law = Law(name="constant", function=lambda I, C, K, *, a: a + 0.0 * I, derivative=None,
              parameter_specs=(Parameter("a", 1.0, (0.0, 5.0), "test"),), dry_guess=dry_guess)
    start = guess(table, law)
    dry = table[table["C"] == 0]
    assert calls == [len(dry)] and start["a"] == pytest.approx(dry["mu"].mean())
    fit_source = (ROOT / "rheology" / "fit.py").read_text()
    assert not re.search(r"name\s*==\s*['\"]", fit_source)  # the fitter has no branch on a law's name
    assert LAWS["rognon"].guess(table)["b0"] != LAWS["rognon"].defaults["b0"]
    base = LAWS["macaulay"].guess(table)
    assert np.sqrt(np.mean((mu_d(dry["I"].to_numpy(), **{k: base[k] for k in ("mu_s", "mu_2", "I_0")})
                            - dry["mu"]) ** 2)) < 0.01


def test_tabulated_law_and_its_record(fits):
    from rheology.export import FORMAT_VERSION, law_record, load_law_record, tabulate

    fit = fits["macaulay"]
    t = tabulate(fit, C=5.0, K=1e-3, n=50)
    assert len(t) == 50 and (t["I"].min(), t["I"].max()) == pytest.approx(fit.data_range["I"])
    assert np.allclose(t["eta_reduced"], LAWS["macaulay"].viscosity(t["I"], 5.0, 1e-3, **fit.params))
    step = 1e-6
    numeric = (LAWS["macaulay"].mu(0.05 + step, 5.0, 1e-3, **fit.params)
               - LAWS["macaulay"].mu(0.05 - step, 5.0, 1e-3, **fit.params)) / (2 * step)
    assert tabulate(fit, 5.0, 1e-3, I=[0.05])["dmu_dI"].iloc[0] == pytest.approx(numeric, rel=1e-6)
    record = json.loads(json.dumps(law_record(fit)))
    assert record["format_version"] == FORMAT_VERSION and record["equation"] == LAWS["macaulay"].equation
    law, values = load_law_record(record)
    assert values == pytest.approx(fit.params)
    with pytest.raises(ValueError, match="version 99 is not supported"):
        load_law_record({**record, "format_version": 99})
    with pytest.raises(ValueError, match="not a friction-law record"):
        load_law_record({**record, "format": "other"})


def test_cohesive_export_writes_the_record_and_the_tables(tmp_path, capsys):
    from cohesive.cli import main

    fit = tmp_path / "fit.json"
    assert main(["fit", str(SYNTHETIC), "--law", "roy", "--bootstrap", "0", "--out", str(fit)]) == 0
    assert main(["export", str(fit), "--out", str(tmp_path / "x"), "--C", "0", "10", "--K", "1e-3", "--n", "20"]) == 0
    record = json.loads((tmp_path / "x" / "law.json").read_text())
    assert record["law"] == "roy" and set(record["parameters"]) == set(LAWS["roy"].parameters)
    table = pd.read_csv(tmp_path / "x" / "mu_I_C10_K0.001.csv")
    assert list(table.columns) == ["I", "mu", "dmu_dI", "eta_reduced"] and len(table) == 20
    capsys.readouterr()
    assert main(["export", str(fit), "--out", str(tmp_path / "y"), "--C", "1"]) == 2
    assert "--C needs --K" in capsys.readouterr().err
    assert not (tmp_path / "y").exists()


def test_one_parser_for_name_value_options():
    from cohesive.commands._common import parse_assignments

    assert parse_assignments(["a=1", " b = 2.5"], "--set") == {"a": 1.0, "b": 2.5}
    for bad, message in (("a", "expected NAME=VALUE"), ("=1", "expected NAME=VALUE"), ("a=x", "'x' is not a number")):
        with pytest.raises(ValueError, match=message):
            parse_assignments([bad], "--fix")


def test_prediction_reports_itself_with_its_viscosity():
    from continuum.prediction import predict

    p = predict(LAWS["macaulay"], 0.05, 0.0, 1e-3, L=40.0)
    d = p.to_dict()
    assert not d["banded"] and d["eta_reduced"] == pytest.approx(d["mu"] / 0.05)
    assert d["eta_reduced_homogeneous"] == pytest.approx(LAWS["macaulay"].viscosity(0.05, 0.0, 1e-3))
    assert "linearly stable" in p.summary() and "mu/I" in p.summary()


@pytest.mark.parametrize("span, expected", [((0.06, 0.35), ["0.1", "0.2", "0.3"]),
                                            ((0.02, 1.0), ["0.02", "0.05", "0.1", "0.2", "0.5", "1"]),
                                            ((1e-3, 1.0), ["0.001", "0.01", "0.1", "1"])])
def test_log_axes_are_labelled_in_plain_numbers_that_never_crowd(span, expected):
    from rheology.plots import log_axis_labels

    fig, ax = plt.subplots()
    ax.set_xscale("log")
    ax.set_xlim(*span)
    log_axis_labels(ax)
    fig.canvas.draw()
    low, high = span
    shown = [ax.xaxis.get_major_formatter()(v) for v in ax.xaxis.get_majorticklocs() if low <= v <= high]
    shown += [ax.xaxis.get_minor_formatter()(v) for v in ax.xaxis.get_minorticklocs() if low <= v <= high]
    assert sorted((s for s in shown if s), key=float) == expected
    plt.close(fig)
