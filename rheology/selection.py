"""Which rows of a table a law is fitted to, and how rows group into series.

A local friction law mu(I, C, K) is a statement about steady, homogeneous flows: a run whose mu has no
steady window measures nothing, and a banded flow (ESI section 1: Delta v > 0.15) is not a local
measurement of mu(I).  :func:`select_rows` keeps the rows that are both, from the table's `steady_mu`
column (mu's own stationarity: a row whose phi or H still creeps measures mu all the same; a table
without it falls back on `steady`) and its `homogeneous` column (falling back on `delta_v` <= 0.15 where
there is no `homogeneous` column), and returns the others with the reason each was dropped.  The command line (`cohesive
fit`, `compare`, `verify`) calls it by
default; the library functions take the table as given.  Rows of a Kolmogorov flow (a column `body_force`
not 0: a stress that varies across the cell, dem.kolmogorov) are never fitted: they test a law, they do not
measure it.

A *series* is one flow curve: the runs at one imposed (C, K), i.e. the columns C_imposed, K_imposed where
the table has them, else C and K rounded to 3 significant figures.  Cross-validation holds out whole series
and the robustness analysis leaves one out at a time.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .homogeneity import HOMOGENEOUS_DELTA_V
from .table import forced_rows

UNSTEADY = "unsteady (steady = False)"
UNSTEADY_MU = "mu unsteady (steady_mu = False)"
BANDED = "banded (homogeneous = False)"
BANDED_DELTA_V = f"banded (delta_v > {HOMOGENEOUS_DELTA_V})"
FORCED = "Kolmogorov flow (body_force != 0): not a plane-shear measurement"


def _flags(column: pd.Series) -> np.ndarray:
    """A boolean column as bools; strings 'true'/'1' (any case) are True, as a CSV may carry them."""
    if column.dtype == bool:
        return column.to_numpy()
    return column.astype(str).str.strip().str.lower().isin(("true", "1", "1.0")).to_numpy()


STEADY_QUANTITIES = ("mu", "phi", "H", "banding")  # the per-quantity flags steady_<quantity> of dem.result


def steady_in(table: pd.DataFrame, quantity: str) -> np.ndarray:
    """Per row, whether `quantity` is steady: the column ``steady_<quantity>`` where the table has it, else
    ``steady`` (a table without per-quantity flags), else True (a table that makes no claim).

    A row whose phi or H still creeps measures mu all the same (module docstring), so an analysis of mu
    asks ``steady_in(table, "mu")``, one of phi ``steady_in(table, "phi")``.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows with optional columns ``steady_mu``, ``steady_phi``, ``steady_H``, ``steady_banding``, ``steady``.
    quantity : str
        One of :data:`STEADY_QUANTITIES`.

    Returns
    -------
    numpy.ndarray of bool, shape (len(table),)

    Raises
    ------
    ValueError
        For a quantity not in :data:`STEADY_QUANTITIES`.

    Examples
    --------
    >>> rows = pd.DataFrame({"steady": [False, True], "steady_mu": [True, True], "steady_phi": [False, True]})
    >>> steady_in(rows, "mu").tolist(), steady_in(rows, "phi").tolist(), steady_in(rows, "H").tolist()
    ([True, True], [False, True], [False, True])
    """
    if quantity not in STEADY_QUANTITIES:
        raise ValueError(f"quantity = {quantity!r}: allowed: {', '.join(STEADY_QUANTITIES)}")
    for column in (f"steady_{quantity}", "steady"):
        if column in table.columns:
            return _flags(table[column])
    return np.ones(len(table), dtype=bool)


def select_rows(table: pd.DataFrame, *, steady: bool = True,
                homogeneous: bool = True) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(kept, dropped): the rows whose mu is steady (when `steady`: column steady_mu, else steady) and
    homogeneous (when `homogeneous`), and the others with a column `reason` (the first that applies:
    forced, unsteady, banded).  Rows with a body force (column ``body_force`` != 0) are always dropped.

    A table without the columns keeps every row: it makes no claim that any row is unsteady or banded.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows with optional columns ``steady_mu`` (or ``steady``), ``homogeneous`` or ``delta_v``.
    steady : bool
        Drop the rows with steady_mu = False (steady = False where the table has no steady_mu).
    homogeneous : bool
        Drop the banded rows (homogeneous = False, else delta_v > 0.15).

    Returns
    -------
    kept : pandas.DataFrame
        The rows to fit, re-indexed.
    dropped : pandas.DataFrame
        The others, with a column ``reason``.
    """
    reason = np.full(len(table), "", dtype=object)
    if steady:  # a table without the flags makes no claim: steady_in is True on every row
        reason[~steady_in(table, "mu")] = UNSTEADY_MU if "steady_mu" in table.columns else UNSTEADY
    reason[forced_rows(table)] = FORCED
    if homogeneous:
        if "homogeneous" in table.columns:
            banded, label = ~_flags(table["homogeneous"]), BANDED
        elif "delta_v" in table.columns:
            banded, label = table["delta_v"].to_numpy(float) > HOMOGENEOUS_DELTA_V, BANDED_DELTA_V
        else:
            banded, label = np.zeros(len(table), bool), ""
        free = (reason == "") & banded
        if "banding_class" in table.columns and "homogeneous" in table.columns:  # say which class
            classes = table["banding_class"].astype(str).to_numpy()
            reason[free] = [f"not homogeneous (banding class {c})" for c in classes[free]]
        else:
            reason[free] = label
    keep = reason == ""
    kept = table[keep].reset_index(drop=True)
    dropped = table[~keep].assign(reason=reason[~keep]).reset_index(drop=True)
    return kept, dropped


