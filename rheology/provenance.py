"""Where a result came from, and writing result files so that a reader never sees half of one.

Every result file of the toolkit carries a provenance record (package version, git commit, Python and
Numba versions, host, threads, time) and is written atomically: the bytes go to a temporary file in the
destination's own folder, are flushed and fsync'ed, and the temporary file is then renamed over the
destination with :func:`os.replace`, which POSIX makes atomic within one file system.  A process killed
mid-write leaves either the old file or the new one, plus at worst a stray ``.<name>.*.tmp``.
"""
from __future__ import annotations

import datetime
import io
import json
import logging
import math
import os
import platform
import socket
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _dist_version
from pathlib import Path

import numpy as np

from . import __version__
from .table import VALIDATED

logger = logging.getLogger(__name__)

# The packages whose versions decide a result: the DEM (numba), the fits (lmfit, scipy), the continuum
# predictions (scikit-fem, scipy), the tables (pandas, pyarrow) and the figures (matplotlib).
PACKAGES = ("numpy", "numba", "scipy", "lmfit", "scikit-fem", "pandas", "pyarrow", "matplotlib")


def file_mode() -> int:
    """The mode a new file gets under the process's umask (0o666 & ~umask): what ``open()`` would give.

    :func:`tempfile.mkstemp` creates files 0600 whatever the umask; the atomic writers set this mode on
    their temporary file so that a result is as readable as any file the user creates.  The umask is read
    from ``/proc/self/status`` where there is one (no change of process state), else by setting and
    restoring it.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("Umask:"):
                    return 0o666 & ~int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def _apply_mode(fd: int) -> None:
    try:
        os.fchmod(fd, file_mode())
    except (AttributeError, OSError):  # no fchmod (Windows) or a file system without modes
        logger.debug("could not set the mode of a new file; it keeps mkstemp's 0600")


def _named(exc: OSError, path) -> OSError:
    """The same OSError (errno, reason, subclass) naming `path` instead of a temporary file."""
    return OSError(exc.errno, exc.strerror, str(path)) if exc.errno is not None else exc


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write `data` to `path` atomically (temporary file in the same folder, fsync, os.replace).

    The file gets the mode the umask gives a new file (:func:`file_mode`), as ``open()`` would.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"cannot write {path}: folder {folder} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:  # read-only, full, over quota: named by the file meant, not the temporary one
        raise _named(exc, path) from None
    try:
        _apply_mode(fd)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise _named(exc, path) from None
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    _fsync_folder(folder)
    return path


def _fsync_folder(folder: Path) -> None:
    """Make the rename itself durable (a no-op where folders cannot be opened, as on Windows)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write_text(path, text: str) -> Path:
    """Write a UTF-8 text file atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def json_safe(value):
    """Convert numpy scalars and arrays, tuples and Paths into plain JSON types.

    A non-finite float raises ValueError naming where it sits: JSON has no NaN, and a result file must
    not hide one.
    """
    return _json_safe(value, "value")


def _json_safe(value, where):
    if isinstance(value, dict):
        return {str(k): _json_safe(v, f"{where}[{k!r}]") for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, np.ndarray):
        return _json_safe(value.tolist(), where)
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(float(value)):
            raise ValueError(f"{where} = {float(value)} is not finite; a result file must hold finite numbers")
        return float(value)
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, str):
        return value
    raise ValueError(f"{where} of type {type(value).__name__} cannot be written to JSON")


FIGURE_DPI = 200  # PNG resolution: sharp at a journal's column width


def atomic_write_figure(path, fig, *, dpi: int = FIGURE_DPI, tight: bool = True, close: bool = True) -> Path:
    """Render a matplotlib figure in the format of `path`'s suffix (png, pdf, svg, ...) and write it
    atomically; close the figure unless `close` is False (to save it again in another format)."""
    import matplotlib.pyplot as plt

    path = Path(path)
    buffer = io.BytesIO()
    try:
        fig.savefig(buffer, format=path.suffix.lstrip(".") or "png", dpi=dpi,
                    bbox_inches="tight" if tight else None, metadata=_figure_metadata(path.suffix))
    finally:
        if close:
            plt.close(fig)
    return atomic_write_bytes(path, buffer.getvalue())


def save_figure(fig, path, formats=("png",)) -> list[Path]:
    """Write `fig` as `path` in each of `formats` (the suffix replaced: png, pdf, svg), atomically, and close
    it; returns the paths written.  The library's plot functions return figures; callers save with this."""
    import matplotlib.pyplot as plt

    path = Path(path)
    written = []
    try:
        for fmt in dict.fromkeys(formats or ("png",)):
            written.append(atomic_write_figure(path.with_suffix(f".{fmt}"), fig, close=False))
    finally:
        plt.close(fig)
    return written


