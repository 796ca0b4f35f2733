"""How to read a run from another code and what that run was: the map of `cohesive reduce`.

A map is a small TOML file (or the same keys on the command line, ``--col ROLE=EXPR`` and
``--set KEY=VALUE``)::

    format = "lammps-log"     # optional: lammps-log, ave-time, csv, parquet (else told from the file)
    runs = [2]                # LAMMPS logs: the thermo sections to keep, numbered from 0 (optional;
                              # on the command line --set runs=2, --set runs=1,2 or --set "runs=[1, 2]")
    manifest = "runs.csv"     # optional: a table of each file's own conditions (below)
    where = "Strain >= 3"     # optional: a pandas query on the file's columns (names in `backticks`
                              # where they are not identifiers, e.g. `c_ave[2]`)
    min_window = 5.0          # strain the steady window must span (default 5, as `cohesive shear`)
    assume_homogeneous = false  # true: declare the flows homogeneous (no velocity profile to test it)

    [columns]                 # role = a column name, "-name", or an expression of columns
    strain = "Strain"         # or time = "Time": strain = gdot (t - t_0)
    P = "Pyy"                 # normal stress on the shear plane, compression positive
    tau = "-Pxy"              # shear stress (LAMMPS's pressure tensor is compression positive)
    phi = "phi"               # optional: solid fraction (Gu's law)
    H = "Ly"                  # optional: cell height (monitored for the steady window)
    Z = "Z"                   # optional: coordination number

    [run]                     # plain numbers in `units`, strings with their units ("1 mm", "10 kPa"), or
                              # "${name}" (with units: "${name} 1/s"): a value read from each file, the
                              # LAMMPS variable `name` of a log (an equal- or index-style definition, or
                              # the value LAMMPS substituted for ${name}, which finds -var variables),
                              # or a column `name` constant over the selected samples (CSV, Parquet)
    units = "lj"              # lj (reduced, any consistent set), si, cgs, micro or nano (LAMMPS's)
    dimension = 2             # 2: stresses are forces per length, densities masses per area
    contact_law = "hookean"   # hookean (needs k), or hertz, dmt, jkr (need E_star, or E and nu)
    shear_rate = 0.07         # gdot; without it, a log's echoed `fix deform ... xy erate R` gives it
    pressure = 1.0            # imposed P0 (optional: the barostat test and I, C, K_imposed)
    k = 1000.0                # hookean normal stiffness (force per length)
    f0 = 0.0                  # cohesive (pull-off) force
    d = 1.0                   # mean grain diameter
    rho = 1.0                 # grain density
    e = 0.5                   # optional: restitution coefficient (gives alpha, Mandal's law)
    mu_p = 0.5                # optional: grain friction coefficient
    N = 2500                  # optional: number of grains

    [column_units]            # optional, not with units = "lj": units of the stress and time columns
    P = "kPa"                 # (default: those of the system, Pa, or N/m in 2D, for si)

The **manifest** (a CSV file, `manifest = "runs.csv"` in the map or ``--manifest runs.csv``) holds what
differs from file to file, for files that cannot carry it (a fix ave/time file has no variables), one row
per file::

    file,shear_rate,pressure,k
    runs/a/shear.avetime,0.02,1.0,1000
    runs/b/shear.avetime,0.07,1.0,1000

`file` is the path as given on the command line, or relative to the manifest's folder; the other columns
are [run] keys (and `runs`, `where`), and a non-empty cell overrides the map's value for that file.  A
reduced file that the manifest does not list, or a manifest column that is unknown, is an error.

Quantities are checked against their physical dimension (pint); one that does not fit raises a one-line
ValueError that names it, its units and what was expected.
"""
from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from rheology.domain import DataError
from rheology.numbers import CONTACT_LAWS, contact_modulus

TOP_KEYS = ("format", "runs", "where", "min_window", "assume_homogeneous", "manifest")
PER_FILE_KEYS = ("runs", "where")  # top keys a manifest row may override
SECTIONS = ("columns", "run", "column_units")
ROLES = ("strain", "time", "P", "tau", "phi", "H", "Z")
RUN_KEYS = ("units", "dimension", "contact_law", "shear_rate", "pressure", "k", "E_star", "E", "nu", "f0", "d",
            "rho", "e", "mu_p", "N")
