"""The data shipped with cohesive-rheology, found from any folder.

    from cohesive.data import path
    table = load_table(path("synthetic_macaulay.csv"))      # data/synthetic_macaulay.csv
    dem = load_table(path("dem/table.parquet"))             # the default DEM dataset

`DATA` is the folder: the source tree's ``data/`` (an editable or development install, the way the
README installs), or the folder named by the environment variable ``COHESIVE_DATA``.
"""
from __future__ import annotations

import os
from pathlib import Path

DATA = Path(os.environ.get("COHESIVE_DATA") or Path(__file__).resolve().parents[1] / "data")


def path(name: str) -> Path:
    """The path of shipped data file `name` (relative to the data folder `DATA`).

    Parameters
    ----------
    name : str
        e.g. ``"synthetic_macaulay.csv"`` or ``"dem/table.parquet"``.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    FileNotFoundError
        `name` is not in the data folder (with what is there).
    """
    found = DATA / name
    if not found.exists():
        shipped = sorted(p.name for p in DATA.iterdir()) if DATA.is_dir() else []
        raise FileNotFoundError(f"shipped data {name!r} not found in {DATA} (COHESIVE_DATA or the source tree's "
                                f"data/); it holds: {shipped}")
    return found