def _figure_metadata(suffix: str) -> dict | None:
    """Reproducible files: no creation date in PDF and SVG (matplotlib writes one by default)."""
    if suffix == ".pdf":
        return {"CreationDate": None, "Creator": f"cohesive-rheology {__version__}"}
    if suffix == ".svg":
        return {"Date": None, "Creator": f"cohesive-rheology {__version__}"}
    return None


def json_text(obj) -> str:
    """`obj` made JSON-safe (:func:`json_safe`) as indented JSON text, as :func:`atomic_write_json` writes it."""
    return json.dumps(json_safe(obj), indent=2, allow_nan=False) + "\n"


def parquet_bytes(frame) -> bytes:
    """A pandas DataFrame as Parquet bytes (pyarrow, index not stored); its attrs are stored, less the mark of
    :func:`rheology.table.validate_table` (a property of the frame in memory, checked again when read)."""
    if VALIDATED in frame.attrs:
        frame = frame.copy(deep=False)
        frame.attrs = {k: v for k, v in frame.attrs.items() if k != VALIDATED}
    buffer = io.BytesIO()
    frame.to_parquet(buffer, engine="pyarrow", index=False)
    return buffer.getvalue()


def csv_text(frame) -> str:
    """A pandas DataFrame as CSV text (no index, full float precision)."""
    return frame.to_csv(index=False, float_format="%.17g")


def atomic_write_json(path, obj) -> Path:
    """Write `obj` (made JSON-safe by :func:`json_safe`) as indented JSON, atomically."""
    return atomic_write_text(path, json_text(obj))


def atomic_write_parquet(path, frame) -> Path:
    """Write a pandas DataFrame as Parquet (pyarrow), atomically; the index is not stored."""
    return atomic_write_bytes(path, parquet_bytes(frame))


def atomic_write_csv(path, frame) -> Path:
    """Write a pandas DataFrame as CSV (no index, full float precision), atomically."""
    return atomic_write_text(path, csv_text(frame))


@dataclass(frozen=True)
class SourceTree:
    """The git state of the code that runs.

    Dirty means tracked files differ from HEAD or untracked files that git does not ignore exist, outside
    the excluded folders (a run's own output folder); ignored files (virtual environments, ``out/``) never
    count.
    """

    commit: str | None  # HEAD; None outside a git work tree or without git
    dirty: bool | None  # None when unknown
    changes: tuple[str, ...] = ()  # `git status --porcelain` lines (paths relative to the tree's top)
    diff: str = ""  # `git diff HEAD --binary` of the tracked changes
    untracked: tuple[str, ...] = ()  # untracked, not ignored files (their content is not in `diff`)

    def summary(self, most=3) -> str:
        """The first changed paths, for a one-line message: 'dem/run.py, notes.txt and 4 more'."""
        paths = [line[3:] for line in self.changes]
        shown = ", ".join(paths[:most])
        return shown + (f" and {len(paths) - most} more" if len(paths) > most else "")

    def diff_text(self, title) -> str:
        """The diff as a file that ``git apply`` reads (it skips the leading comment lines)."""
        head = [f"# {title}", f"# commit {self.commit}; rebuild the tree with: git checkout {self.commit} && "
                              f"git apply THIS_FILE",
                f"# untracked files, not in this diff: {', '.join(self.untracked) or 'none'}", ""]
        return "\n".join(head) + "\n" + self.diff