# base units (length, mass, time) of each unit system; lj is reduced and takes plain numbers only
SYSTEMS = {"si": ("m", "kg", "s"), "cgs": ("cm", "g", "s"), "micro": ("um", "pg", "us"), "nano": ("nm", "ag", "ns")}
UNIT_SYSTEMS = ("lj",) + tuple(SYSTEMS)


def _dimension_of(key, dimension):
    """(length, mass, time) exponents, a description and the SI unit of quantity `key` in `dimension`."""
    stress = ((0, 1, -2), "a force per length (2D)", "N/m") if dimension == 2 else ((-1, 1, -2), "a stress", "Pa")
    return {
        "shear_rate": ((0, 0, -1), "a rate (1/time)", "1/s"),
        "pressure": stress, "P": stress, "tau": stress,
        "k": ((0, 1, -2), "a force per length", "N/m"),
        "E_star": ((-1, 1, -2), "a stress (modulus)", "Pa"), "E": ((-1, 1, -2), "a stress (modulus)", "Pa"),
        "f0": ((1, 1, -2), "a force", "N"),
        "d": ((1, 0, 0), "a length", "m"),
        "rho": ((-2, 1, 0), "a mass per area (2D)", "kg/m^2") if dimension == 2 else
               ((-3, 1, 0), "a mass per volume", "kg/m^3"),
        "time": ((0, 0, 1), "a time", "s"),
    }[key]


_REGISTRY = None


def _registry():
    global _REGISTRY
    if _REGISTRY is None:
        import pint
        _REGISTRY = pint.UnitRegistry()
    return _REGISTRY


def _system_unit(units, exponents):
    length, mass, time = SYSTEMS[units]
    a, b, c = exponents
    return f"{length}**{a} * {mass}**{b} * {time}**{c}"


def to_system(key, value, units, dimension, *, unit=None):
    """The magnitude of quantity `key` in the base units of system `units` (a plain number in lj).

    Parameters
    ----------
    key : str
        The quantity: a [run] key (shear_rate, pressure, k, E_star, E, f0, d, rho) or a column role (P, tau,
        time); it fixes the physical dimension expected.
    value : float or str
        A number (in the system's units, or in `unit` when given) or a string with its units ("10 kPa").
    units : str
        The system: one of `UNIT_SYSTEMS`.
    dimension : int
        2 or 3: in 2D a stress is a force per length and a density a mass per area.
    unit : str, optional
        The units of a plain-number `value` (a column's [column_units]).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        Units given with ``units = "lj"``, a value that is not a number or quantity, or units of another
        physical dimension than `key`'s.
    """
    if units == "lj":
        if isinstance(value, str) or unit is not None:
            raise ValueError(f"{key} = {value!r}{' ' + unit if unit else ''}: units that do not fit: units = 'lj' is a "
                             f"reduced system: give plain numbers (or set units = 'si' and keep the units)")
        return _number(key, value)
    exponents, what, si = _dimension_of(key, dimension)
    ureg = _registry()
    try:
        if isinstance(value, str):
            quantity = ureg.Quantity(value)
        else:
            quantity = ureg.Quantity(_number(key, value), unit or _system_unit(units, exponents))
    except ValueError:
        raise
    except Exception as exc:  # pint's UndefinedUnitError and parse errors: one line
        raise ValueError(f"{key} = {value!r}: cannot be read as a quantity with units ({exc})") from None
    expected = {"[length]": exponents[0], "[mass]": exponents[1], "[time]": exponents[2]}
    got = {k: v for k, v in dict(quantity.dimensionality).items() if v}
    if got != {k: v for k, v in expected.items() if v}:
        raise ValueError(f"{key} = {value!r}{' ' + unit if unit else ''}: units that do not fit: {key} is {what} "
                         f"({si} in SI), got {quantity.dimensionality}")
    return float(quantity.to(_system_unit(units, exponents)).magnitude)


