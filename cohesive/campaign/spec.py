"""A DEM campaign: the points (I, C, K) and run settings read from a TOML spec.

    # campaign.toml
    allow_dirty = false   # optional, before any table: run even from a source tree with uncommitted changes
    [run]                 # settings shared by every point (all optional; these are the defaults)
    N = 2000
    strain = 10.0
    seed = 0
    e = 0.5
    mu_p = 0.5
    target_error = 0.0    # > 0: a run stops once measured: steady window of min_window strain, relative
    min_window = 5.0      #   error of mu <= target_error, banding class resolved; strain is then the largest
    contact = "hookean"   # normal elasticity: "hookean" or "hertz" (K = P/E*)
    adhesion = "constant" # "constant" (f0 while in contact; DMT with hertz) or "capillary" (a bridge)
    rupture = 0.0         # d_rup/d of a capillary bridge, in (0, 1); 0 with constant adhesion
    body_force = 0.0      # F: the Kolmogorov body force f_x = F sin(2 pi y/H) per unit mass (I may then be 0)
    sample_strain = 0.01  # strain between samples (with I = 0: time in t_i, as strain and min_window)

    [[grid]]              # a Cartesian product; several [[grid]] tables add up
    I = [0.01, 0.05, 0.1]
    C = [0, 10, 20]
    K = [1e-3]

    [[points]]            # single points; each may override run settings
    I = 0.01
    C = 20
    K = 1e-4
    strain = 20

Every point has its own folder, named from its parameters (with the contact model where it is not the
seed's: I0.1_C1_K0.01_N2000_seed0_hertz, ..._hertz_capillary0.1), so that a campaign is idempotent: a point
whose folder holds a result is done, one whose folder holds a checkpoint resumes from it.  Every point's
values pass the same checks as `cohesive shear` (dem.inputs.RunInputs), with the spec's name and the point
in the message.  A forced point (body_force > 0) adds _F<F> to its folder name.

A point is a :class:`RunPoint`: the run's :class:`dem.inputs.RunInputs`, built (and so checked) once, as
the spec is read, with what only a campaign adds (its folder name and the settings a spec may give).
"""
from __future__ import annotations

import dataclasses
import itertools
import tomllib
from dataclasses import dataclass
from pathlib import Path

from dem.inputs import MODEL_DEFAULTS, RunInputs

_POINT_KEYS = ("I", "C", "K")
NOT_IN_SPEC = ("polydispersity", "n_bins", "compaction_eta_b")  # RunInputs fields every point takes the default of
_FIELDS = {f.name: f for f in dataclasses.fields(RunInputs)}
# The settings a spec gives in [run], [[grid]] or [[points]], with RunInputs's defaults but for N: a
# campaign's own default N (2000, the shipped dataset's) is smaller than a single run's (dem.params.DEFAULT_N).
RUN_DEFAULTS = {name: f.default for name, f in _FIELDS.items() if name not in _POINT_KEYS + NOT_IN_SPEC} | {"N": 2000}
_INTEGER = tuple(name for name, f in _FIELDS.items() if f.type == "int")  # keys whose values are whole numbers
_NAMES = tuple(name for name, f in _FIELDS.items() if f.type == "str")  # keys whose values are names, not numbers


def folder_name(values) -> str:
    """A folder name that identifies the run of `values`:
    I0.01_C20_K0.0001_N2000_seed0, and the contact model where it is not the seed's: ..._hertz (constant
    adhesion: DMT), ..._hertz_capillary0.1 (d_rup/d); a forced run adds _F<F>.

    Parameters
    ----------
    values : mapping
        RunInputs fields; read are I, C, K, N, seed, contact, adhesion, rupture and body_force.

    Returns
    -------
    str
    """
    name = f"I{values['I']:.6g}_C{values['C']:.6g}_K{values['K']:.6g}_N{values['N']}_seed{values['seed']}"
    if values["contact"] != MODEL_DEFAULTS["contact"]:
        name += f"_{values['contact']}"
    if values["adhesion"] != MODEL_DEFAULTS["adhesion"]:
        name += f"_{values['adhesion']}{values['rupture']:.6g}"
    if values["body_force"] != 0:
        name += f"_F{values['body_force']:.6g}"
    return name


