"""Time series of a run from another code, as a DataFrame with one row per sample and what the file says
about itself (`Series.meta`).

Formats (`read_series(path, format=None)`; without a format it is told from the name and first lines):

==============  ==============================================================================
``lammps-log``  a LAMMPS log file (log.lammps): its thermo output, read by the `lammps-logfile`
                package; a column ``run`` numbers the thermo sections (one per `run` command) from 0,
                and a row repeated where one run ends and the next starts is kept once.  The meta
                holds the LAMMPS version, the `units` and `dimension` commands echoed in the log, the
                variables (`log_variables`: equal- and index-style definitions, comments allowed,
                and the values LAMMPS substituted for ``${name}``, so variables given on the
                command line with ``-var`` are found wherever the deck uses them), the shear rate
                of ``fix deform ... xy erate R`` as echoed, the files of ``fix ave/time ... file``
                and each run's loop time, steps and atoms (its throughput)
``ave-time``    a file written by LAMMPS's ``fix ave/time ... file`` in scalar mode (one line per
                output step; its column names from the second comment line)
``csv``         a CSV file with a header line (MercuryDPM's .data files converted, LIGGGHTS, your own)
``parquet``     a Parquet file (this project's timeseries.parquet, for one)
==============  ==============================================================================

Errors are one line (ValueError naming the file and what is wrong), as everywhere in the toolkit.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import pandas as pd

from rheology.domain import DataError

FORMATS = ("lammps-log", "ave-time", "csv", "parquet")

_VERSION = re.compile(r"^LAMMPS \((.+)\)\s*$")
_UNITS = re.compile(r"^\s*units\s+(\S+)")
_DIMENSION = re.compile(r"^\s*dimension\s+(\S+)")
_DEFINITION = re.compile(r"^\s*variable\s+(\w+)\s+(equal|index)\s+(\S+)")
_ERATE = re.compile(r"^\s*fix\s+\S+\s+\S+\s+deform\s+\S+\s+(?:.*\s)?xy\s+erate\s+(\S+)")
_AVE_TIME = re.compile(r"^\s*fix\s+\S+\s+\S+\s+ave/time\s.*\sfile\s+(\S+)")
_REFERENCE = re.compile(r"\$\{(\w+)\}|\$([A-Za-z])(?![\w({])|\$\((.*?)\)")
_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs? for (\d+) steps with (\d+) atoms")


@dataclass
class Series:
    """A run's samples and what its file says about itself.

    Attributes
    ----------
    frame : pandas.DataFrame
        One row per sample, under the file's own column names.
    format : str
        One of `FORMATS`.
    path : pathlib.Path
        The file read.
    meta : dict
        What the file says about itself: the reader, and for a LAMMPS log its version, units, dimension,
        variables, shear rates, ave/time files and loops.
    """

    frame: pd.DataFrame  # one row per sample, the file's own column names
    format: str  # one of FORMATS
    path: Path
    meta: dict = field(default_factory=dict)  # reader, version, units, dimension, loops (LAMMPS)


def detect_format(path) -> str:
    """The format of `path` from its suffix, then from its first lines.

    Parameters
    ----------
    path : path-like
        The time-series file.

    Returns
    -------
    str
        One of `FORMATS`.

    Raises
    ------
    DataError
        Neither the name nor the first five lines tell the format.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".parquet", ".pq"):
        return "parquet"
    if suffix == ".csv":
        return "csv"
    with open(path, "r", errors="replace") as handle:
        head = [handle.readline() for _ in range(5)]
    if head[0].startswith("# Time-averaged data"):
        return "ave-time"
    if any(_VERSION.match(line) for line in head) or path.name.startswith("log."):
        return "lammps-log"
    raise DataError(f"{path}: cannot tell the format from its name or first lines; give one of "
                     f"{', '.join(FORMATS)} (--format, or `format` in the map)")