def _number(key, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{key} = {value!r} is not a number")
    return float(value)


@dataclass(frozen=True)
class RunConditions:
    """What a run was, in the base units of its system: the inputs of rheology.numbers.dimensional_numbers.

    Attributes
    ----------
    units : str
        The unit system, one of `UNIT_SYSTEMS`.
    dimension : int
        2 or 3.
    contact_law : str
        One of rheology.numbers.CONTACT_LAWS.
    shear_rate : float
        gdot (> 0).
    d : float
        Mean grain diameter (> 0).
    rho : float
        Grain density (> 0; a mass per area in 2D).
    f0 : float
        Cohesive (pull-off) force (>= 0).
    k : float or None
        Normal stiffness of the hookean law (force per length); None for the other laws.
    E_star : float or None
        Contact modulus of hertz, dmt and jkr (given, or from E and nu); None for hookean.
    pressure : float or None
        Imposed P0; None: not pressure-controlled (no barostat test).
    e : float or None
        Restitution coefficient, if given.
    mu_p : float or None
        Grain friction coefficient, if given.
    N : int or None
        Number of grains, if given.
    given : dict
        The [run] values as the user wrote them (provenance).
    """

    units: str
    dimension: int
    contact_law: str
    shear_rate: float
    d: float
    rho: float
    f0: float = 0.0
    k: float | None = None  # hookean
    E_star: float | None = None  # hertz, dmt, jkr
    pressure: float | None = None  # imposed P0; None: not pressure-controlled (no barostat test)
    e: float | None = None
    mu_p: float | None = None
    N: int | None = None
    given: dict = field(default_factory=dict)  # the values as the user wrote them (provenance)


@dataclass(frozen=True)
class ReduceSpec:
    """A map: how to read the series (columns, selection) and what the run was (conditions).

    Attributes
    ----------
    columns : dict
        ``role -> expression`` (a column name, ``"-name"`` or an expression of columns).
    run : dict
        [run] as given; converted per file (:meth:`conditions`), once the file's units and dimension are known.
    column_units : dict
        ``role -> units`` of the P, tau and time columns.
    format : str or None
        One of cohesive.reduce.readers.FORMATS; None: told from each file.
    runs : tuple of int or None
        The thermo sections of a LAMMPS log to keep; None: all.
    where : str or None
        A pandas query on the file's columns.
    min_window : float
        Strain the steady window must span (>= 0).
    assume_homogeneous : bool
        The flows are declared homogeneous.
    manifest : dict
        ``resolved file path -> {key: value}`` of its manifest row (:func:`load_manifest`).
    """

    columns: dict  # role -> expression
    run: dict  # [run] as given (converted per file, after the file's own units and dimension are known)
    column_units: dict
    format: str | None = None
    runs: tuple | None = None
    where: str | None = None
    min_window: float = 5.0
    assume_homogeneous: bool = False
    manifest: dict = field(default_factory=dict)  # resolved file path -> {key: value} of its manifest row

    def for_file(self, path) -> "ReduceSpec":
        """The map with the manifest's row of `path` applied (its [run] values and `runs`, `where`).

        Parameters
        ----------
        path : path-like
            The file about to be reduced.

        Returns
        -------
        ReduceSpec
            This map itself when the manifest has no row for `path`; else a copy with the row applied and
            no manifest.
        """
        row = dict(self.manifest.get(_key(path), {}))
        if not row:
            return self
        run = {**self.run, **{k: v for k, v in row.items() if k in RUN_KEYS}}
        runs = _runs(row["runs"]) if "runs" in row else self.runs
        return ReduceSpec(self.columns, run, self.column_units, self.format, runs, row.get("where", self.where),
                          self.min_window, self.assume_homogeneous, {})

    def conditions(self, file_units=None, file_dimension=None, source="", lookup=None, defaults=None) -> RunConditions:
        """The run's conditions, with the file's own values for "${name}" (`lookup`) and for the keys the map
        leaves out (`defaults`, e.g. the shear rate of a log's fix deform), checked against what its file
        says (a LAMMPS log's units and dimension).

        Parameters
        ----------
        file_units : str, optional
            The units the file ran in (a LAMMPS log's `units`).
        file_dimension : int, optional
            The file's dimension (a LAMMPS log's `dimension`).
        source : str
            The file, for messages.
        lookup : callable, optional
            ``lookup(name) -> float or None`` for "${name}" (cohesive.reduce.reduce.file_value).
        defaults : dict, optional
            Values of keys the map leaves out.

        Returns
        -------
        RunConditions

        Raises
        ------
        DataError
            A "${name}" the file has no value of (:func:`resolve_references`).
        ValueError
            Conditions that are incomplete, out of range or do not fit the file (:func:`run_conditions`).
        """
        run = resolve_references({**(defaults or {}), **self.run}, lookup or (lambda name: None), source)
        return run_conditions(run, file_units=file_units, file_dimension=file_dimension, source=source)


def _key(path) -> str:
    return str(Path(path).resolve())


def _runs(value) -> tuple:
    """`runs` as a tuple of ints from a TOML list, an int, or text: "2", "1,2", "[1, 2]"."""
    if isinstance(value, str):
        items = [v for v in value.strip().strip("[]").replace(" ", "").split(",") if v]
    elif isinstance(value, (list, tuple)):
        items = list(value)
    else:
        items = [value]
    try:
        runs = tuple(int(v) if not isinstance(v, bool) and float(v) == int(float(v)) else None for v in items)
    except (TypeError, ValueError):
        runs = (None,)
    if not runs or None in runs:
        raise ValueError(f"runs = {value!r}: expected thermo section numbers, e.g. runs = [1] (TOML) or "
                         f"--set runs=1,2")
    return runs


def load_manifest(path) -> dict:
    """The rows of a manifest CSV (see the module docstring), by the file each names.

    Parameters
    ----------
    path : path-like
        The manifest: a header with a ``file`` column, one row per file.

    Returns
    -------
    dict
        ``resolved file path -> {key: value}`` of the row's non-empty cells (numbers parsed; runs and where
        kept as text).

    Raises
    ------
    FileNotFoundError
        No file at `path`.
    ValueError
        No ``file`` column or no row, an unknown column, a row without a file, or a file listed twice.
    """
    import csv

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"manifest file not found: {path}")
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    if not rows or "file" not in rows[0]:
        raise ValueError(f"{path}: a manifest needs a header line with a 'file' column and one row per file")
    bad = [k for k in rows[0] if k != "file" and k not in RUN_KEYS + PER_FILE_KEYS]
    if bad:
        raise ValueError(f"{path}: unknown manifest column(s) {bad}; allowed: file, "
                         f"{', '.join(RUN_KEYS + PER_FILE_KEYS)}")
    out = {}
    for number, row in enumerate(rows, start=2):
        name = (row.get("file") or "").strip()
        if not name:
            raise ValueError(f"{path}: line {number} has no file")
        target = Path(name) if Path(name).exists() else path.parent / name
        values = {k: (v.strip() if k in ("where", "runs") else _parse_value(v.strip()))
                  for k, v in row.items() if k != "file" and v is not None and v.strip()}
        if _key(target) in out:
            raise ValueError(f"{path}: {name} is listed twice")
        out[_key(target)] = values
    return out