GIT_TIMEOUT_S = 30


def _git(args, cwd):
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=GIT_TIMEOUT_S)


def _pathspec(top: Path, exclude) -> list[str]:
    """`-- . :(exclude)REL ...` for the excluded folders that lie inside the tree `top`."""
    spec = ["--", "."]
    top = Path(os.path.realpath(top))
    for folder in exclude:
        relative = Path(os.path.relpath(os.path.realpath(folder), top))
        if relative.parts and relative.parts[0] != ".." and str(relative) != ".":
            spec.append(f":(exclude){relative.as_posix()}")
    return spec


def source_tree(folder=None, *, exclude=(), with_diff=True) -> SourceTree:
    """The :class:`SourceTree` of the git work tree holding `folder` (default: this package's code).

    Changes under the folders in `exclude` are left out, so that a run writing into the repository (a
    campaign in ``data/dem``) does not make its own tree dirty.  Outside git: SourceTree(None, None).
    """
    folder = Path(folder) if folder is not None else Path(__file__).resolve().parent
    try:
        top = _git(["rev-parse", "--show-toplevel"], folder)
        if top.returncode != 0:
            return SourceTree(None, None)
        top = Path(top.stdout.strip())
        head = _git(["rev-parse", "HEAD"], top)
        if head.returncode != 0:
            return SourceTree(None, None)
        spec = _pathspec(top, exclude)
        status = _git(["status", "--porcelain", "--untracked-files=all", *spec], top)
        if status.returncode != 0:
            return SourceTree(head.stdout.strip(), None)
        changes = tuple(line for line in status.stdout.splitlines() if line.strip())
        diff, untracked = "", ()
        if changes and with_diff:
            diff = _git(["diff", "HEAD", "--binary", *spec], top).stdout
            untracked = tuple(_git(["ls-files", "--others", "--exclude-standard", *spec], top).stdout.split("\n"))
            untracked = tuple(name for name in untracked if name)
    except (OSError, subprocess.SubprocessError):
        return SourceTree(None, None)
    return SourceTree(head.stdout.strip(), bool(changes), changes, diff, untracked)


def git_commit(folder=None, *, exclude=()):
    """(commit hash, dirty flag) of the git work tree holding `folder` (default: this package), or
    (None, None) when there is none or git is not installed (:func:`source_tree`; changes under the
    folders of `exclude` do not count)."""
    tree = source_tree(folder, exclude=exclude, with_diff=False)
    return tree.commit, tree.dirty


def _installed_version(name):
    try:
        return _dist_version(name)
    except PackageNotFoundError:
        return None


def provenance(*, seed=None, threads=None, wall_time_s=None, exclude=()) -> dict:
    """The provenance record of a result: what produced it, where and when.

    Keys: package, version (``rheology.__version__``), git_commit, git_dirty, python, then the version of
    every package that shapes a result (:data:`PACKAGES`: numpy, numba, scipy, lmfit, scikit-fem,
    pandas, pyarrow, matplotlib; None where one is not installed), host, platform, threads, seed,
    wall_time_s, time_utc (ISO 8601).  `threads` is the number of threads the computation used, given by
    the caller (this package does not import Numba).  Changes under the folders of `exclude` (the
    output folder of the result itself, a campaign being re-analysed) do not make the tree dirty.
    """
    commit, dirty = git_commit(exclude=exclude)
    return {
        "package": "cohesive-rheology",
        "version": __version__,
        "git_commit": commit,
        "git_dirty": dirty,
        "python": sys.version.split()[0],
        **{name: _installed_version(name) for name in PACKAGES},
        "host": socket.gethostname(),
        "platform": platform.platform(),
        "threads": None if threads is None else int(threads),
        "seed": None if seed is None else int(seed),
        "wall_time_s": None if wall_time_s is None else float(wall_time_s),
        "time_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