def describe_dropped(dropped: pd.DataFrame, total: int) -> str:
    """'kept 37 of 73 rows; dropped 9 unsteady (steady = False), 27 banded (homogeneous = False)'."""
    if dropped.empty:
        return f"kept all {total} rows"
    counts = dropped["reason"].value_counts()
    parts = ", ".join(f"{n} {reason}" for reason, n in counts.items())
    return f"kept {total - len(dropped)} of {total} rows; dropped {parts}"


def _rounded(values, digits=3) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    out = np.zeros_like(values)
    nonzero = values != 0
    scale = 10.0 ** (digits - 1 - np.floor(np.log10(np.abs(values[nonzero]))))
    out[nonzero] = np.round(values[nonzero] * scale) / scale
    return out


def imposed(table: pd.DataFrame, name: str) -> np.ndarray:
    """The imposed value of `name` (I, C or K) per row: column `<name>_imposed` where present, else the
    column itself rounded to 3 significant figures (the imposed number up to the pressure's fluctuation)."""
    column = f"{name}_imposed"
    if column in table.columns:
        return table[column].to_numpy(float)
    return _rounded(table[name].to_numpy(float))


def series_keys(table: pd.DataFrame) -> np.ndarray:
    """One label per row naming its series, e.g. 'C=10, K=0.001'."""
    C, K = imposed(table, "C"), imposed(table, "K")
    return np.array([f"C={c:g}, K={k:g}" for c, k in zip(C, K)], dtype=object)


def run_ids(table: pd.DataFrame) -> np.ndarray:
    """An identifier per row that is equal for a row and its bootstrap copies: `run` where present, else
    the row's (I, C, K)."""
    if "run" in table.columns:
        return table["run"].astype(str).to_numpy()
    return np.array([f"{i:.6g}|{c:.6g}|{k:.6g}" for i, c, k in
                     zip(table["I"], table["C"], table["K"])], dtype=object)


def distinct_runs(table: pd.DataFrame) -> int:
    """How many different runs a table (or a bootstrap resample, with repeats) holds."""
    return len(set(run_ids(table)))


def main_softness(table: pd.DataFrame) -> float:
    """The most common imposed softness among the cohesive rows (all rows if none is cohesive); the
    smallest of equally common ones."""
    K = imposed(table, "K")
    C = table["C"].to_numpy(float)
    pool = K[C > 0] if (C > 0).any() else K
    values, counts = np.unique(pool, return_counts=True)
    return float(values[np.argmax(counts)])


__all__ = ["select_rows", "describe_dropped", "series_keys", "run_ids", "distinct_runs", "imposed",
           "main_softness", "UNSTEADY", "UNSTEADY_MU", "BANDED", "BANDED_DELTA_V"]
