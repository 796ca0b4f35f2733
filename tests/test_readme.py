"""The README's Python snippets run as written, from a folder that is not the repository (the shipped data
are found through `cohesive.data.path`)."""
import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
RUNNABLE = [b for b in BLOCKS if "dask_jobqueue" not in b]  # that one needs a SLURM or PBS cluster


def test_the_readme_has_runnable_snippets():
    assert len(RUNNABLE) >= 2


@pytest.mark.parametrize("index", range(len(RUNNABLE)))
def test_readme_snippet_runs(index, monkeypatch, capsys, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.chdir(tmp_path)  # any folder: no path of the snippet may be relative to the repository
    exec(compile(RUNNABLE[index], f"README.md python block {index}", "exec"), {"__name__": "readme"})
    plt.close("all")
    assert capsys.readouterr().out.strip()  # each snippet prints what it computed
