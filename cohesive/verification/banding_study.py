"""The banding study of `cohesive verify`: the continuum's banding prediction tested against the DEM.

:func:`banding_study` runs the comparison of :mod:`cohesive.verification.banding` on a table and the
fitted laws (the held-out l, the confusion matrices of every law and of the DEM's own flow curve, band
widths against the lever rule) and the cell-height test of :mod:`cohesive.verification.height_test`;
:mod:`cohesive.verification.report` draws its figure and writes its section of report.md.
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd

from .banding import (
    LengthCalibration,
    SolveCache,
    band_widths,
    calibrate_length,
    combine_tables,
    comparison_rows,
    confusion_matrix,
    data_source,
    dem_flow_curves,
    law_source,
    predict,
    split_banded,
)
from .height_test import critical_periods, height_outcome, height_test, spec_points

logger = logging.getLogger(__name__)

HEIGHT_POINTS = ((0.1, 10.0, 1e-3), (0.02, 5.0, 1e-3))  # the (I, C, K) points of the cell-height test


@dataclass
class BandingStudy:
    """Everything the banding section of the report shows (module docstring).

    Attributes
    ----------
    rows : pandas.DataFrame
        The DEM rows compared (:func:`cohesive.verification.banding.comparison_rows`).
    dropped : pandas.DataFrame
        The other rows, with their reason.
    mu_rule : str
        Which column says mu is measured.
    sources : list of str
        The flow sources' names: each law, then DATA_SOURCE.
    length : cohesive.verification.banding.LengthCalibration
        The regularisation length l and how it was found.
    calibration_runs, test_runs : list of str
        The banded runs of the two halves.
    predictions : pandas.DataFrame
        :func:`cohesive.verification.banding.predict`'s rows, with a column `half` (calibration / test /
        other).
    widths : pandas.DataFrame
        :func:`cohesive.verification.banding.band_widths` of the predictions.
    critical : pandas.DataFrame
        L_c at the height points, per source (:func:`cohesive.verification.height_test.critical_periods`).
    height : pandas.DataFrame or None
        The height test, None when the height runs are absent.
    height_note : str
        Why there is no height test ("" when there is one).
    height_spec : pandas.DataFrame
        The height campaign's points (:func:`cohesive.verification.height_test.spec_points`, or the one given).
    tables : list of str
        Sentences: which tables entered.
    solves : int
        The number of continuum steady solves.
    seconds : float
        The wall time of the study (s).
    map_H : float
        The median cell height of the compared rows (d).
    notes : list of str
        Sentences for the report (e.g. why there is no held-out calibration).
    flow_sources : dict
        Name -> :class:`cohesive.verification.banding.FlowSource`.
    solve_cpu_s : float
        The CPU time of the continuum solves (s).
    """

    rows: pd.DataFrame
    dropped: pd.DataFrame
    mu_rule: str
    sources: list
    length: LengthCalibration
    calibration_runs: list
    test_runs: list
    predictions: pd.DataFrame
    widths: pd.DataFrame
    critical: pd.DataFrame
    height: pd.DataFrame | None
    height_note: str
    height_spec: pd.DataFrame
    tables: list
    solves: int = 0
    seconds: float = 0.0
    map_H: float = math.nan
    notes: list = field(default_factory=list)
    flow_sources: dict = field(default_factory=dict, repr=False)
    solve_cpu_s: float = 0.0

    def matrix(self, source: str, half: str = "test") -> pd.DataFrame:
        """The confusion matrix of one source over `half`.

        Parameters
        ----------
        source : str
            The flow source's name (one of `sources`).
        half : str
            "test" (the rows of the test half's banded runs), "non-calibration" (every row not of a calibration
            run: the test half and all unbanded rows), "calibration" or "all".

        Returns
        -------
        pandas.DataFrame
            The counts of :func:`cohesive.verification.banding.confusion_matrix`.

        Raises
        ------
        ValueError
            If `half` is not one of those allowed.
        """
        p = self.predictions[self.predictions["source"] == source]
        return confusion_matrix(p[_half_mask(p, half)])

    def disagreements(self, source: str, half: str = "non-calibration") -> str:
        """Where one source and the DEM disagree over `half`: the false bands (the continuum bands, the DEM
        is homogeneous) and the missed ones (the DEM bands, the continuum does not), each with its range of
        I and C and what the linear stability said (H > L_c: the flow weakens and the cell is tall enough;
        else no weakening, -I dmu/dI <= 0, or a cell shorter than L_c).

        Parameters
        ----------
        source : str
            The flow source's name.
        half : str
            As in :meth:`matrix`.

        Returns
        -------
        str
            One sentence ("" when they agree on every decided row).
        """
        p = self.predictions[self.predictions["source"] == source]
        p = p[_half_mask(p, half)]
        parts = []
        for name, dem, continuum in (("false band", "homogeneous", "banded"), ("missed band", "banded",
                                                                             "homogeneous")):
            rows = p[(p["class_dem"] == dem) & (p["class_continuum"] == continuum)]
            if not len(rows):
                continue
            drive = pd.to_numeric(rows["drive"], errors="coerce")
            unstable = rows["unstable"].astype("boolean").fillna(False).astype(bool)
            why = {"H > L_c": int(unstable.sum()),
                   "no weakening": int(((drive <= 0) | drive.isna()).sum()),
                   "H <= L_c": int((~unstable & (drive > 0)).sum())}
            said = ", ".join(f"{n} {k}" for k, n in why.items() if n)
            plural = "s" if len(rows) > 1 else ""
            parts.append(f"{len(rows)} {name}{plural} at I = {_span(rows['I'])}, C = {_span(rows['C'])} ({said})")
        return "; ".join(parts)

    def best_length(self, source: str) -> dict:
        """The most rows linear stability alone can class right with one l, whatever l: an in-sample upper
        bound on any calibration of l for the local criterion (docs/equations.rst C3).

        L_c is proportional to l, so each decided row (DEM banded or homogeneous, with an L_c or none)
        agrees for l on one side of its threshold t = H l_study / L_c: a banded row for l < t, a homogeneous
        row for l >= t (t = 0 where the flow does not weaken: homogeneous rows always agree, banded never).
        The agreement is a step function of l; its maximum over l is taken on every row of the source
        (calibration half included: a bound, not a prediction).

        Parameters
        ----------
        source : str
            The flow source's name.

        Returns
        -------
        dict
            rows (decided), best (the most rows classed right), l_lo and l_hi (the lengths that reach it:
            l_lo <= l < l_hi, d), at_l (the rows classed right at the study's l), l (the study's l), never
            (the rows "no band anywhere" classes right: the homogeneous ones), and sentence.
        """
        p = self.predictions[self.predictions["source"] == source]
        L_c = pd.to_numeric(p["L_c"], errors="coerce")
        keep = p["class_dem"].isin(["banded", "homogeneous"]).to_numpy() & L_c.notna().to_numpy()
        p, L_c = p[keep], L_c[keep]
        l = float(self.length.l)
        banded = (p["class_dem"] == "banded").to_numpy()
        t = (p["H"].to_numpy(dtype=float) * l / L_c.to_numpy(dtype=float))  # 0 where L_c = inf
        n = len(t)
        if n == 0:
            return {"rows": 0, "best": 0, "l_lo": math.nan, "l_hi": math.nan, "at_l": 0, "l": l, "never": 0,
                    "sentence": f"{source}: no decided row has an L_c or its absence"}

        def right(length):
            return int(np.sum(np.where(banded, length < t, length >= t)))

        edges = np.unique(np.concatenate([[0.0], t[np.isfinite(t)]]))
        scores = [right(edge) for edge in edges]
        k = int(np.argmax(scores))
        best = scores[k]
        l_lo, l_hi = float(edges[k]), float(edges[k + 1]) if k + 1 < len(edges) else math.inf
        at_l, never = right(l), int(np.sum(~banded))
        sentence = (f"{source}: by linear stability alone, the best single l ({l_lo:.3g} <= l < {l_hi:.3g} d) "
                    f"classes {best} of {n} decided rows right ({100 * best / n:.0f} %; l = {l:.3g} d: {at_l}; "
                    f"'no band anywhere': {never}); no calibration of l does better"
                    + (", and none beats predicting no band at all" if best <= never else ""))
        return {"rows": n, "best": best, "l_lo": l_lo, "l_hi": l_hi, "at_l": at_l, "l": l, "never": never,
                "sentence": sentence}

    def height_outcome(self) -> pd.DataFrame | None:
        """Per source, the l at which L_c explains every height run's DEM class
        (:func:`cohesive.verification.height_test.height_outcome`); None without height runs.

        Returns
        -------
        pandas.DataFrame or None
        """
        return None if self.height is None else height_outcome(self.height, self.length.l)


def _span(values) -> str:
    """'a-b' of the lowest and highest value to 2 figures, or 'a' where they print the same."""
    low, high = f"{values.min():.2g}", f"{values.max():.2g}"
    return low if low == high else f"{low}-{high}"


def _half_mask(p, half):
    if half == "all":
        return np.ones(len(p), dtype=bool)
    if half == "non-calibration":
        return (p["half"] != "calibration").to_numpy()
    if half == "test":
        return (p["half"] == "test").to_numpy()
    if half == "calibration":
        return (p["half"] == "calibration").to_numpy()
    raise ValueError(f"half = {half!r} is not allowed; allowed: test, non-calibration, all")


def banding_study(table: pd.DataFrame, fits: dict, *, banded_table: pd.DataFrame | None = None,
                  height_table: pd.DataFrame | None = None, height_spec: pd.DataFrame | None = None,
                  length: float | None = None, target: str = "delta_v", seed: int = 0,
                  progress: Callable | None = None) -> BandingStudy:
    """The banding comparison of `table` (with `banded_table`'s runs replacing their rows, when given) for
    every fit in `fits` and the DEM's own flow curve, with l calibrated on half of the banded runs (or set
    to `length`), and the height test on `height_table` (when given).

    The split of the banded runs is seeded by `seed`; each prediction's `half` is "calibration" (a row of a
    calibration run), "test" (a row of a test run) or "other" (every other row: homogeneous and
    intermittent runs); "non-calibration" is test and other together.  With fewer than two banded runs there
    is no held-out calibration (a note says so) and l is continuum.steady.DEFAULT_LENGTH unless `length` is
    given.

    Parameters
    ----------
    table : pandas.DataFrame
        The DEM rows.
    fits : dict
        Law name -> FitResult, or None (skipped).
    banded_table : pandas.DataFrame, optional
        Rows of the banded runs run further, replacing the main table's rows of the same runs.
    height_table : pandas.DataFrame, optional
        The rows of the cell-height runs.
    height_spec : pandas.DataFrame, optional
        The height campaign's points (default :func:`cohesive.verification.height_test.spec_points`).
    length : float, optional
        The regularisation length l (d), set instead of calibrated.
    target : str
        The quantity l is calibrated on: "delta_v" or "band_width".
    seed : int
        The seed of the split of the banded runs.
    progress : callable, optional
        ``progress(done, total)`` after each prediction.

    Returns
    -------
    BandingStudy
        The compared rows, l, the predictions, the widths and the height test.

    Raises
    ------
    ValueError
        If no DEM row has a measured mu and banding class.
    """
    started = time.perf_counter()
    tables = ["the main table"]
    if banded_table is not None:
        tables.append(f"{len(banded_table)} rows of the banded runs to strain 40 (data/dem-banded), replacing the "
                      "main table's rows of the same runs")
    combined = combine_tables(table, banded_table)
    rows, dropped, rule = comparison_rows(combined)
    if rows.empty:
        raise ValueError("no DEM row has a measured mu and banding class to compare with the continuum")
    curves = dem_flow_curves(rows)
    sources = [law_source(fit) for fit in fits.values() if fit is not None] + [data_source(curves)]
    data = sources[-1]
    cache = SolveCache()
    notes = []
    try:
        calibration_runs, test_runs = split_banded(rows, seed)
    except ValueError as exc:
        calibration_runs, test_runs = [], sorted(set(rows.loc[rows["class_dem"] == "banded", "run_id"]))
        notes.append(f"No held-out calibration: {exc}.")
    if length is not None:
        calibration = LengthCalibration(float(length), f"set: l = {length:g} d (not calibrated)", target)
    elif calibration_runs:
        cal_rows = rows[rows["run_id"].isin(calibration_runs) & (rows["class_dem"] == "banded")]
        calibration = calibrate_length(cal_rows, data, target=target, cache=cache)
    else:
        from continuum.steady import DEFAULT_LENGTH

        calibration = LengthCalibration(DEFAULT_LENGTH, f"assumed: l = {DEFAULT_LENGTH:g} d (too few banded "
                                        "runs to calibrate)", target)
    calibration = LengthCalibration(calibration.l, calibration.source, calibration.target, tuple(calibration_runs),
                                    tuple(test_runs), calibration.objective, calibration.at_bound)
    predictions = predict(rows, sources, calibration.l, cache, progress)
    predictions["half"] = np.where(predictions["run_id"].isin(calibration_runs), "calibration",
                                   np.where(predictions["run_id"].isin(test_runs), "test", "other"))
    widths = band_widths(predictions)
    points = _height_rows(rows)
    critical = critical_periods(sources, points, calibration.l) if len(points) else pd.DataFrame()
    spec = height_spec if height_spec is not None else spec_points()
    if height_table is None or height_table.empty:
        height, height_note = None, "height runs not yet available"
    else:
        height, height_note = height_test(height_table, sources, calibration.l, cache), ""
    H = float(np.median(rows["H"]))
    study = BandingStudy(rows, dropped, rule, [s.name for s in sources], calibration, calibration_runs, test_runs,
                        predictions, widths, critical, height, height_note, spec, tables, cache.solves,
                         time.perf_counter() - started, H, notes, {s.name: s for s in sources})
    study.solve_cpu_s = cache.cpu_s
    return study


def _height_rows(rows):
    """One compared row per height point (the first run of its series at its imposed I), where present."""
    picked = []
    for I, C, K in HEIGHT_POINTS:
        level = rows["I_imposed"] if "I_imposed" in rows else rows["I"].round(3)
        mask = (np.isclose(level, I, rtol=0.05) & np.array([np.isclose(s[0], C, rtol=1e-3) and
                                                            np.isclose(s[1], K, rtol=1e-3) for s in rows["series"]]))
        if mask.any():
            picked.append(rows[mask].sort_values("run_id").iloc[0])
    return pd.DataFrame(picked)


__all__ = ["BandingStudy", "banding_study", "HEIGHT_POINTS"]
