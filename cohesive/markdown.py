"""The Markdown table every report writes (verify's, the banding study's, the dataset's, the adhesion
report, the Kolmogorov-profile comparison)."""
from __future__ import annotations

import pandas as pd


def markdown_table(frame: pd.DataFrame, floatfmt: str = ".4g", *, empty: str | None = None) -> str:
    """A pipe table of `frame`'s columns and rows, floats written with `floatfmt`, without a final newline.

    Parameters
    ----------
    frame : pandas.DataFrame
        The rows to show, under their column names (the index is not shown).
    floatfmt : str
        The format of every float cell (other cells are written with ``str``).
    empty : str, optional
        What to write instead of a header with no rows when `frame` has none (default: the header).

    Returns
    -------
    str
        The header line, the separator line and one line per row.
    """
    if frame.empty and empty is not None:
        return empty
    columns = list(frame.columns)
    lines = ["| " + " | ".join(map(str, columns)) + " |", "|" + "---|" * len(columns)]
    for row in frame.itertuples(index=False):
        lines.append("| " + " | ".join(format(v, floatfmt) if isinstance(v, float) else str(v) for v in row) + " |")
    return "\n".join(lines)


__all__ = ["markdown_table"]
