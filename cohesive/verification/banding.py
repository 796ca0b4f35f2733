"""The continuum's banding prediction tested against the DEM: held-out length, confusion matrices, widths.

The rows compared are every DEM row whose mu and banding class are measured (:func:`comparison_rows`):
mu measured means `steady_mu` where the table has that column, else `mu_err_converged`, else a finite mu;
the class is dem.shear_bands' class over time (homogeneous, banded or intermittent; unresolved rows are
left out with the reason).  Unsteady rows enter: their class and mu are measured even when H or phi drift.

Each row is predicted by the fluidity model (continuum.steady, model B) in a Lees-Edwards cell whose
period is the row's own mean height H, from a *flow source*: a fitted law at the row's C and K, or the
DEM's own flow curve (:func:`dem_flow_curves`: mu(I) of the row's (C, K) series, monotone PCHIP in ln I
through the series' rows, no law), so that law error and continuum error are told apart.  The solver
starts from noise when the homogeneous flow is linearly stable (L = H < L_c, continuum.stability), and
noise then decays: such a row is predicted homogeneous by its linear stability, without a solve
(:func:`continuum_state`).  A row where a law cannot be evaluated is reported with the law's own reason
(e.g. Mandal's I_c >= 1), never as a solve that did not converge.

The regularisation length l is calibrated on half of the banded runs and tested on the other half
(:func:`split_banded`, :func:`calibrate_length`): l minimises the squared mismatch of the continuum's Delta v
(or band width / H) with the DEM's over the calibration half, for the DEM's own flow curve (the one source
without law error), and is then held fixed for every source.  The confusion matrix (DEM class x continuum
class) is reported on the test half and on all non-calibration rows (:func:`confusion_matrix`).
Intermittent DEM rows are a row of their own in the matrix: they count neither as agreement nor as
disagreement, and never enter the calibration.
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd

from continuum import ConvergenceError, FlowCurve, flow_curve_from_law, flow_curve_from_points, solve_steady
from continuum.selection import equal_area_stress, lever_fraction
from continuum.stability import critical_period as continuum_critical_period
from continuum.stability import instability_drive
from continuum.steady import element_count
from rheology.fit import FitResult
from rheology.homogeneity import HOMOGENEOUS_DELTA_V
from rheology.table import forced_rows

logger = logging.getLogger(__name__)

DEM_CLASSES = ("homogeneous", "banded", "intermittent")  # rows of the confusion matrix
CONTINUUM_CLASSES = ("banded", "homogeneous")
NO_PREDICTION = "no prediction"
DATA_SOURCE = "DEM flow curve"  # the name of the "law" that is the data
INTERMITTENT_RULE = ("intermittent DEM rows are a row of their own: neither agreement nor disagreement, and "
                     "never in the calibration")
LENGTH_GRID = (0.2, 0.4, 0.8, 1.6, 3.2)  # coarse search of l (in d) before the bounded refinement
TARGETS = ("delta_v", "band_width")
MAX_ELEMENTS = 4000  # the study's cap on P1 elements per cell (h >= H/4000, about 0.03 d at H = 110 d)


# --------------------------------------------------------------------------------------------------
# The rows compared
# --------------------------------------------------------------------------------------------------
def series_key(row) -> tuple[float, float]:
    """(C, K) of a row's series: C_imposed and K_imposed, else C and K to 3 significant figures.

    Parameters
    ----------
    row : pandas.Series or mapping
        One table row with C and K (and C_imposed, K_imposed where the table has them).

    Returns
    -------
    tuple of float
        (C, K), the series' key.
    """
    C = row["C_imposed"] if "C_imposed" in row and pd.notna(row["C_imposed"]) else float(f"{float(row['C']):.3g}")
    K = row["K_imposed"] if "K_imposed" in row and pd.notna(row["K_imposed"]) else float(f"{float(row['K']):.3g}")
    return float(C), float(K)


def run_identity(row) -> str:
    """A run's identity: its `run` column, else its (I, C, K) and seed.

    Parameters
    ----------
    row : pandas.Series or mapping
        One table row.

    Returns
    -------
    str
        The non-empty `run` value, else 'I<I>_C<C>_K<K>_seed<seed>' (I_imposed, else I to 3 significant
        figures; the series key of :func:`series_key`; seed 0 where the row has none).
    """
    if "run" in row and isinstance(row["run"], str) and row["run"]:
        return row["run"]
    I = row["I_imposed"] if "I_imposed" in row and pd.notna(row["I_imposed"]) else float(f"{float(row['I']):.3g}")
    C, K = series_key(row)
    seed = int(row["seed"]) if "seed" in row and pd.notna(row["seed"]) else 0
    return f"I{I:g}_C{C:g}_K{K:g}_seed{seed}"


def dem_target(table: pd.DataFrame) -> pd.Series:
    """The DEM's Delta v that the continuum's is compared with: the short-block value (delta_v_block, else
    block_delta_v: a band that wanders is not averaged away), else the window's delta_v.

    Parameters
    ----------
    table : pandas.DataFrame
        The DEM rows.

    Returns
    -------
    pandas.Series
        Delta v per row (dimensionless), NaN where none of the columns is measured.
    """
    out = pd.Series(np.nan, index=table.index, dtype=float)
    for name in ("delta_v", "block_delta_v", "delta_v_block"):  # later names win where they are measured
        if name in table:
            values = pd.to_numeric(table[name], errors="coerce")
            out = values.where(values.notna(), out)
    return out


def mu_measured(table: pd.DataFrame) -> tuple[pd.Series, str]:
    """Which rows have a measured mu, and by which column (module docstring).

    Parameters
    ----------
    table : pandas.DataFrame
        The DEM rows.

    Returns
    -------
    mask : pandas.Series of bool
        True where mu is measured.
    rule : str
        The column or test used, as a phrase for the report.
    """
    if "steady_mu" in table:
        return table["steady_mu"].fillna(False).astype(bool), "steady_mu (mu's own drift test)"
    if "mu_err_converged" in table:
        return table["mu_err_converged"].fillna(False).astype(bool), "mu_err_converged (the table has no steady_mu)"
    return pd.Series(np.isfinite(table["mu"].to_numpy(float)), index=table.index), "a finite mu"


def comparison_rows(table: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame, str]:
    """The rows whose mu and banding class are measured, and the others with a `reason`.

    Without a banding_class column the class is Delta v > 0.15 (banded) or not (homogeneous).  Rows without
    a finite H, rows with a body force (Kolmogorov flow), rows whose class is not one of DEM_CLASSES and rows
    whose mu is not measured (:func:`mu_measured`) are dropped.

    Parameters
    ----------
    table : pandas.DataFrame
        The DEM rows.

    Returns
    -------
    rows : pandas.DataFrame
        The rows compared, with the columns class_dem, series (the (C, K) key), run_id and delta_v_dem
        (:func:`dem_target`) added.
    dropped : pandas.DataFrame
        The other rows, with a column `reason`.
    rule : str
        How mu was judged measured (:func:`mu_measured`).

    Raises
    ------
    ValueError
        If the table has neither banding_class nor delta_v.
    """
    table = table.reset_index(drop=True)
    measured, rule = mu_measured(table)
    if "banding_class" in table:
        dem_class = table["banding_class"].astype(str)
    elif "delta_v" in table:
        dem_class = pd.Series(np.where(table["delta_v"].to_numpy(float) > HOMOGENEOUS_DELTA_V, "banded",
                                       "homogeneous"), index=table.index)
    else:
        raise ValueError("the table has neither banding_class nor delta_v: no DEM banding class to compare with")
    reason = pd.Series("", index=table.index, dtype=object)
    has_H = "H" in table
    H = table["H"].to_numpy(float) if has_H else np.full(len(table), np.nan)
    reason[~np.isfinite(H)] = "no cell height H (re-analyse: cohesive reanalyse)"
    reason[forced_rows(table)] = "a body force (Kolmogorov flow), not plane shear"
    reason[(reason == "") & ~dem_class.isin(DEM_CLASSES)] = "banding class " + dem_class + " (not measured)"
    reason[(reason == "") & ~measured.to_numpy()] = f"mu not measured ({rule.split(' ')[0]} is False)"
    keep = (reason == "").to_numpy()
    rows = table[keep].copy()
    rows["class_dem"] = dem_class[keep].to_numpy()
    rows["series"] = [series_key(r) for _, r in rows.iterrows()]
    rows["run_id"] = [run_identity(r) for _, r in rows.iterrows()]
    rows["delta_v_dem"] = dem_target(rows).to_numpy()
    dropped = table[~keep].assign(reason=reason[~keep].to_numpy())
    return rows.reset_index(drop=True), dropped.reset_index(drop=True), rule


def combine_tables(base: pd.DataFrame, *newer: pd.DataFrame | None) -> pd.DataFrame:
    """`base` with every run of the `newer` tables (e.g. the same runs to a larger strain) replacing its own
    rows of that run; runs only in a newer table are added.

    Parameters
    ----------
    base : pandas.DataFrame
        The DEM rows.
    *newer : pandas.DataFrame or None
        Tables applied in order, a later one replacing the runs (by :func:`run_identity`) of the earlier;
        None or empty ones are skipped.

    Returns
    -------
    pandas.DataFrame
        The combined rows, with a fresh index.
    """
    out = base
    for extra in newer:
        if extra is None or extra.empty:
            continue
        ids = {run_identity(r) for _, r in extra.iterrows()}
        keep = [run_identity(r) not in ids for _, r in out.iterrows()]
        out = pd.concat([out[keep], extra], ignore_index=True)
    return out.reset_index(drop=True)


# --------------------------------------------------------------------------------------------------
# Flow sources: a law, or the data
# --------------------------------------------------------------------------------------------------
def dem_flow_curves(rows: pd.DataFrame) -> dict:
    """The DEM's own flow curve of each (C, K) series: key -> FlowCurve, or the reason (str) there is none.

    Replicas at one imposed I are averaged (weights 1/mu_err^2 where mu_err is known) at their mean I; the
    points are interpolated by :func:`continuum.flow_curve_from_points`.  Banded rows enter with their
    measured mu, the stress the cell selects: the DEM's flow curve at imposed mean I, as measured.

    Parameters
    ----------
    rows : pandas.DataFrame
        The compared rows (:func:`comparison_rows`), with I, mu and optionally series, I_imposed and mu_err.

    Returns
    -------
    dict
        (C, K) -> continuum.FlowCurve, or a str saying why there is none (a series with one inertial number).
    """
    curves = {}
    keys = rows["series"] if "series" in rows else pd.Series([series_key(r) for _, r in rows.iterrows()])
    for key in sorted(set(keys)):
        s = rows[(keys == key).to_numpy()]
        level = s["I_imposed"] if "I_imposed" in s and s["I_imposed"].notna().all() else s["I"].round(4)
        points = []
        for _, g in s.groupby(level.to_numpy()):
            w = (1.0 / g["mu_err"].to_numpy(float) ** 2 if "mu_err" in g and np.isfinite(g["mu_err"]).all()
                 and (g["mu_err"] > 0).all() else np.ones(len(g)))
            points.append((float(g["I"].mean()), float(np.sum(w * g["mu"].to_numpy(float)) / np.sum(w))))
        points.sort()
        if len(points) < 2:
            curves[key] = f"its (C, K) = ({key[0]:g}, {key[1]:g}) series has one inertial number only"
            continue
        I, mu = np.array(points).T
        curves[key] = flow_curve_from_points(I, mu, label=f"DEM flow curve (C={key[0]:g}, K={key[1]:g})")
    return curves


@dataclass
class FlowSource:
    """A named way to get a row's local flow curve.

    Attributes
    ----------
    name : str
        The source's name: the law's, or DATA_SOURCE.
    kind : str
        "law" or "data".
    flow : callable
        ``flow(row)`` returns a continuum.FlowCurve, or raises ValueError with the reason (outside the law's
        domain, no series).
    fit : rheology.fit.FitResult or None
        The fitted law of a "law" source.
    notes : callable or None
        ``notes(table)`` returns one str per row: where the row lies outside the fit's domain or data range.
    """

    name: str
    kind: str
    flow: Callable
    fit: FitResult | None = None
    notes: Callable | None = None


def law_source(fit: FitResult) -> FlowSource:
    """A fitted law at the row's C and K (its phi, alpha where the law needs them).

    Parameters
    ----------
    fit : rheology.fit.FitResult
        The fitted law.

    Returns
    -------
    FlowSource
        Of kind "law"; its `flow` raises ValueError where the row lacks an input the law needs or lies
        outside the law's domain.
    """
    law = fit._law()

    def flow(row):
        values = dict(fit.params)
        for name in law.extra_inputs:
            if name not in row or not np.isfinite(float(row[name])):
                raise ValueError(f"{law.name}: the row has no {name}")
            values[name] = float(row[name])
        I, C, K = float(row["I"]), float(row["C"]), float(row["K"])
        try:  # the law at the row itself: a row outside its domain says why
            law.mu(I, C, K, **values)
            law.dmu_dI(I, C, K, **values)
        except ValueError as exc:
            raise ValueError(f"{law.name} outside its domain at the row: {exc}") from None
        return flow_curve_from_law(law, C, K, values)

    def notes(table):
        if hasattr(fit, "domain_problems"):  # outside the law's domain or the fit's data range
            return fit.domain_problems(table).astype(str).to_numpy()
        return np.full(len(table), "")

    return FlowSource(fit.law, "law", flow, fit, notes)


def data_source(curves: dict) -> FlowSource:
    """The DEM's own flow curve of the row's series (:func:`dem_flow_curves`).

    Parameters
    ----------
    curves : dict
        (C, K) -> FlowCurve or the reason there is none, from :func:`dem_flow_curves`.

    Returns
    -------
    FlowSource
        Named DATA_SOURCE, of kind "data"; its `flow` raises ValueError where the row's series has no curve.
    """

    def flow(row):
        key = series_key(row)
        curve = curves.get(key)
        if curve is None:
            raise ValueError(f"no DEM flow curve of the (C, K) = ({key[0]:g}, {key[1]:g}) series")
        if isinstance(curve, str):
            raise ValueError(f"no DEM flow curve: {curve}")
        return curve

    return FlowSource(DATA_SOURCE, "data", flow)


# --------------------------------------------------------------------------------------------------
# One continuum prediction, and a cache of them
# --------------------------------------------------------------------------------------------------
def continuum_state(flow: FlowCurve, I: float, H: float, l: float, *, max_elements: int = MAX_ELEMENTS,
                    lever: bool = True) -> dict:
    """The continuum's steady state at mean I in a cell of period H with length l, as plain data.

    Linearly stable homogeneous flow (H <= L_c) is the steady state the solver reaches from noise, so it is
    returned without a solve (`solved` False); otherwise the steady solve (start "auto": a band at the
    equal-area plateaus, or noise) gives Delta v, the band width and the selected mu.  Also: the drive
    -I mu', L_c, the equal-area stress and plateaus, and the lever-rule flowing fraction f.  The mesh is
    continuum.steady.element_count's, capped at `max_elements` (the cost of a solve grows with it; the cap
    binds only where the creep or interface length is far below l).  `lever` False skips the equal-area
    rule where the flow is linearly stable (it costs a scan of the whole curve).

    Parameters
    ----------
    flow : continuum.FlowCurve
        The local flow curve mu(I).
    I : float
        The mean inertial number imposed.
    H : float
        The cell's period (d).
    l : float
        The regularisation length (d).
    max_elements : int
        The cap on P1 elements of the mesh.
    lever : bool
        Whether to compute the equal-area rule where the flow is linearly stable.

    Returns
    -------
    dict
        drive, L_c, unstable, mu_star, I_lo, I_hi, lever_fraction, no_binodal (why there is no equal-area
        stress, else ""), solved, delta_v, band_width (d; 0 when not banded), band_count, mu and cpu_s (the
        solve's process time, s).

    Raises
    ------
    continuum.ConvergenceError
        If the steady solve does not converge.
    ValueError
        If the solve leaves the law's domain.
    """
    drive = float(instability_drive(flow, I))
    L_c = continuum_critical_period(flow, I, l)
    out = {"drive": drive, "L_c": L_c, "unstable": bool(H > L_c), "mu_star": np.nan, "I_lo": np.nan,
           "I_hi": np.nan, "lever_fraction": np.nan, "no_binodal": "not computed (linearly stable)"}
    binodal = None
    if lever or out["unstable"]:
        try:
            binodal, out["no_binodal"] = equal_area_stress(flow), ""
        except ValueError as exc:
            out["no_binodal"] = str(exc)
    if binodal is not None:
        out.update(mu_star=binodal.mu, I_lo=binodal.I_lo, I_hi=binodal.I_hi)
        f = lever_fraction(I, binodal.I_lo, binodal.I_hi)
        out["lever_fraction"] = float(f) if 0.0 < f < 1.0 else np.nan
    if not out["unstable"]:
        out.update(solved=False, delta_v=0.0, band_width=0.0, band_count=0, mu=float(flow.mu(I)), cpu_s=0.0)
        return out
    started = time.process_time()
    state = solve_steady(flow, I, H, l, n_elements=min(element_count(flow, H, l, binodal), int(max_elements)))
    p = state.profile
    out.update(solved=True, delta_v=float(p.delta_v), band_width=float(p.band_width) if p.banded else 0.0,
               band_count=int(p.band_count), mu=float(p.mu), cpu_s=time.process_time() - started)
    return out


@dataclass
class SolveCache:
    """Continuum states already computed, keyed by (source, series or row, I, H, l): no solve twice.

    Attributes
    ----------
    states : dict
        Key -> the state of :func:`continuum_state`, or {"error": reason, "error_kind": "domain" or
        "convergence"}.
    solves : int
        The number of steady solves made.
    cpu_s : float
        The CPU time of the solves (process time, s: the machine may be shared).
    """

    states: dict = field(default_factory=dict)
    solves: int = 0
    cpu_s: float = 0.0

    def get(self, source: FlowSource, row, l: float, lever: bool | None = None) -> dict:
        """The state of `row` under `source` at length l, solved once and then read from the cache.

        Parameters
        ----------
        source : FlowSource
            The flow source.
        row : pandas.Series
            A compared row, with I, H, C, K (and class_dem, the law's extra inputs where present).
        l : float
            The regularisation length (d).
        lever : bool, optional
            Whether the equal-area rule of a stable row is computed (None: where the row is DEM-banded).

        Returns
        -------
        dict
            The state of :func:`continuum_state`, or {"error": reason, "error_kind": "domain" or
            "convergence"} where the flow source, the law's domain or the solve gives none.
        """
        if lever is None:
            lever = "class_dem" in row and row["class_dem"] == "banded"
        I, H = float(row["I"]), float(row["H"])
        where = series_key(row) if source.kind == "data" else (float(row["C"]), float(row["K"]))
        extra = () if source.fit is None else tuple(float(row[n]) for n in source.fit._law().extra_inputs
                                                     if n in row)
        key = (source.name, where, extra, round(I, 12), round(H, 9), round(float(l), 12), bool(lever))
        if key not in self.states:
            try:
                flow = source.flow(row)
            except ValueError as exc:
                self.states[key] = {"error": str(exc), "error_kind": "domain"}
            else:
                try:
                    state = continuum_state(flow, I, H, l, lever=bool(lever))
                    self.solves += int(state["solved"])
                    self.cpu_s += state["cpu_s"]
                except ConvergenceError as exc:
                    self.states[key] = {"error": f"did not converge: {exc}", "error_kind": "convergence"}
                except ValueError as exc:  # the solve left the law's domain (e.g. I_c >= 1 inside the band)
                    self.states[key] = {"error": f"the continuum left the law's domain: {exc}", "error_kind": "domain"}
                else:
                    self.states[key] = state
        return self.states[key]


def continuum_class(state: dict) -> str:
    """banded (Delta v > 0.15), homogeneous, or NO_PREDICTION where there is no state.

    Parameters
    ----------
    state : dict
        A state of :meth:`SolveCache.get`.

    Returns
    -------
    str
        "banded", "homogeneous" or NO_PREDICTION.
    """
    if "error" in state:
        return NO_PREDICTION
    return "banded" if state["delta_v"] > HOMOGENEOUS_DELTA_V else "homogeneous"


def predict(rows: pd.DataFrame, sources, l: float, cache: SolveCache | None = None,
            progress: Callable | None = None) -> pd.DataFrame:
    """One row per (source, compared row): the DEM's class and measurements beside the continuum's.

    Parameters
    ----------
    rows : pandas.DataFrame
        The compared rows (:func:`comparison_rows`).
    sources : sequence of FlowSource
        The flow sources.
    l : float
        The regularisation length (d).
    cache : SolveCache, optional
        The states already computed (a new cache when None).
    progress : callable, optional
        ``progress(done, total)`` after each prediction.

    Returns
    -------
    pandas.DataFrame
        Columns: source, kind, row (index into `rows`), run_id, I, C, K, C_series, K_series, H, class_dem,
        delta_v_dem, band_width_dem, band_width_err_dem, banded_fraction_dem, mu_dem, and the continuum's
        class_continuum, delta_v, band_width, mu, mu_star, lever_fraction, drive, L_c, unstable, solved,
        I_lo, I_hi, reason (why there is no prediction), note (the fit's domain_problems where it has them:
        outside its data range).
    """
    cache = cache if cache is not None else SolveCache()
    out = []
    total, done = len(rows) * len(sources), 0
    for source in sources:
        notes = source.notes(rows) if source.notes is not None else np.full(len(rows), "")
        for i, (_, row) in enumerate(rows.iterrows()):
            state = cache.get(source, row, l)
            record = {"source": source.name, "kind": source.kind, "row": i, "run_id": row["run_id"],
                      "I": float(row["I"]), "C": float(row["C"]), "K": float(row["K"]),
                      "C_series": row["series"][0], "K_series": row["series"][1], "H": float(row["H"]),
                      "class_dem": row["class_dem"], "delta_v_dem": float(row["delta_v_dem"]),
                      "band_width_dem": float(row.get("band_width", np.nan)),
                      "band_width_err_dem": float(row.get("band_width_err", np.nan)),
                      "banded_fraction_dem": float(row.get("banded_fraction", np.nan)),
                      "mu_dem": float(row["mu"]), "class_continuum": continuum_class(state),
                      "reason": state.get("error", ""), "note": str(notes[i] or "")}
            for name in ("delta_v", "band_width", "mu", "mu_star", "lever_fraction", "drive", "L_c", "unstable",
                         "solved", "I_lo", "I_hi"):
                record[name] = state.get(name, np.nan)
            out.append(record)
            done += 1
            if callable(progress):
                progress(done, total)
    return pd.DataFrame(out)


# --------------------------------------------------------------------------------------------------
# The held-out calibration of l
# --------------------------------------------------------------------------------------------------
def split_banded(rows: pd.DataFrame, seed: int = 0) -> tuple[list, list]:
    """The runs with a banded DEM row, shuffled with numpy's default_rng(seed) and cut in two.

    The calibration half has n // 2 runs, at least one when n >= 2.  Whole runs are split, so no run is in
    both halves.

    Parameters
    ----------
    rows : pandas.DataFrame
        The compared rows, with class_dem and run_id.
    seed : int
        The seed of the shuffle.

    Returns
    -------
    calibration : list of str
        The calibration runs' identities, sorted.
    test : list of str
        The test runs' identities, sorted.

    Raises
    ------
    ValueError
        If fewer than 2 runs have a banded DEM row.
    """
    runs = sorted(set(rows.loc[rows["class_dem"] == "banded", "run_id"]))
    if len(runs) < 2:
        raise ValueError(f"{len(runs)} banded DEM run(s): at least 2 are needed to calibrate l on one half "
                         "and test it on the other")
    order = np.random.default_rng(seed).permutation(len(runs))
    n_cal = len(runs) // 2
    calibration = sorted(runs[i] for i in order[:n_cal])
    test = sorted(runs[i] for i in order[n_cal:])
    return calibration, test


@dataclass(frozen=True)
class LengthCalibration:
    """The regularisation length l, how it was found, and the objective at each length tried.

    Attributes
    ----------
    l : float
        The regularisation length (d).
    source : str
        A sentence: "calibrated: ...", "set: ...", "assumed: ...".
    target : str
        The quantity matched, one of TARGETS.
    calibration_runs, test_runs : tuple of str
        The runs of the two halves (:func:`split_banded`).
    objective : pandas.DataFrame
        One row per length tried: l, objective and continuum_banded (the count of rows the continuum bands).
    at_bound : bool
        Whether l lies at an end of the range searched.
    """

    l: float
    source: str
    target: str = "delta_v"
    calibration_runs: tuple = ()
    test_runs: tuple = ()
    objective: pd.DataFrame = field(default_factory=pd.DataFrame)
    at_bound: bool = False


def _mismatch(state, row, target):
    if "error" in state:
        return math.nan
    if target == "delta_v":
        return state["delta_v"] - float(row["delta_v_dem"])
    return (state["band_width"] - float(row["band_width"])) / float(row["H"])


def calibrate_length(rows: pd.DataFrame, source: FlowSource, *, target: str = "delta_v",
                     cache: SolveCache | None = None, grid=LENGTH_GRID, rtol: float = 0.05,
                     max_refinements: int = 6) -> LengthCalibration:
    """l minimising sum_i m_i(l)^2 over the banded `rows` (the calibration half), for one flow source.

    m_i = Delta v_continuum - Delta v_DEM (`target` "delta_v") or (w_continuum - w_DEM)/H ("band_width",
    w = 0 where the continuum stays homogeneous).  The coarse `grid` is searched first, then the best
    bracket [l_{j-1}, l_{j+1}] by bounded Brent in ln l to a relative tolerance `rtol` (at most
    `max_refinements` more evaluations: each costs a solve per calibration row that bands).  Rows without a
    measured target, or whose continuum state fails, are left out of the sum.

    Parameters
    ----------
    rows : pandas.DataFrame
        The banded compared rows of the calibration half.
    source : FlowSource
        The flow source calibrated on.
    target : str
        "delta_v" or "band_width" (TARGETS).
    cache : SolveCache, optional
        The states already computed (a new cache when None).
    grid : sequence of float
        The coarse lengths searched first (d).
    rtol : float
        The relative tolerance of the refinement in l.
    max_refinements : int
        The most evaluations of the bounded refinement.

    Returns
    -------
    LengthCalibration
        The best l, its sentence, the target, the objective at each length tried and whether l is at an end
        of the grid (its calibration_runs and test_runs left empty).

    Raises
    ------
    ValueError
        If `target` is not one of TARGETS, the rows have no column of the target, or no row has it measured.
    """
    if target not in TARGETS:
        raise ValueError(f"target = {target!r} is not allowed; allowed: {', '.join(TARGETS)}")
    from scipy.optimize import minimize_scalar

    cache = cache if cache is not None else SolveCache()
    column = "delta_v_dem" if target == "delta_v" else "band_width"
    if column not in rows:
        raise ValueError(f"the calibration rows have no {column} column (target {target!r})")
    used = rows[np.isfinite(rows[column].to_numpy(float))]
    if used.empty:
        raise ValueError(f"no calibration row has a measured {column}")
    tried = {}

    def objective(l):
        l = float(l)
        if l not in tried:
            m = np.array([_mismatch(cache.get(source, row, l), row, target) for _, row in used.iterrows()])
            banded = sum(continuum_class(cache.get(source, row, l)) == "banded" for _, row in used.iterrows())
            tried[l] = (float(np.nansum(m**2)) if np.isfinite(m).any() else math.inf, int(banded))
        return tried[l][0]

    grid = sorted(float(g) for g in grid)
    values = [objective(l) for l in grid]
    j = int(np.argmin(values))
    lo, hi = grid[max(j - 1, 0)], grid[min(j + 1, len(grid) - 1)]
    best = grid[j]
    if hi > lo:
        result = minimize_scalar(lambda x: objective(math.exp(x)), bounds=(math.log(lo), math.log(hi)),
                                 method="bounded", options={"xatol": rtol, "maxiter": int(max_refinements)})
        candidate = float(math.exp(result.x))
        if objective(candidate) < objective(best):
            best = candidate
    table = pd.DataFrame([{"l": l, "objective": v[0], "continuum_banded": v[1]} for l, v in sorted(tried.items())])
    at_bound = best <= grid[0] * (1 + rtol) or best >= grid[-1] * (1 - rtol)
    what = "Delta v" if target == "delta_v" else "band width / H"
    sentence = (f"calibrated: l = {best:.3g} d, the least-squares match of the continuum's {what} to the DEM's "
                f"over {len(used)} banded row(s) of the calibration half, on the {source.name}"
                + (f" (at the end of the range searched, {grid[0]:g}-{grid[-1]:g} d)" if at_bound else ""))
    return LengthCalibration(best, sentence, target, objective=table, at_bound=at_bound)


# --------------------------------------------------------------------------------------------------
# Confusion matrices and widths
# --------------------------------------------------------------------------------------------------
def confusion_matrix(predictions: pd.DataFrame) -> pd.DataFrame:
    """Counts of DEM class against the continuum's over the given predictions of one source.

    Parameters
    ----------
    predictions : pandas.DataFrame
        Rows of :func:`predict`, with class_dem and class_continuum.

    Returns
    -------
    pandas.DataFrame
        Counts; index "DEM homogeneous", "DEM banded", "DEM intermittent"; columns "continuum banded",
        "continuum homogeneous", NO_PREDICTION.
    """
    table = pd.DataFrame(0, index=[f"DEM {c}" for c in DEM_CLASSES],
                         columns=[f"continuum {c}" for c in CONTINUUM_CLASSES] + [NO_PREDICTION])
    for dem, cont in zip(predictions["class_dem"], predictions["class_continuum"]):
        table.loc[f"DEM {dem}", cont if cont == NO_PREDICTION else f"continuum {cont}"] += 1
    return table


def scores(matrix: pd.DataFrame) -> dict:
    """Agreement, false bands and missed bands of a confusion matrix (decided rows with a prediction).

    Parameters
    ----------
    matrix : pandas.DataFrame
        A matrix of :func:`confusion_matrix`.

    Returns
    -------
    dict
        decided, agree, false_bands, missed_bands, found_bands, dem_bands, intermittent, no_prediction
        (counts); agreement (agree / decided); no_band_agreement, the agreement of the baseline that predicts
        no band anywhere on the same rows (the DEM's homogeneous share of them); and balanced_accuracy, the
        mean of the hit rate (bands found / DEM bands) and the rate of homogeneous rows predicted homogeneous,
        which is 1/2 for "no band anywhere" whatever the classes' shares.  Each rate is NaN when its rows are
        absent.
    """
    hit = int(matrix.loc["DEM banded", "continuum banded"])
    missed = int(matrix.loc["DEM banded", "continuum homogeneous"])
    false = int(matrix.loc["DEM homogeneous", "continuum banded"])
    right = int(matrix.loc["DEM homogeneous", "continuum homogeneous"])
    decided = hit + missed + false + right
    hit_rate, homogeneous_rate = _rate(hit, hit + missed), _rate(right, right + false)
    return {"decided": decided, "agree": hit + right, "false_bands": false, "missed_bands": missed,
            "found_bands": hit, "dem_bands": hit + missed,
            "intermittent": int(matrix.loc["DEM intermittent"].sum()),
            "no_prediction": int(matrix[NO_PREDICTION].sum()),
            "agreement": _rate(hit + right, decided), "no_band_agreement": _rate(right + false, decided),
            "balanced_accuracy": (hit_rate + homogeneous_rate) / 2}


def _rate(count: int, total: int) -> float:
    """count / total, NaN when there is nothing to count."""
    return count / total if total else math.nan


def band_widths(predictions: pd.DataFrame) -> pd.DataFrame:
    """The banded DEM rows, per source: the DEM's band width / H, the lever rule's flowing fraction f
    (the equal-area plateaus), and the continuum's band width / H at the same H; the DEM's banded fraction
    (the share of its short blocks that band, a time fraction) beside the continuum's class.

    Parameters
    ----------
    predictions : pandas.DataFrame
        Rows of :func:`predict`.

    Returns
    -------
    pandas.DataFrame
        One row per banded DEM row and source: source, run_id, I, C, K, H, width_dem, width_err_dem,
        lever_fraction, width_continuum, banded_fraction_dem, delta_v_dem, delta_v_continuum, class_continuum.
    """
    p = predictions[predictions["class_dem"] == "banded"]
    return pd.DataFrame({
        "source": p["source"], "run_id": p["run_id"], "I": p["I"], "C": p["C"], "K": p["K"], "H": p["H"],
        "width_dem": p["band_width_dem"] / p["H"], "width_err_dem": p["band_width_err_dem"] / p["H"],
        "lever_fraction": p["lever_fraction"], "width_continuum": p["band_width"] / p["H"],
        "banded_fraction_dem": p["banded_fraction_dem"], "delta_v_dem": p["delta_v_dem"],
        "delta_v_continuum": p["delta_v"], "class_continuum": p["class_continuum"]}).reset_index(drop=True)
