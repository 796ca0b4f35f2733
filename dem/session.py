"""The sessions of a run: its start and each resumption, with the code each ran on.

Every session appends one entry to ``progress["sessions"]`` (kept in the checkpoint, and copied into
result.json as ``run.sessions``):

    {"session": 2, "commit": "4eeca42...", "dirty": true, "diff": "session-2.diff", "version": "0.1.0",
     "host": "node12", "threads": 1, "started": "2026-12-15T13:54:17+00:00", "wall_time_s": 812.4,
     "steps": 120000}

``wall_time_s`` and ``steps`` are those of the session alone, updated at each checkpoint.  When the source
tree is dirty (rheology.provenance.SourceTree: tracked changes or untracked files git does not ignore,
outside the run's own folder) its diff is stored beside the checkpoint as ``session-<n>.diff``, so the run
can be rebuilt.  Refusing to run from a dirty tree is the command line's business (``--allow-dirty``);
the library records and never refuses.
"""
from __future__ import annotations

import datetime
import socket
from pathlib import Path

import rheology
from rheology.provenance import atomic_write_text, source_tree


def open_session(number: int, *, out=None, threads=1, exclude=()) -> dict:
    """The entry of session `number` (1 for the start); writes its diff into `out` when the tree is dirty.

    Parameters
    ----------
    number : int
        The session's number, 1 for the start.
    out : str or pathlib.Path, optional
        The run folder: left out of the source tree's state, and where ``session-<n>.diff`` is written
        (None: no diff is taken).
    threads : int
        The Numba threads of the session.
    exclude : sequence of paths
        Further paths left out of the source tree's state.

    Returns
    -------
    dict
        The session entry (module docstring), wall_time_s and steps at 0.
    """
    tree = source_tree(exclude=(*([out] if out is not None else []), *exclude), with_diff=out is not None)
    entry = {"session": int(number), "commit": tree.commit, "dirty": tree.dirty, "diff": None,
             "version": rheology.__version__, "host": socket.gethostname(), "threads": int(threads),
             "started": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
             "wall_time_s": 0.0, "steps": 0}
    if tree.dirty and out is not None:
        name = f"session-{number}.diff"
        atomic_write_text(Path(out) / name, tree.diff_text(f"session {number} of the run in this folder, "
                                                             f"started {entry['started']}"))
        entry["diff"] = name
    return entry


def past_sessions(saved) -> list:
    """The session list of a checkpoint's progress; a progress that holds only the number of sessions
    gets one entry per session with what is unknown set to None.

    Parameters
    ----------
    saved : list of dict, int or None
        ``progress["sessions"]``: the entries, or a count of sessions.

    Returns
    -------
    list of dict
        One entry per past session (copies).
    """
    if isinstance(saved, list):
        return [dict(entry) for entry in saved]
    count = int(saved or 0)
    return [{"session": n + 1, "commit": None, "dirty": None, "diff": None, "version": None, "host": None,
             "threads": None, "started": None, "wall_time_s": None, "steps": None} for n in range(count)]