@dataclass(frozen=True)
class RunPoint:
    """One DEM run of a campaign: its inputs, and the folder it runs in.

    The inputs' fields read through the point (``point.I``, ``point.strain``, ...).

    Attributes
    ----------
    inputs : dem.inputs.RunInputs
        The run's inputs, checked on construction.
    """

    inputs: RunInputs

    def __getattr__(self, name):
        if name in _FIELDS:  # only asked when `name` is not the point's own: a field of its inputs
            return getattr(self.inputs, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def folder(self) -> str:
        """The run's folder name (:func:`folder_name`)."""
        return folder_name(self.as_dict())

    def as_dict(self) -> dict:
        """The point in the spec's terms: I, C, K and the settings a spec gives (RUN_DEFAULTS); what the
        spec's hash, sweep.json and a Dask worker see.

        Returns
        -------
        dict
            ``name -> value`` for I, C, K and every key of `RUN_DEFAULTS`.
        """
        return {name: getattr(self.inputs, name) for name in _POINT_KEYS + tuple(RUN_DEFAULTS)}

    def identity(self) -> dict:
        """The inputs a run folder's result must match: the run's (dem.inputs.RunInputs.identity), but for a
        sample_strain at its default, which a run of any sampling matches (a spec may name no sample_strain).

        Returns
        -------
        dict
            ``name -> value``, without ``sample_strain`` when it is the default.
        """
        identity = self.inputs.identity()
        if identity["sample_strain"] == RUN_DEFAULTS["sample_strain"]:
            del identity["sample_strain"]
        return identity


@dataclass(frozen=True)
class Campaign:
    """The points of a campaign, in spec order, without duplicates.

    Attributes
    ----------
    points : tuple of RunPoint
        The runs, in spec order ([[grid]] tables first, then [[points]]), each once.
    source : str
        Where the spec was read from (its path, or the name given to :func:`parse_campaign`), named in errors.
    allow_dirty : bool
        The spec's allow_dirty: run from a source tree with uncommitted changes.
    """

    points: tuple[RunPoint, ...]
    source: str
    allow_dirty: bool = False  # the spec's allow_dirty: run from a source tree with uncommitted changes


def _number(where, key, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where}: {key} = {value!r} is not a number")
    if key in _INTEGER:
        if float(value) != int(value):
            raise ValueError(f"{where}: {key} = {value!r} must be a whole number")
        return int(value)
    return float(value)


def _settings(where, table, base):
    unknown = sorted(set(table) - set(RUN_DEFAULTS) - set(_POINT_KEYS))
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; allowed: {sorted(RUN_DEFAULTS) + list(_POINT_KEYS)}")
    out = dict(base)
    out.update({k: _name(where, k, v) if k in _NAMES else _number(where, k, v)
                for k, v in table.items() if k in RUN_DEFAULTS})
    return out


def _name(where, key, value):
    if not isinstance(value, str):
        raise ValueError(f"{where}: {key} = {value!r} is not a name (a quoted string)")
    return value


def parse_campaign(text: str, source: str = "spec") -> Campaign:
    """Read a campaign from TOML text; errors name the source, the table and the key.

    Parameters
    ----------
    text : str
        The spec, TOML (the module's docstring shows its tables and keys).
    source : str
        The name of the spec in error messages and in ``Campaign.source``.

    Returns
    -------
    Campaign

    Raises
    ------
    ValueError
        Text that is not TOML, an unknown table or key, a value that is not a number (or a name) or not a
        whole number where one is needed, a point whose inputs fail the checks of dem.inputs.RunInputs, no
        point at all, or one run folder given twice with different settings.
    """
    try:
        spec = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source}: not valid TOML: {exc}") from None
    unknown = sorted(set(spec) - {"run", "grid", "points", "allow_dirty"})
    if unknown:
        raise ValueError(f"{source}: unknown table(s) {unknown}; allowed: run, grid, points (and allow_dirty)")
    allow_dirty = spec.get("allow_dirty", False)
    if not isinstance(allow_dirty, bool):
        raise ValueError(f"{source}: allow_dirty = {allow_dirty!r} is not allowed; allowed: true or false")
    run = spec.get("run", {})
    if set(run) & set(_POINT_KEYS):
        raise ValueError(f"{source}: [run] holds settings only; put I, C, K in [[grid]] or [[points]]")
    base = _settings(f"{source} [run]", run, RUN_DEFAULTS)
    points = []
    grids = spec.get("grid", [])
    grids = [grids] if isinstance(grids, dict) else grids
    for n, grid in enumerate(grids):
        where = f"{source} [[grid]] #{n + 1}"
        settings = _settings(where, grid, base)
        axes = []
        for key in _POINT_KEYS:
            if key not in grid:
                raise ValueError(f"{where}: missing {key} (a list of values)")
            values = grid[key] if isinstance(grid[key], list) else [grid[key]]
            if not values:
                raise ValueError(f"{where}: {key} is an empty list")
            axes.append([_number(where, key, v) for v in values])
        for I, C, K in itertools.product(*axes):
            points.append(run_point(source, dict(I=I, C=C, K=K, **settings)))
    for n, point in enumerate(spec.get("points", [])):
        where = f"{source} [[points]] #{n + 1}"
        missing = [k for k in _POINT_KEYS if k not in point]
        if missing:
            raise ValueError(f"{where}: missing {missing}")
        settings = _settings(where, point, base)
        points.append(run_point(source, {**{k: _number(where, k, point[k]) for k in _POINT_KEYS}, **settings}))
    if not points:
        raise ValueError(f"{source}: the campaign has no points; add a [[grid]] or [[points]] table")
    unique = tuple(dict.fromkeys(points))
    by_folder = {}
    for p in unique:
        other = by_folder.setdefault(p.folder, p)
        if other is not p:  # same run folder, other settings: the two would overwrite each other
            diff = {k: (v, p.as_dict()[k]) for k, v in other.as_dict().items() if p.as_dict()[k] != v}
            raise ValueError(f"{source}: point {p.folder} is given twice with different settings {diff}; "
                             f"give it once")
    return Campaign(points=unique, source=source, allow_dirty=allow_dirty)


