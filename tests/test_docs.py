"""The API reference builds from the docstrings with every warning an error (the README's docs command)."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_the_api_reference_builds_without_warnings(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("numpydoc")
    pytest.importorskip("sphinxarg")
    pytest.importorskip("myst_parser")
    out = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(ROOT / "docs"),
                          str(tmp_path / "html")], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert out.returncode == 0, out.stderr[-4000:]
    page = (tmp_path / "html" / "api" / "rheology.html").read_text()
    for name in ("rheology.fit.fit_law", "rheology.export.tabulate", "rheology.plots.plot_flow_curves"):
        assert f'id="{name}"' in page, name
    assert "Parameters" in page and "Returns" in page
    equations = (tmp_path / "html" / "equations.html").read_text()
    assert "C3. Linear stability" in equations
    # the command-line reference is generated from the parser: every command and a recent option
    cli = (tmp_path / "html" / "cli.html").read_text()
    from cohesive.cli import build_parser

    commands = next(a for a in build_parser()._actions if a.dest == "command").choices
    for command in commands:
        assert f"cohesive {command}" in cli, command
    assert "--input-format" in cli and "--no-progress" in cli and "--manifest" in cli
    # the table guide is part of the built docs, and the cohesive package has its API page
    assert "manifest" in (tmp_path / "html" / "table.html").read_text()
    api = (tmp_path / "html" / "api" / "cohesive.html").read_text()
    for name in ("cohesive.reduce.reduce.reduce_files", "cohesive.verification.verify.verify",
                 "cohesive.reports.dataset.dataset_report", "cohesive.campaign.sweep.sweep", "cohesive.data.path"):
        assert f'id="{name}"' in api, name
    # a call copied from a page runs: straight quotes, never curly ones
    assert "\u201c" not in (tmp_path / "html" / "api" / "dem.html").read_text()


def test_no_docstring_cites_files_a_user_of_the_package_lacks():
    """The equations the code cites are in docs/equations.rst, not in ../shared/reference."""
    skip = set()
    offenders = []
    for package in ("rheology", "continuum", "dem", "cohesive"):
        for path in (ROOT / package).rglob("*.py"):
            rel = path.relative_to(ROOT).as_posix()
            text = path.read_text()
            if rel not in skip and any(s in text for s in ("shared/reference", "continuum.md", "statistics.md",
                                                          "dem.md", "literature.md")):
                offenders.append(rel)
    assert offenders == []


@pytest.mark.parametrize("module", ["rheology.laws", "rheology.numbers", "rheology.export", "rheology.fit",
                                    "rheology.law_registry", "rheology.laws_softness", "rheology.error_model",
                                    "continuum.selection", "continuum.steady", "continuum.stability",
                                    "continuum.flow_curve", "cohesive.verification.height_test", "dem.params"])
def test_docstring_examples_run(module):
    """One doctest per law and per number: the examples in the docstrings are what the code returns."""
    import doctest
    import importlib

    failures, tests = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert tests > 0 and failures == 0