def load_spec(path=None, *, columns=None, settings=None, manifest=None) -> ReduceSpec:
    """A map from a TOML file and/or command-line items, which override the file's.

    Parameters
    ----------
    path : path-like, optional
        The TOML map (see the module docstring).
    columns : iterable of str, optional
        ``ROLE=EXPR`` items (``--col``).
    settings : iterable of str, optional
        ``KEY=VALUE`` items (``--set``): top-level keys or [run] keys.
    manifest : path-like, optional
        A manifest CSV (``--manifest``), instead of the map's `manifest` (which is relative to the map).

    Returns
    -------
    ReduceSpec

    Raises
    ------
    FileNotFoundError
        The map or the manifest does not exist.
    ValueError
        A map that is not UTF-8 TOML, an unknown key, an item without ``=``, P or tau unmapped, neither strain
        nor time mapped, a bad `runs`, min_window < 0, or assume_homogeneous not true or false.
    """
    data = {}
    if path is not None:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"map file not found: {path}")
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except UnicodeDecodeError as exc:
            raise ValueError(f"{path}: not UTF-8 text (byte {exc.start}); a TOML map must be UTF-8") from None
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{path}: not valid TOML: {exc}") from None
    where = str(path) if path is not None else "the map"
    unknown = [k for k in data if k not in TOP_KEYS + SECTIONS]
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; allowed: {list(TOP_KEYS + SECTIONS)}")
    top = {k: data[k] for k in TOP_KEYS if k in data}
    cols = dict(data.get("columns", {}))
    run = dict(data.get("run", {}))
    column_units = dict(data.get("column_units", {}))
    for item in columns or ():
        role, expression = _item(item, "--col")
        cols[role] = expression
    for item in settings or ():
        key, value = _item(item, "--set")
        value = _parse_value(value)
        if key in TOP_KEYS:
            top[key] = _runs(value) if key == "runs" else value
        else:
            run[key] = value
    for name, table, allowed in (("columns", cols, ROLES), ("run", run, RUN_KEYS),
                                 ("column_units", column_units, ("P", "tau", "time"))):
        bad = [k for k in table if k not in allowed]
        if bad:
            raise ValueError(f"{where}: unknown {name} key(s) {bad}; allowed: {list(allowed)}")
    for role in ("P", "tau"):
        if role not in cols:
            raise ValueError(f"{where}: no column for {role!r}; map it in [columns] or with --col {role}=NAME")
    if "strain" not in cols and "time" not in cols:
        raise ValueError(f"{where}: neither 'strain' nor 'time' is mapped; map one (--col strain=NAME)")
    runs = top.get("runs")
    if runs is not None:
        runs = _runs(runs)
    manifest_path = manifest or top.get("manifest")
    if manifest_path is not None and manifest is None and path is not None:
        manifest_path = path.parent / manifest_path  # a map's manifest is relative to the map
    table = load_manifest(manifest_path) if manifest_path is not None else {}
    min_window = float(top.get("min_window", 5.0))
    if not min_window >= 0:
        raise ValueError(f"min_window = {min_window!r} is out of range; allowed: min_window >= 0")
    assume = top.get("assume_homogeneous", False)
    if not isinstance(assume, bool):
        raise ValueError(f"assume_homogeneous = {assume!r}: expected true or false")
    return ReduceSpec({k: str(v) for k, v in cols.items()}, run, {k: str(v) for k, v in column_units.items()},
                      top.get("format"), runs, top.get("where"), min_window, assume, table)


