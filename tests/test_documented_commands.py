"""Every `cohesive ...` command line that the README, the docs, the examples' notes and the commands' own
docstrings show is one the current parser accepts, under the current option names (no deprecated
spelling); the reductions documented with their numbers give those numbers."""
import re
import shlex
from pathlib import Path

import pytest

from cohesive.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
SOURCES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "docs").glob("*.rst")),
           *sorted((ROOT / "examples").rglob("*.md")), *sorted((ROOT / "cohesive" / "commands").glob("*.py"))]
DEPRECATED = ("out_old", "input_format_old")


def _blocks(path):
    """The literal blocks of a file: fenced (Markdown) or indented (reStructuredText, docstrings)."""
    text = path.read_text()
    if path.suffix == ".md":
        return re.findall(r"```[a-z]*\n(.*?)```", text, flags=re.S)
    return ["\n".join(line for line in text.splitlines() if line.startswith("    "))]


def documented_commands():
    found = []
    for path in SOURCES:
        for block in _blocks(path):
            lines = block.replace("\\\\\n", " ").replace("\\\n", " ").splitlines()
            for line in lines:
                line = line.strip().removeprefix(".venv/bin/")
                if not line.startswith("cohesive ") or "<" in line or "..." in line or "FILE" in line:
                    continue
                line = re.split(r"\s+#\s", line)[0]  # a trailing comment
                line = re.split(r"\s[>|]\s", line)[0]  # a redirection or a pipe
                line = re.sub(r"\[(--[^\]]*)\]", r"\1", line)  # [--option VALUE]: optional, shown as given
                found.append((path.relative_to(ROOT).as_posix(), line))
    return found


COMMANDS = documented_commands()


def test_the_docs_show_many_commands():
    assert len(COMMANDS) >= 30
    assert {line.split()[1] for _, line in COMMANDS} >= {"fit", "compare", "reduce", "verify", "shear", "sweep"}


@pytest.mark.parametrize("source, line", COMMANDS, ids=[f"{s}: {l[:60]}" for s, l in COMMANDS])
def test_a_documented_command_parses_under_the_current_names(source, line, capsys):
    argv = shlex.split(line)[1:]
    if "--law-module" in argv:  # its laws exist once the file runs (cohesive.cli.main): check the rest
        from rheology.laws import LAWS

        argv = [a if k == 0 or argv[k - 1] != "--law" or a in LAWS else "macaulay" for k, a in enumerate(argv)]
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:
        pytest.fail(f"{source}: `{line}` is refused: {capsys.readouterr().err.strip()} (status {exc.code})")
    old = [name for name in DEPRECATED if getattr(args, name, None) is not None]
    assert not old, f"{source}: `{line}` uses a deprecated option ({old})"


def test_the_example_reductions_give_the_numbers_their_notes_state(tmp_path, capsys, monkeypatch):
    notes = (ROOT / "examples" / "lammps" / "PROVENANCE.md").read_text()
    stated = re.search(r"both give mu = (\S+) \+- (\S+), phi = (\S+) \+- (\S+)", notes).groups()
    monkeypatch.chdir(ROOT)
    for _, line in COMMANDS:
        if line.startswith("cohesive reduce examples/lammps/runs/I0.07/"):
            argv = shlex.split(line)[1:]
            argv[argv.index("--save") + 1] = str(tmp_path / "row.csv")
            assert main(argv) == 0
            out = capsys.readouterr().out
            assert f"mu = {stated[0]} +- {stated[1]}, phi = {stated[2]} +- {stated[3]}" in out, out
