"""The table of steady-state flows: the contract between the DEM, the fitter and users' own data.

One row per steady flow.  Written once here; the DEM writer, `rheology.fit` and anyone bringing their own
data (LAMMPS, MercuryDPM, experiments) use it.

=========  ========  =====================================================================
column     required  meaning (reduced units d = rho = P0 = 1)
=========  ========  =====================================================================
I          yes       inertial number gdot d sqrt(rho/P), > 0 (the measured one for DEM runs)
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

A table without ``contact`` and ``adhesion`` holds the seed's model (Hookean, constant f0), the one the
six laws were written for; :func:`contact_models` gives every row's model with that default, and
rheology.numbers.energy_number the cohesion-energy number of each (W, W^DMT or W^cap).

Rows written by this project's DEM (dem.result) give I, C and K at the measured mean pressure <P> (what the
flow felt: I = gdot d (rho/<P>)^(1/2), C = f0/(<P> d^2), K = <P> d/k) and the imposed values beside them,
and also carry (kept untouched, not checked here):

=====================  ============================================================================
steady                 the steady window passed every test of dem.stationarity (steady_decided_by: which
                       failed)
banding_class          homogeneous, banded, intermittent or unresolved (dem.shear_bands)
homogeneous            steady and banding_class == "homogeneous": the rows a local law is fitted to
delta_v, delta_v2      the seed's Delta v (ESI eq. 1) of the window's mean profile, raw
delta_v_corrected      the same less its noise floor from the scatter between blocks
banded_fraction        share of short blocks whose noise-corrected Delta v exceeds 0.15
mu_err_converged       whether mu's block error converged (otherwise a lower bound)
eta, eta_reduced       viscosity mu <P>/gdot (P0 t_i) and eta/(d (rho <P>)^(1/2)) = mu/I
                       (rheology.numbers.viscosity, reduced_viscosity)
P, Z, W, N, seed, ...  mean pressure, coordination number, C K^(1/2)/I, grains, placement seed
W_dmt, W_cap           W^DMT of a Hertz run with constant adhesion, W^cap of a capillary one (else empty)
=====================  ============================================================================
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .domain import DataError
from .numbers import ADHESIONS, CONTACTS, DEFAULT_MODEL, dissipation_coefficient

REQUIRED = ("I", "C", "K", "mu")
OPTIONAL = ("mu_err", "phi", "phi_err", "e", "alpha", "I_imposed", "C_imposed", "K_imposed", "H")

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


def validate_table(table: pd.DataFrame, source: str = "table") -> pd.DataFrame:
    """Check a table against the schema and return a copy with float columns and `alpha` filled from `e`.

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
        if not np.all(ok):
            row = int(np.flatnonzero(~ok)[0])
            raise DataError(
                f"{source}: column '{column}' row {row}: {float(values[row])!r} is out of range; allowed: {allowed}"
            )
        out[column] = values.astype(float)
    if "alpha" not in out.columns and "e" in out.columns:
        out["alpha"] = [dissipation_coefficient(e) for e in out["e"]]
    _check_models(out, source)
    return out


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
    ValueError
        For an unknown suffix, an unreadable file, or a table that fails :func:`validate_table`.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"table file not found: {path}")
    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            table = pd.read_csv(path)
        elif suffix in (".parquet", ".pq"):
            table = pd.read_parquet(path)
        else:
            raise DataError(f"{path}: unknown table format '{suffix}'; allowed: .csv, .parquet")
    except ValueError:
        raise
    except Exception as exc:  # a corrupt file: say which and why, in one line
        raise DataError(f"{path}: cannot be read as {suffix[1:]}: {exc}") from exc
    return validate_table(table, source=str(path))


def law_inputs(table: pd.DataFrame, extra_inputs) -> dict:
    """The extra inputs a law needs (phi, alpha) as arrays from a validated table; missing ones raise."""
    out = {}
    for name in extra_inputs:
        if name not in table.columns:
            hint = " (or e, from which alpha is derived)" if name == "alpha" else ""
            raise DataError(f"the table has no column '{name}'{hint}, which this law needs")
        out[name] = table[name].to_numpy(dtype=float)
    return out
