"""The cell-height test of the continuum's critical period.

Linear stability of homogeneous plane shear in the fluidity model (continuum.stability, docs/equations.rst
C3) says that a shear-weakening flow (dmu/dI < 0) is unstable only in a cell taller than

    L_c = 2 pi l / (-I dmu/dI)^(1/2),

so a weakening flow in a cell of height H < L_c stays homogeneous.  The DEM runs of data/dem-height put
one banded point (I = 0.02, C = 5) and one weakening-but-homogeneous point (I = 0.1, C = 10) of the
K = 1e-3 grid in square cells of H ~ 50, 100 and 200 d: :func:`height_test` sets each run's DEM class and
Delta v beside the continuum's at the same H (every flow source: each law, the DEM's own flow curve) and
L_c.  This says whether the homogeneous weakening flows are stable because the cell is short (the DEM
bands once H > L_c), or because the local criterion is wrong (homogeneous at every H).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from continuum import FlowCurve, flow_curve_from_law
from rheology.domain import check_positive
from rheology.fit import FitResult

from .banding import SolveCache, comparison_rows, continuum_class, series_key

HEIGHT_SPEC = "data/dem-height/campaign.toml"  # relative to the repository (how reports name it)
_REPOSITORY = Path(__file__).resolve().parents[2]


def critical_period(flow: "FlowCurve | FitResult", I: float, C: float | None = None, K: float | None = None,
                    l: float = 0.5, *, values: dict | None = None) -> float:
    """L_c = 2 pi l / (-I dmu/dI)^(1/2), the shortest cell period in which homogeneous flow is unstable.

    Parameters
    ----------
    flow : FlowCurve or FitResult
        A flow curve mu(I) at fixed C and K (a law's, or the DEM's own), or a fit, taken at C and K.
    I : float
        Inertial number of the homogeneous flow (> 0).
    C, K : float, optional
        Cohesion number and softness: required with a fit, ignored with a flow curve.
    l : float
        Regularisation length in d (> 0).
    values : dict, optional
        Extra inputs of the fit's law (phi, alpha).

    Returns
    -------
    float
        L_c in d.

    Raises
    ------
    ValueError
        Where dmu/dI >= 0 (no weakening: no cell is unstable, there is no L_c), with the slope; or bad input.

    Examples
    --------
    >>> from continuum import example_flow_curve
    >>> round(critical_period(example_flow_curve(), 0.04, l=1.0), 2)
    31.42
    """
    check_positive("I", I)
    check_positive("l", l)
    if isinstance(flow, FitResult):
        if C is None or K is None:
            raise ValueError("C and K are required with a fit (the flow curve is the law at fixed C and K)")
        flow = flow_curve_from_law(flow._law(), C, K, {**flow.params, **dict(values or {})})
    slope = float(flow.dmu_dI(I))
    if not math.isfinite(slope):
        raise ValueError(f"dmu/dI = {slope} at I = {I:g} is not finite: no L_c")
    if slope >= 0.0:
        raise ValueError(f"no weakening at I = {I:g}: dmu/dI = {slope:.3g} >= 0, so homogeneous flow is stable in "
                         f"every cell and there is no critical period; L_c exists only where dmu/dI < 0")
    return 2.0 * math.pi * l / math.sqrt(-I * slope)


def critical_period_or_reason(flow: FlowCurve, I: float, l: float) -> tuple[float, str]:
    """:func:`critical_period` for tables: the reason in place of the error.

    Parameters
    ----------
    flow : continuum.FlowCurve
        The flow curve mu(I).
    I : float
        Inertial number of the homogeneous flow (> 0).
    l : float
        Regularisation length in d (> 0).

    Returns
    -------
    L_c : float
        L_c in d, NaN where there is none.
    reason : str
        "" or why there is no L_c.
    """
    try:
        return critical_period(flow, I, l=l), ""
    except ValueError as exc:
        return math.nan, str(exc)


def spec_points(path=None) -> pd.DataFrame:
    """The points of the height campaign's spec.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The campaign's spec (default: the repository's data/dem-height/campaign.toml).

    Returns
    -------
    pandas.DataFrame
        One row per point: I, C, K, N, seed, strain; empty if the spec is absent.
    """
    path = _REPOSITORY / HEIGHT_SPEC if path is None else Path(path)
    if not path.exists():
        return pd.DataFrame(columns=["I", "C", "K", "N", "seed", "strain"])
    from cohesive.campaign.spec import load_campaign

    campaign = load_campaign(path)
    return pd.DataFrame([{"I": p.I, "C": p.C, "K": p.K, "N": p.N, "seed": p.seed, "strain": p.strain}
                         for p in campaign.points])


def height_test(height_table: pd.DataFrame, sources, l: float, cache: SolveCache | None = None) -> pd.DataFrame:
    """One row per (DEM run of the height table, flow source): the DEM's class, Delta v and H beside the
    continuum's class and Delta v in a cell of the same H, and L_c (or why there is none).

    The DEM's own flow curve of a point is the series of the main table (the source carries it); the
    height runs themselves do not enter it.  Rows whose mu or class is not measured are kept with their
    reason in `dem_reason` and the DEM class they have.

    Parameters
    ----------
    height_table : pandas.DataFrame
        The DEM rows of the height runs.
    sources : sequence of cohesive.verification.banding.FlowSource
        The flow sources.
    l : float
        The regularisation length (d).
    cache : cohesive.verification.banding.SolveCache, optional
        The states already computed (a new cache when None).

    Returns
    -------
    pandas.DataFrame
        Columns I_point, C_point, K_point, N, H, run_id, class_dem, delta_v_dem, dem_reason, source,
        class_continuum, delta_v, L_c, reason; sorted by point, source and H.
    """
    cache = cache if cache is not None else SolveCache()
    rows, dropped, _ = comparison_rows(height_table)
    if len(dropped):
        extra = dropped.copy()
        extra["class_dem"] = (extra["banding_class"].astype(str) if "banding_class" in extra else "unknown")
        extra["series"] = [series_key(r) for _, r in extra.iterrows()]
        from .banding import dem_target, run_identity

        extra["run_id"] = [run_identity(r) for _, r in extra.iterrows()]
        extra["delta_v_dem"] = dem_target(extra).to_numpy()
        extra = extra.rename(columns={"reason": "dem_reason"})
        rows = pd.concat([rows.assign(dem_reason=""), extra], ignore_index=True)
    else:
        rows = rows.assign(dem_reason="")
    out = []
    for _, row in rows.iterrows():
        for source in sources:
            record = {"I_point": row.get("I_imposed", row["I"]), "C_point": row["series"][0],
                      "K_point": row["series"][1], "N": row.get("N", np.nan), "H": float(row["H"]),
                      "run_id": row["run_id"], "class_dem": row["class_dem"],
                      "delta_v_dem": float(row["delta_v_dem"]), "dem_reason": row["dem_reason"],
                      "source": source.name}
            if not np.isfinite(float(row["H"])):
                record.update(class_continuum="", delta_v=np.nan, L_c=np.nan, reason="no cell height H")
                out.append(record)
                continue
            try:
                flow = source.flow(row)
            except ValueError as exc:
                record.update(class_continuum="", delta_v=np.nan, L_c=np.nan, reason=str(exc))
                out.append(record)
                continue
            L_c, why = critical_period_or_reason(flow, float(row["I"]), l)
            state = cache.get(source, row, l)
            record.update(class_continuum=continuum_class(state), delta_v=state.get("delta_v", np.nan),
                          L_c=L_c, reason=state.get("error", why))
            out.append(record)
    columns = ["I_point", "C_point", "K_point", "N", "H", "run_id", "class_dem", "delta_v_dem", "dem_reason",
               "source", "class_continuum", "delta_v", "L_c", "reason"]
    return pd.DataFrame(out, columns=columns).sort_values(["I_point", "C_point", "source", "H"]).reset_index(drop=True)


def critical_periods(sources, points, l: float) -> pd.DataFrame:
    """L_c of each source at each point, with the reason where there is none.

    Parameters
    ----------
    sources : sequence of cohesive.verification.banding.FlowSource
        The flow sources.
    points : pandas.DataFrame
        Rows with I, C, K and, for the data source, the series.
    l : float
        The regularisation length (d).

    Returns
    -------
    pandas.DataFrame
        One row per (point, source): I, C, K, source, L_c (d; NaN where there is none) and reason.
    """
    out = []
    for _, row in points.iterrows():
        for source in sources:
            try:
                flow = source.flow(row)
            except ValueError as exc:
                L_c, why = math.nan, str(exc)
            else:
                L_c, why = critical_period_or_reason(flow, float(row["I"]), l)
            out.append({"I": float(row["I"]), "C": float(row["C"]), "K": float(row["K"]), "source": source.name,
                        "L_c": L_c, "reason": why})
    return pd.DataFrame(out)


OUTCOME_COLUMNS = ["source", "runs", "l_min", "l_min_run", "l_max", "l_max_run", "banded_without_weakening",
                   "undetermined", "l", "consistent", "outcome"]


def height_outcome(height: pd.DataFrame, l: float) -> pd.DataFrame:
    """Per flow source, the regularisation lengths at which L_c explains every DEM class of the height runs.

    L_c is proportional to l (:func:`critical_period`), so each decided DEM run bounds l whatever l the
    study used: a run banded at height H needs H > L_c, i.e. l < H l / L_c; a homogeneous run at a
    weakening point needs H <= L_c, i.e. l >= H l / L_c; a run banded where the source has no weakening
    (no L_c) is explained by no l at all.  The cell height explains the DEM's classes when l_min < l_max:
    otherwise a short cell does not explain why the homogeneous weakening flows stay homogeneous, and the local
    criterion is what fails.  Intermittent runs and runs without a measured class are left apart.

    Parameters
    ----------
    height : pandas.DataFrame
        :func:`height_test`'s rows (columns source, run_id, H, class_dem, dem_reason, L_c, reason).
    l : float
        The regularisation length the rows' L_c were computed with (d, > 0).

    Returns
    -------
    pandas.DataFrame
        One row per source, columns :data:`OUTCOME_COLUMNS`: the runs decided, the bounds l_min (0 when no
        homogeneous weakening run bounds it) and l_max (inf when no banded run does) with the run that sets
        each, the banded runs without weakening, the runs left undetermined (intermittent, unmeasured, or no
        L_c for a reason other than no weakening), l, whether some l explains every run, and a sentence.

    Examples
    --------
    >>> rows = pd.DataFrame({"source": ["s", "s"], "run_id": ["a", "b"], "H": [50.0, 200.0],
    ...                      "class_dem": ["banded", "homogeneous"], "dem_reason": ["", ""],
    ...                      "L_c": [30.0, 30.0], "reason": ["", ""]})
    >>> o = height_outcome(rows, 1.0).iloc[0]
    >>> round(float(o.l_min), 2), round(float(o.l_max), 2), bool(o.consistent)
    (6.67, 1.67, False)
    """
    check_positive("l", l)
    out = []
    for source, rows in height.groupby("source", sort=False):
        l_min, l_max, l_min_run, l_max_run = 0.0, math.inf, "", ""
        without, undetermined, runs = [], 0, 0
        for row in rows.itertuples():
            decided = row.class_dem in ("banded", "homogeneous") and not row.dem_reason
            weakening = math.isfinite(row.L_c) and row.L_c > 0
            no_weakening = not weakening and str(row.reason).startswith("no weakening")
            if not decided or not (weakening or no_weakening):
                undetermined += 1
                continue
            runs += 1
            if no_weakening:
                if row.class_dem == "banded":
                    without.append(f"{row.run_id} (H = {row.H:.3g} d)")
                continue
            bound = row.H * l / row.L_c
            if row.class_dem == "banded" and bound < l_max:
                l_max, l_max_run = bound, row.run_id
            elif row.class_dem == "homogeneous" and bound > l_min:
                l_min, l_min_run = bound, row.run_id
        consistent = runs > 0 and not without and l_min < l_max
        out.append({"source": source, "runs": runs, "l_min": l_min, "l_min_run": l_min_run, "l_max": l_max,
                    "l_max_run": l_max_run, "banded_without_weakening": "; ".join(without),
                    "undetermined": undetermined, "l": l, "consistent": consistent,
                    "outcome": _outcome_sentence(source, runs, l_min, l_min_run, l_max, l_max_run, without, l)})
    return pd.DataFrame(out, columns=OUTCOME_COLUMNS)


def _outcome_sentence(source, runs, l_min, l_min_run, l_max, l_max_run, without, l) -> str:
    if runs == 0:
        return f"{source}: no height run decides (none banded or homogeneous with an L_c or its absence)"
    if without:
        return (f"{source}: the DEM bands in {', '.join(without)} where {source} has no weakening (no L_c): no "
                f"cell height explains a band there")
    need_min = f"the homogeneous runs need l >= {l_min:.3g} d ({l_min_run})" if l_min_run else ""
    need_max = f"the banded runs need l < {l_max:.3g} d ({l_max_run})" if l_max_run else ""
    needs = " and ".join(n for n in (need_min, need_max) if n)
    if l_min >= l_max:
        return (f"{source}: no l explains the DEM's classes by the cell height: {needs}, a factor "
                f"{l_min / l_max:.3g} apart (for one l to meet both, the slopes -I dmu/dI that set them would "
                f"have to be off by a factor {(l_min / l_max) ** 2:.3g}); a short cell does not explain why the "
                f"homogeneous weakening flows stay homogeneous: with this flow curve the local criterion (linear "
                f"instability of homogeneous flow where mu falls with I) fails")
    where = "inside" if l_min <= l < l_max else "outside"
    return (f"{source}: the cell height explains every decided run for {l_min:.3g} <= l < {l_max:.3g} d ({needs}); "
            f"the l used, {l:.3g} d, is {where} that range")