def _item(item, option):
    key, sep, value = item.partition("=")
    if not sep or not key.strip():
        raise ValueError(f"{option} {item!r}: expected KEY=VALUE")
    return key.strip(), value.strip()


def _parse_value(text):
    lowered = text.lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    try:
        number = float(text)
    except ValueError:
        return text
    return int(number) if number.is_integer() and "." not in text and "e" not in lowered else number


_REFERENCE = re.compile(r"^\$\{(\w+)\}\s*(.*)$")


def resolve_references(run: dict, lookup, source="") -> dict:
    """[run] with every "${name}" (optionally followed by units) replaced by `lookup(name)`, a number
    read from the file (None where the file has no such value).

    Parameters
    ----------
    run : dict
        The [run] values.
    lookup : callable
        ``lookup(name) -> float or None``.
    source : str
        The file, for the message.

    Returns
    -------
    dict
        `run` with each reference replaced by its number (a string "number units" where units follow).

    Raises
    ------
    DataError
        The file has no value of a referenced name.
    """
    out = {}
    for key, value in run.items():
        m = _REFERENCE.match(value) if isinstance(value, str) else None
        if m is None:
            out[key] = value
            continue
        number = lookup(m.group(1))
        if number is None:
            raise DataError(f"{source}: {key} = {value!r}: the file has no value '{m.group(1)}' (a LAMMPS "
                             f"variable defined or substituted in the log, or a column constant over the samples); "
                             f"give it per file in a manifest (--manifest) or for all files (--set {key}=VALUE)")
        out[key] = f"{number!r} {m.group(2)}" if m.group(2) else number
    return out