def run_point(source: str, values: dict) -> RunPoint:
    """The point of `values`, its inputs checked as those of `cohesive shear` (dem.inputs.RunInputs, on
    construction).

    Parameters
    ----------
    source : str
        The spec's name, for the error message.
    values : dict
        I, C, K and run settings: keyword arguments of dem.inputs.RunInputs.

    Returns
    -------
    RunPoint

    Raises
    ------
    ValueError
        The inputs fail RunInputs's checks; the message names the spec and the point's folder.
    """
    try:
        return RunPoint(RunInputs(**values))
    except ValueError as exc:
        raise ValueError(f"{source}: point {folder_name({**RUN_DEFAULTS, **values})}: {exc}") from None


def load_campaign(path) -> Campaign:
    """Read a campaign from the TOML spec at `path` (:func:`parse_campaign`).

    Parameters
    ----------
    path : path-like
        The spec file, UTF-8 TOML.

    Returns
    -------
    Campaign
        Its ``source`` is `path`.

    Raises
    ------
    FileNotFoundError
        No file at `path`.
    ValueError
        The file is not UTF-8, or the spec is invalid (:func:`parse_campaign`).
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"campaign spec not found: {path}")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.object[exc.start:exc.start + 1]!r}); "
                         f"a TOML spec must be UTF-8") from None
    return parse_campaign(text, source=str(path))


def with_settings(campaign: Campaign, **settings) -> Campaign:
    """The same points with some run settings replaced (e.g. a smaller N for a quick look).

    Parameters
    ----------
    campaign : Campaign
        The campaign whose points are copied.
    **settings
        Run settings (keys of `RUN_DEFAULTS`) given to every point; each point is checked anew (:func:`run_point`).

    Returns
    -------
    Campaign
    """
    points = tuple(run_point(campaign.source, {**p.as_dict(), **settings}) for p in campaign.points)
    return Campaign(points=points, source=campaign.source, allow_dirty=campaign.allow_dirty)


def spec_hash(campaign: Campaign) -> str:
    """SHA-256 of the campaign's points (every input and target, in order): what a gathered table says it
    was gathered from (``table.attrs["gathered_from"]``).

    Parameters
    ----------
    campaign : Campaign

    Returns
    -------
    str
        The hex digest of the points' :meth:`RunPoint.as_dict`, as sorted-key JSON.
    """
    import hashlib
    import json

    points = [p.as_dict() for p in campaign.points]
    return hashlib.sha256(json.dumps(points, sort_keys=True).encode()).hexdigest()


def stamp_gathered(table, campaign: Campaign, out):
    """Mark a gathered table with what produced it: the spec's hash and the SHA-256 of each row's run
    folder's result.json (rheology.table.check_gathered refuses the table once one changes).

    Parameters
    ----------
    table : pandas.DataFrame
        The gathered rows; its ``run`` column names each row's folder under `out`.
    campaign : Campaign
        The spec the rows were gathered from.
    out : path-like
        The campaign folder.

    Returns
    -------
    pandas.DataFrame
        `table` itself, its ``attrs`` marked.
    """
    from rheology.table import GATHERED, result_digest

    runs = [str(r) for r in table["run"]] if "run" in table.columns else []
    table.attrs[GATHERED] = {"spec_sha256": spec_hash(campaign), "source": campaign.source,
                             "results": {run: result_digest(Path(out) / run) for run in runs}}
    return table


def set_aside_stale_table(campaign: Campaign, out, name="table.parquet"):
    """Rename out/`name` to table.stale.parquet when it was not gathered from this spec (another spec's
    points, or no mark at all), with a warning in the log.

    Parameters
    ----------
    campaign : Campaign
        The spec the table should have been gathered from (:func:`spec_hash`).
    out : path-like
        The campaign folder.
    name : str
        The table's file name in `out`.

    Returns
    -------
    pathlib.Path or None
        The new path, or None when the table is current or absent.
    """
    import logging

    import pandas as pd

    from rheology.table import GATHERED

    path = Path(out) / name
    if not path.is_file():
        return None
    try:
        mark = pd.read_parquet(path).attrs.get(GATHERED, {})
    except Exception:  # unreadable: not a table of this spec either
        mark = {}
    if isinstance(mark, dict) and mark.get("spec_sha256") == spec_hash(campaign):
        return None
    stale = path.with_name("table.stale.parquet")
    path.replace(stale)
    logging.getLogger(__name__).warning("%s was not gathered from %s (another spec, or unmarked): renamed to %s",
                                        path, campaign.source, stale.name)
    return stale