def read_series(path, format=None) -> Series:
    """Read one run's time series (see the module docstring for the formats).

    Parameters
    ----------
    path : path-like
        The time-series file.
    format : str, optional
        One of `FORMATS`; default: told from the file (:func:`detect_format`).

    Returns
    -------
    Series

    Raises
    ------
    FileNotFoundError
        No file at `path`.
    DataError
        An unknown format, a file that cannot be read as its format, or one without samples.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"time series file not found: {path}")
    format = format or detect_format(path)
    if format not in FORMATS:
        raise DataError(f"format = {format!r} is unknown; allowed: {', '.join(FORMATS)}")
    readers = {"lammps-log": read_lammps_log, "ave-time": read_ave_time,
               "csv": lambda p: _read_table(p, "csv"), "parquet": lambda p: _read_table(p, "parquet")}
    series = readers[format](path)
    if series.frame.empty:
        raise DataError(f"{path}: no samples found in the {format} file")
    return series


def _read_table(path, format) -> Series:
    try:
        frame = pd.read_parquet(path) if format == "parquet" else pd.read_csv(path)
    except Exception as exc:  # a corrupt file: say which and why, in one line
        raise DataError(f"{path}: cannot be read as {format}: {exc}") from exc
    return Series(frame, format, path, {"reader": f"pandas {pd.__version__}"})


def read_lammps_log(path) -> Series:
    """The thermo output of a LAMMPS log (lammps_logfile.read_log) and the log's own facts.

    Parameters
    ----------
    path : path-like
        The log file (log.lammps).

    Returns
    -------
    Series
        Its frame has a column ``run`` (the thermo section, from 0), a row repeated between two runs kept
        once; its meta as the module docstring lists.

    Raises
    ------
    DataError
        No thermo output, a `dimension` other than 2 or 3, or lammps-logfile is not installed.
    """
    try:
        from lammps_logfile import read_log
    except ImportError as exc:  # a declared dependency; only a broken install gets here
        raise DataError("reading LAMMPS logs needs the lammps-logfile package: pip install lammps-logfile") from exc
    text = Path(path).read_text(errors="replace").splitlines()
    meta = {"reader": f"lammps-logfile {_package_version('lammps-logfile')}", "loops": [],
            "variables": log_variables(text)}
    for line in text:
        line = _uncommented(line)
        if m := _ERATE.match(line):
            if _is_number(m.group(1)):  # the echo after substitution (the raw line may hold ${gd})
                meta.setdefault("erates", []).append(float(m.group(1)))
        elif (m := _AVE_TIME.match(line)) and "$" not in m.group(1):
            meta.setdefault("ave_time_files", []).append(m.group(1))
        elif (m := _VERSION.match(line)) and "lammps_version" not in meta:
            meta["lammps_version"] = m.group(1)
        elif (m := _UNITS.match(line)) and "units" not in meta:
            meta["units"] = m.group(1)
        elif (m := _DIMENSION.match(line)) and "dimension" not in meta:
            meta["dimension"] = _dimension(path, m.group(1))
        elif m := _LOOP.match(line):
            seconds, procs, steps, atoms = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
            meta["loops"].append({"seconds": seconds, "procs": procs, "steps": steps, "atoms": atoms,
                                  "particle_steps_per_s": atoms * steps / seconds if seconds > 0 else None})
    frame = read_log(str(path))
    if frame.empty:
        raise DataError(f"{path}: no thermo output found in the LAMMPS log (is it a log of a run?)")
    frame = frame.rename(columns={"run_num": "run"})
    if "Step" in frame.columns:  # the last row of a run is printed again as the first of the next
        repeated = (frame["Step"].diff() == 0) & (frame["run"].diff() != 0)
        frame = frame[~repeated].reset_index(drop=True)
    return Series(frame, "lammps-log", Path(path), meta)


def _uncommented(line):
    """The line without its trailing comment ('#' outside quotes, as LAMMPS strips it)."""
    quote = None
    for i, ch in enumerate(line):
        if ch in "\"'" and quote in (None, ch):
            quote = None if quote else ch
        elif ch == "#" and quote is None:
            return line[:i].rstrip()
    return line.rstrip()


def substituted_values(raw: str, echoed: str) -> dict:
    """The variables LAMMPS substituted into `raw` to give `echoed`, the line it echoes next (it echoes a
    line as read, then again after each substitution of ``${name}`` or ``$x``).

    Parameters
    ----------
    raw : str
        A line of the log holding references (``${name}``, ``$x``, ``$(...)``).
    echoed : str
        The next line of the log.

    Returns
    -------
    dict
        ``name -> float`` of each reference whose substituted text is a number; empty when the two lines
        do not match token for token or `raw` holds no reference.
    """
    a, b = _uncommented(raw).split(), _uncommented(echoed).split()
    if len(a) != len(b) or "$" not in raw:
        return {}
    found = {}
    for token, value in zip(a, b):
        if "$" not in token or token == value:
            continue
        names, pattern, last = [], "", 0
        for m in _REFERENCE.finditer(token):
            pattern += re.escape(token[last:m.start()])
            if m.group(3) is not None:  # an immediate $(...) expression: any text
                pattern += r".*?"
            elif m.group(1) or m.group(2):
                names.append(m.group(1) or m.group(2))
                pattern += r"([-+0-9.eE]+)"
            last = m.end()
        pattern += re.escape(token[last:])
        m = re.fullmatch(pattern, value)
        if m is None:  # the echoed token keeps a reference that a later echo substitutes
            continue
        for name, text in zip(names, m.groups()):
            if _is_number(text):
                found[name] = float(text)
    return found


def log_variables(lines) -> dict:
    """The numeric LAMMPS variables of a log, in the order LAMMPS defines them.

    - ``variable NAME equal NUMBER`` (comments allowed; an echo after substitution counts): the last wins;
    - ``variable NAME index NUMBER ...``: the first value, unless NAME is already known (LAMMPS ignores an
      index definition of a variable given on the command line with ``-var``);
    - a value substituted for ``${NAME}`` (or ``$x``) in an echoed line: what LAMMPS actually used, which
      finds variables given with ``-var`` (the log never shows the command line) and overrides an index
      definition that the command line replaced.

    Parameters
    ----------
    lines : iterable of str
        The lines of the log.

    Returns
    -------
    dict
        ``name -> float``, in the order LAMMPS defines them.
    """
    lines = list(lines)
    out, index_only = {}, set()
    for i, line in enumerate(lines):
        if m := _DEFINITION.match(_uncommented(line)):
            name, style, value = m.groups()
            if _is_number(value):
                if style == "equal":
                    out[name] = float(value)
                    index_only.discard(name)
                elif name not in out:
                    out[name] = float(value)
                    index_only.add(name)
        if i + 1 < len(lines) and "$" in line:
            for name, value in substituted_values(line, lines[i + 1]).items():
                out[name] = value
                index_only.discard(name)
    return out


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def _dimension(path, word):
    if word not in ("2", "3"):
        raise DataError(f"{path}: the log's `dimension {word}` is not 2 or 3")
    return int(word)


def read_ave_time(path) -> Series:
    """A `fix ave/time ... file` output in scalar mode: '# TimeStep name ...' then one line per output.

    Parameters
    ----------
    path : path-like
        The file.

    Returns
    -------
    Series
        Its frame has the columns TimeStep and the names of the second comment line.

    Raises
    ------
    DataError
        Not a fix ave/time file, one in vector mode, or a column that holds non-numbers.
    """
    with open(path, "r", errors="replace") as handle:
        comments = []
        for line in handle:
            if not line.startswith("#"):
                break
            comments.append(line[1:].split())
    if len(comments) < 2 or not comments[1] or comments[1][0] != "TimeStep":
        raise DataError(f"{path}: not a fix ave/time file (its second line should be '# TimeStep <names>')")
    names = comments[1]
    if len(comments) > 2 or names[1:2] == ["Number-of-rows"]:
        raise DataError(f"{path}: a fix ave/time file in vector mode (blocks of rows); only scalar mode "
                         f"(one line per output step) is read: write the values as scalars")
    try:
        frame = pd.read_csv(path, sep=r"\s+", comment="#", header=None, names=names)
    except Exception as exc:
        raise DataError(f"{path}: cannot be read as a fix ave/time file: {exc}") from exc
    bad = [c for c in names if not pd.api.types.is_numeric_dtype(frame[c])]
    if bad:
        raise DataError(f"{path}: column(s) {bad} of the fix ave/time file hold non-numbers")
    return Series(frame, "ave-time", Path(path), {"reader": "cohesive.reduce.readers.read_ave_time"})


def _package_version(name):
    try:
        return version(name)
    except PackageNotFoundError:
        return "unknown"