def run_conditions(run: dict, *, file_units=None, file_dimension=None, source="") -> RunConditions:
    """[run] -> RunConditions in the base units of the run's system, after checking the units.

    Parameters
    ----------
    run : dict
        The [run] values, references resolved.
    file_units : str, optional
        The units the file ran in; the map's must agree, and it is the default (else lj).
    file_dimension : int, optional
        The file's dimension; the map's must agree, and it is the default.
    source : str
        The file, for messages.

    Returns
    -------
    RunConditions

    Raises
    ------
    ValueError
        Unknown units or contact law, units or dimension that disagree with the file, a missing shear_rate,
        d or rho, a stiffness or modulus that does not fit the contact law, units that do not fit a quantity,
        or a value out of range (shear_rate, d, rho, k, E_star, pressure > 0; f0 >= 0; N a positive integer).
    """
    at = f"{source}: " if source else ""
    units = run.get("units", file_units or "lj")
    if units not in UNIT_SYSTEMS:
        raise ValueError(f"{at}units = {units!r} is unknown; allowed: {', '.join(UNIT_SYSTEMS)}")
    if file_units is not None and file_units != units:
        raise ValueError(f"{at}units that do not fit: the file ran in `units {file_units}` and the map says "
                         f"units = {units!r}; give the map the file's units")
    dimension = run.get("dimension", file_dimension)
    if dimension not in (2, 3):
        raise ValueError(f"{at}dimension = {dimension!r}: give dimension = 2 or 3 in [run] (2D or 3D code)")
    if file_dimension is not None and file_dimension != dimension:
        raise ValueError(f"{at}the file ran in `dimension {file_dimension}` and the map says dimension = {dimension}")
    law = run.get("contact_law", "hookean")
    if law not in CONTACT_LAWS:
        raise ValueError(f"{at}contact_law = {law!r} is unknown; allowed: {', '.join(CONTACT_LAWS)}")
    for key in ("shear_rate", "d", "rho"):
        if key not in run:
            raise ValueError(f"{at}[run] needs {key} (the run's {_dimension_of(key, dimension)[1]})")

    def value(key, default=None):
        return to_system(key, run[key], units, dimension) if key in run else default

    k = E_star = None
    if law == "hookean":
        if "k" not in run or any(key in run for key in ("E_star", "E", "nu")):
            raise ValueError(f"{at}contact_law = 'hookean' needs the normal stiffness k (force per length) in [run], "
                             f"and no modulus (E_star, E, nu: for hertz, dmt, jkr)")
        k = value("k")
    else:
        if "k" in run:
            raise ValueError(f"{at}contact_law = {law!r} takes a modulus (E_star, or E and nu), not a stiffness k")
        if "E_star" in run:
            E_star = value("E_star")
        elif "E" in run and "nu" in run:
            E_star = contact_modulus(value("E"), _number("nu", run["nu"]))
        else:
            raise ValueError(f"{at}contact_law = {law!r} needs E_star, or E and nu, in [run]")
    N = run.get("N")
    if N is not None and (isinstance(N, bool) or not isinstance(N, int) or N < 1):
        raise ValueError(f"{at}N = {N!r} is out of range; allowed: a positive integer")
    for key in ("e", "mu_p"):
        if key in run:
            _number(key, run[key])
    conditions = RunConditions(units, int(dimension), law, value("shear_rate"), value("d"), value("rho"),
                               value("f0", 0.0), k, E_star, value("pressure"), run.get("e"), run.get("mu_p"), N,
                               dict(run))
    for key in ("shear_rate", "d", "rho", "k", "E_star", "pressure"):
        number = getattr(conditions, key)
        if number is not None and not (math.isfinite(number) and number > 0):
            raise ValueError(f"{at}{key} = {run.get(key)!r} is out of range; allowed: {key} > 0")
    if not (math.isfinite(conditions.f0) and conditions.f0 >= 0):
        raise ValueError(f"{at}f0 = {run.get('f0')!r} is out of range; allowed: f0 >= 0")
    return conditions
