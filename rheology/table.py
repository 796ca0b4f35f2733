"""The table of steady-state flows: the contract between the DEM, the fitter and users' own data.

One row per steady flow.  Written once here; the DEM writer, `rheology.fit` and anyone bringing their own
data (LAMMPS, MercuryDPM, experiments) use it.

=========  ========  =====================================================================
column     required  meaning (reduced units d = rho = P0 = 1)
=========  ========  =====================================================================
I          yes       gdot d sqrt(rho/P), > 0 (measured, for DEM runs); 0 in a forced row
C          yes       cohesion number f0/(P d^2), >= 0
K          yes       softness P d/k, > 0
mu         yes       friction coefficient tau/P, finite
mu_err     no        standard error of mu, > 0; when present the fit weights residuals by 1/mu_err
phi        no        solid fraction, in (0, 1); needed by Gu's law
phi_err    no        standard error of phi, >= 0
e          no        normal restitution coefficient, in (0, 1]; gives alpha when alpha is absent
alpha      no        dissipation coefficient alpha(e), in (0, 1]; needed by Mandal's law
I_imposed  no        the imposed inertial number of a DEM run (groups runs for the figure-1 analysis)
C_imposed  no        the imposed cohesion number (with K_imposed: the run's series, for grouped
                     cross-validation and bootstraps); >= 0
K_imposed  no        the imposed softness, > 0
H          no        mean cell height of a DEM run (d): the Lees-Edwards period of the continuum, > 0
contact    no        normal elasticity: hookean (K = P d/k) or hertz (K = P/E*); default hookean
adhesion   no        constant (f0 while in contact; DMT with hertz) or capillary (a bridge that breaks
                     at the gap d_rup); default constant
rupture    no        d_rup/d of a capillary bridge, in (0, 1) on capillary rows (empty or 0 elsewhere)
=========  ========  =====================================================================

:func:`load_table` is the one gate for table files: schema columns must hold numbers (dates, durations,
flags and text are refused, never converted), the flag columns (``BOOLEAN``) True or False, and no row or
run may appear twice (:func:`check_unique_rows`).  A campaign's gathered table carries
``attrs["gathered_from"]`` (the spec's hash, each row's result.json digest) and is refused once a run
folder beside it has changed (:func:`check_gathered`).

A table without ``contact`` and ``adhesion`` holds the seed's model (Hookean, constant f0), the one the
six laws were written for; :func:`contact_models` gives every row's model with that default, and
rheology.numbers.energy_number the cohesion-energy number of each (W, W^DMT or W^cap).

Rows written by this project's DEM (dem.result) give I, C and K at the measured mean pressure <P> (what the
flow felt: I = gdot d (rho/<P>)^(1/2), C = f0/(<P> d^2), K = <P> d/k) and the imposed values beside them,
and also carry (kept untouched, not checked here):

=====================  ============================================================================
steady_mu/phi/H        each quantity passed its own tests of dem.stationarity over the window (drift
                       tolerances of dem.result.DRIFT_TOLERANCES; the barostat identity is the H test)
steady_banding         the banded fraction is stationary and the class resolved (dem.shear_bands)
steady                 steady_mu and steady_phi and steady_H (steady_decided_by: per quantity, which
                       tests failed, e.g. "phi: trend; H: trend")
banding_class          homogeneous, banded, intermittent or unresolved (dem.shear_bands)
homogeneous            steady_mu and banding_class == "homogeneous": the rows a local law is fitted to
                       (rheology.selection.select_rows)
delta_v, delta_v2      the seed's Delta v (ESI eq. 1) of the window's mean profile, raw
delta_v_corrected      the same less its noise floor from the scatter between blocks
banded_fraction        share of short blocks whose noise-corrected Delta v exceeds 0.15
mu_err_converged       whether mu's block error converged (otherwise a lower bound); phi_err_converged
                       the same for phi
mu_err_blocks          standard error of mu from the scatter of ~2-strain block means; mu_err_understated
                       when the block-averaging error is significantly below it (mu_err then raised to it)
banded_fraction_err    errors of banded_fraction and band_width (FWHM of the banded blocks' shear rate, d)
band_width_err         (jackknife)
band_wander            rms band-centre displacement between banded blocks, d per unit strain
delta_v_block(_err)    Delta v of the short blocks, (mean corrected block Delta v^2)^(1/2), and its error
eta, eta_reduced       viscosity mu <P>/gdot (P0 t_i) and eta/(d (rho <P>)^(1/2)) = mu/I
                       (rheology.numbers.viscosity, reduced_viscosity)
P, Z, W, N, seed, ...  mean pressure, coordination number, C K^(1/2)/I, grains, placement seed
W_dmt, W_cap           W^DMT of a Hertz run with constant adhesion, W^cap of a capillary one (else empty)
=====================  ============================================================================
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .domain import DataError
from .numbers import ADHESIONS, CONTACTS, DEFAULT_MODEL, dissipation_coefficient

REQUIRED = ("I", "C", "K", "mu")
OPTIONAL = ("mu_err", "phi", "phi_err", "e", "alpha", "I_imposed", "C_imposed", "K_imposed", "H")
# Flag columns: True or False (empty allowed); text such as "yes" is refused, never read as False.
BOOLEAN = ("steady", "homogeneous", "mu_err_converged", "phi_err_converged", "steady_mu", "steady_phi", "steady_H",
           "steady_banding", "mu_err_understated")

# Every column validate_table reads: its row fingerprints mark a table as validated (VALIDATED)
CHECKED = REQUIRED + OPTIONAL + BOOLEAN + ("contact", "adhesion", "rupture", "body_force")
VALIDATED = "validated_rows"  # table.attrs key: the checked columns and the fingerprints of the rows passed

# column -> (test, description of the allowed range)
_DOMAINS = {
    "I": (lambda x: x > 0, "I > 0"),
    "C": (lambda x: x >= 0, "C >= 0"),
    "K": (lambda x: x > 0, "K > 0"),
    "mu": (np.isfinite, "finite mu"),
    "mu_err": (lambda x: x > 0, "mu_err > 0"),
    "phi": (lambda x: (x > 0) & (x < 1), "0 < phi < 1"),
    "phi_err": (lambda x: x >= 0, "phi_err >= 0"),
    "e": (lambda x: (x > 0) & (x <= 1), "0 < e <= 1"),
    "alpha": (lambda x: (x > 0) & (x <= 1), "0 < alpha <= 1"),
    "I_imposed": (lambda x: x > 0, "I_imposed > 0"),
    "C_imposed": (lambda x: x >= 0, "C_imposed >= 0"),
    "K_imposed": (lambda x: x > 0, "K_imposed > 0"),
    "H": (lambda x: x > 0, "H > 0"),
}
# a forced flow (body_force != 0, dem.kolmogorov) without Lees-Edwards shear has I = 0: allowed in those rows only
FORCED_MAY_BE_ZERO = ("I", "I_imposed")


def validate_table(table: pd.DataFrame, source: str = "table") -> pd.DataFrame:
    """Check a table against the schema and return a copy with float columns and `alpha` filled from `e`.

    The copy is marked (``attrs["validated_rows"]``: the checked columns and a fingerprint of each row's
    values in them), so that the table, or any selection, resampling or reordering of its rows whose
    checked values are unchanged, is returned as it is (renumbered 0..n-1), without a second check: a fit
    inside a bootstrap or a cross-validation loop validates nothing twice, and a table changed after
    validation (a value edited, a checked column added or dropped) is checked again in full.
    :func:`is_validated` tells the two apart.

    Parameters
    ----------
    table : pandas.DataFrame
        The rows (see the module docstring for the columns).
    source : str
        How error messages name the table (e.g. its file).

    Returns
    -------
    pandas.DataFrame
        A validated copy.

    Raises
    ------
    ValueError
        Naming the source, the column, the first bad row and the allowed range, for: an empty table, a
        missing required column, a non-numeric value, NaN in a schema column, or a value out of range.
    """
    if not isinstance(table, pd.DataFrame):
        raise DataError(f"{source}: expected a pandas DataFrame, got {type(table).__name__}")
    if is_validated(table):  # already passed: only the fresh 0..n-1 index of a validated copy is given
        return table if table.index.equals(pd.RangeIndex(len(table))) else table.reset_index(drop=True)
    if len(table) == 0:
        raise DataError(f"{source}: the table is empty; it needs at least one row with columns {REQUIRED}")
    missing = [c for c in REQUIRED if c not in table.columns]
    if missing:
        raise DataError(
            f"{source}: missing required column(s) {missing}; required: {list(REQUIRED)}, "
            f"found: {list(table.columns)}"
        )
    out = table.copy().reset_index(drop=True)
    for column in REQUIRED + OPTIONAL:
        if column not in out.columns:
            continue
        _check_number_type(out[column], column, source)
        values = pd.to_numeric(out[column], errors="coerce")
        bad_type = values.isna() & out[column].notna()
        if bad_type.any():
            row = int(np.flatnonzero(bad_type)[0])
            raise DataError(f"{source}: column '{column}' row {row}: {out[column][row]!r} is not a number")
        if values.isna().any():
            row = int(np.flatnonzero(values.isna())[0])
            raise DataError(f"{source}: column '{column}' row {row} is NaN (empty); every value must be given")
        test, allowed = _DOMAINS[column]
        ok = test(values.to_numpy(dtype=float))
        if column in FORCED_MAY_BE_ZERO and "body_force" in out.columns:
            # a forced row (body_force != 0) may have no mean shear: the pure Kolmogorov flow, I = 0
            ok = ok | (forced_rows(out) & (values.to_numpy(dtype=float) == 0.0))
            allowed = f"{allowed} (or {column} = 0 in a forced row, body_force != 0)"
        if not np.all(ok):
            row = int(np.flatnonzero(~ok)[0])
            raise DataError(
                f"{source}: column '{column}' row {row}: {float(values[row])!r} is out of range; allowed: {allowed}"
            )
        out[column] = values.astype(float)
    if "alpha" not in out.columns and "e" in out.columns:
        out["alpha"] = [dissipation_coefficient(e) for e in out["e"]]
    _check_flags(out, source)
    _check_models(out, source)
    columns, rows = _row_fingerprints(out)
    out.attrs[VALIDATED] = ValidationMark(columns, frozenset(rows))
    return out


@dataclass(frozen=True)
class ValidationMark:
    """What :func:`validate_table` passed: the checked columns and the fingerprints of the rows.

    Immutable, so pandas' deep copy of ``attrs`` at every operation on a marked frame returns it as it is.

    Attributes
    ----------
    columns : tuple of str
        The checked columns present, in CHECKED order.
    rows : frozenset of int
        A 64-bit hash of each validated row's values in them.
    """

    columns: tuple
    rows: frozenset

    def __deepcopy__(self, memo):
        return self


def _row_fingerprints(table: pd.DataFrame) -> tuple[tuple[str, ...], list[int]]:
    """The checked columns present in `table` and a 64-bit hash of each row's values in them.

    Each value becomes one 64-bit word (a float's bit pattern, an integer or flag as itself, any other value
    by pandas.util.hash_array), and the words of a row are folded by FNV-1a over words, column by column in
    CHECKED order: a change of any one value, or of a column's type, changes the row's hash.  Columns are
    read in blocks of one type (a column at a time costs more than the hashing).
    """
    columns = tuple(c for c in CHECKED if c in table.columns)
    table = table[list(columns)]
    table.attrs = {}  # a copy: its selections below need not deep-copy the caller's attrs
    dtypes = table.dtypes
    kinds = {c: ("float" if dtypes[c] == np.float64 else "int" if dtypes[c].kind in "iu"
                 else "flag" if dtypes[c].kind == "b" else "other") for c in columns}
    words = {}
    for kind in ("float", "int", "flag"):
        names = [c for c in columns if kinds[c] == kind]
        if names:
            block = table[names].to_numpy(dtype=np.float64 if kind == "float" else np.int64)
            block = block.view(np.uint64) if kind == "float" else block.astype(np.uint64) ^ np.uint64(kind == "flag")
            words.update(zip(names, block.T))
    for name in (c for c in columns if kinds[c] == "other"):
        words[name] = pd.util.hash_array(np.asarray(table[name].to_numpy(), dtype=object))
    folded = np.full(len(table), 0xCBF29CE484222325, dtype=np.uint64)
    prime = np.uint64(0x100000001B3)
    for name in columns:
        folded = (folded ^ words[name]) * prime
    return columns, folded.tolist()


def is_validated(table: pd.DataFrame) -> bool:
    """Whether `table` holds only rows that :func:`validate_table` passed, unchanged in every checked column.

    Parameters
    ----------
    table : pandas.DataFrame
        A table, for example a selection of rows of a validated one.

    Returns
    -------
    bool
        True where the table carries the mark of :func:`validate_table`, has the same checked columns, and
        every row's fingerprint is one the mark holds; False otherwise (the table is then checked again).

    Examples
    --------
    >>> table = validate_table(pd.DataFrame({"I": [0.1, 0.2], "C": [0.0, 1.0], "K": [1e-3, 1e-3],
    ...                                      "mu": [0.4, 0.5]}))
    >>> is_validated(table.iloc[[1, 1, 0]]), is_validated(table.assign(mu=[0.4, float("nan")]))
    (True, False)
    """
    mark = table.attrs.get(VALIDATED) if isinstance(table, pd.DataFrame) else None
    if not isinstance(mark, ValidationMark) or len(table) == 0:
        return False
    columns, rows = _row_fingerprints(table)
    return columns == mark.columns and mark.rows.issuperset(rows)


def forced_rows(table: pd.DataFrame) -> np.ndarray:
    """Per row, whether it is a forced flow (column ``body_force`` != 0: the Kolmogorov flow of
    dem.kolmogorov); a table without the column, or a row with it empty (a table gathered before the column,
    concatenated with a newer one), is plane shear.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows with an optional column ``body_force``.

    Returns
    -------
    numpy.ndarray of bool, shape (len(table),)

    Examples
    --------
    >>> forced_rows(pd.DataFrame({"body_force": [0.05, 0.0, None]})).tolist()
    [True, False, False]
    """
    if "body_force" not in table.columns:
        return np.zeros(len(table), dtype=bool)
    return pd.to_numeric(table["body_force"], errors="coerce").fillna(0.0).to_numpy(dtype=float) != 0.0


def _check_number_type(column: pd.Series, name: str, source: str) -> None:
    """A schema column holds numbers: dates, durations, flags and text are refused, never converted (a
    datetime would become nanoseconds, the text '0.1' a number nobody wrote)."""
    kind = column.dtype
    if (pd.api.types.is_datetime64_any_dtype(kind) or pd.api.types.is_timedelta64_dtype(kind)
            or pd.api.types.is_bool_dtype(kind)):
        raise DataError(f"{source}: column '{name}' holds {kind} values (row 0: {column.iloc[0]!r}); "
                         f"allowed: numbers")
    if pd.api.types.is_object_dtype(kind) or pd.api.types.is_string_dtype(kind):
        text = [(row, v) for row, v in enumerate(column) if isinstance(v, (str, bytes, bool, np.bool_))]
        for row, value in text:
            try:
                float(value)
            except (TypeError, ValueError):
                raise DataError(f"{source}: column '{name}' row {row}: {value!r} is not a number") from None
        if text:
            row, value = text[0]
            raise DataError(f"{source}: column '{name}' row {row}: {value!r} is {type(value).__name__}, not a "
                             f"number; allowed: numbers (store the column as numbers, not text)")


def _check_flags(table: pd.DataFrame, source: str) -> None:
    """The flag columns (BOOLEAN) hold True or False, or nothing."""
    for name in BOOLEAN:
        if name not in table.columns or pd.api.types.is_bool_dtype(table[name].dtype):
            continue
        for row, value in enumerate(table[name]):
            if isinstance(value, (bool, np.bool_)) or value is None or (isinstance(value, float) and np.isnan(value)):
                continue
            raise DataError(f"{source}: column '{name}' row {row}: {value!r} is not a flag; allowed: True or "
                             f"False (or empty)")


def check_unique_rows(table: pd.DataFrame, source: str = "table") -> pd.DataFrame:
    """Refuse a table in which a row appears twice, or a run (column ``run``) has two rows: each would count
    twice in a fit and shrink its standard errors by 2^(1/2).  Returns `table`."""
    keys = pd.Series([repr(tuple(row)) for row in table.itertuples(index=False)])  # NaN equals NaN here
    twice = keys.duplicated(keep="first").to_numpy()
    if twice.any():
        row = int(np.flatnonzero(twice)[0])
        first = int(np.flatnonzero((keys == keys.iloc[row]).to_numpy())[0])
        raise DataError(f"{source}: rows {first} and {row} are the same ({int(twice.sum())} duplicate row(s)); "
                         f"each flow must appear once: drop the duplicates")
    if "run" in table.columns:
        runs = table["run"].astype(str)
        again = runs.duplicated(keep="first").to_numpy()
        if again.any():
            row = int(np.flatnonzero(again)[0])
            raise DataError(f"{source}: column 'run' row {row}: run {runs.iloc[row]!r} has more than one row; "
                             f"allowed: one row per run")
    return table


def _check_models(table: pd.DataFrame, source: str) -> None:
    """The contact-model columns, where present: known names, and a rupture distance on capillary rows."""
    for column, allowed in (("contact", CONTACTS), ("adhesion", ADHESIONS)):
        if column in table.columns:
            bad = ~table[column].isin(allowed)
            if bad.any():
                row = int(np.flatnonzero(bad)[0])
                raise DataError(f"{source}: column '{column}' row {row}: {table[column][row]!r} is not allowed; "
                                 f"allowed: {', '.join(allowed)}")
    if "rupture" in table.columns or ("adhesion" in table.columns and (table["adhesion"] == "capillary").any()):
        models = contact_models(table)
        capillary = (models["adhesion"] == "capillary").to_numpy()
        rupture = models["rupture"].to_numpy()
        bad = (capillary & ~((rupture > 0) & (rupture < 1))) | (~capillary & (rupture != 0))
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise DataError(f"{source}: column 'rupture' row {row}: {float(rupture[row])!r} is out of range; allowed: "
                             f"0 < rupture < 1 on capillary rows, empty or 0 on the others")


def contact_models(table: pd.DataFrame) -> pd.DataFrame:
    """Every row's contact model: columns contact, adhesion and rupture (float, 0 where empty), with the
    seed's model (hookean, constant) where the table does not say.

    Examples
    --------
    >>> contact_models(pd.DataFrame({"I": [0.1]})).to_dict("records")
    [{'contact': 'hookean', 'adhesion': 'constant', 'rupture': 0.0}]
    """
    out = pd.DataFrame(index=table.index)
    out["contact"] = table["contact"] if "contact" in table.columns else DEFAULT_MODEL[0]
    out["adhesion"] = table["adhesion"] if "adhesion" in table.columns else DEFAULT_MODEL[1]
    rupture = pd.to_numeric(table["rupture"], errors="coerce") if "rupture" in table.columns else 0.0
    out["rupture"] = pd.Series(rupture, index=table.index, dtype=float).fillna(0.0)
    return out


GATHERED = "gathered_from"  # table.attrs key of a campaign's gathered table: spec hash and result digests


def result_digest(folder) -> str:
    """SHA-256 of a run folder's result.json ('' when it has none)."""
    import hashlib

    path = Path(folder) / "result.json"
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else ""


def check_gathered(table: pd.DataFrame, path) -> None:
    """A campaign's gathered table (``table.attrs["gathered_from"]``) whose run folders lie beside it must
    agree with them: a folder whose result.json changed (a rerun, a swap, a re-analysis) since the table
    was gathered makes the table stale, refused with the folder named.  A table moved away from its
    folders cannot be checked and is taken as it is."""
    mark = table.attrs.get(GATHERED)
    if not isinstance(mark, dict) or not isinstance(mark.get("results"), dict):
        return
    here = Path(path).parent
    present = {run: digest for run, digest in mark["results"].items() if (here / run).is_dir()}
    changed = [run for run, digest in present.items() if result_digest(here / run) != digest]
    if changed:
        shown = ", ".join(changed[:3]) + (f" and {len(changed) - 3} more" if len(changed) > 3 else "")
        raise DataError(f"{path}: stale: the result.json of {shown} changed after the table was gathered; "
                         f"gather it again (cohesive sweep or cohesive reanalyse with its spec)")


def load_table(path) -> pd.DataFrame:
    """Read a CSV or Parquet table and validate it (see :func:`validate_table`).

    Parameters
    ----------
    path : str or path-like
        A ``.csv`` or ``.parquet`` file in the schema of this module.

    Returns
    -------
    pandas.DataFrame
        The validated table.

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    DataError (a ValueError)
        For an unknown suffix, an unreadable file, a table that fails :func:`validate_table`, or one with a
        row or a run twice (:func:`check_unique_rows`).
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"table file not found: {path}")
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".parquet", ".pq"):
        raise DataError(f"{path}: unknown table format '{suffix}'; allowed: .csv, .parquet")
    try:
        table = pd.read_csv(path) if suffix == ".csv" else pd.read_parquet(path)
    except pd.errors.EmptyDataError:
        raise DataError(f"{path}: the file is empty; a table needs a header line with columns "
                        f"{', '.join(REQUIRED)} and a row") from None
    except Exception as exc:  # a corrupt file: say which and why, in one line
        raise DataError(f"{path}: cannot be read as {suffix[1:]}: {' '.join(str(exc).split())}") from exc
    check_gathered(table, path)
    # the mark has served (it is the file's, not the rows'): pandas deep-copies attrs on every operation
    table.attrs.pop(GATHERED, None)
    return check_unique_rows(validate_table(table, source=str(path)), source=str(path))


def law_inputs(table: pd.DataFrame, extra_inputs) -> dict:
    """The extra inputs a law needs (phi, alpha) as arrays from a validated table; missing ones raise."""
    out = {}
    for name in extra_inputs:
        if name not in table.columns:
            hint = " (or e, from which alpha is derived)" if name == "alpha" else ""
            raise DataError(f"the table has no column '{name}'{hint}, which this law needs")
        out[name] = table[name].to_numpy(dtype=float)
    return out
