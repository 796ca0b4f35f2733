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
from .height_test import critical_periods, height_test, spec_points

logger = logging.getLogger(__name__)

HEIGHT_POINTS = ((0.1, 10.0, 1e-3), (0.02, 5.0, 1e-3))  # the two points of issue 19's height test


@dataclass
class BandingStudy:
    """Everything the banding section of the report shows (module docstring)."""

    rows: pd.DataFrame  # the DEM rows compared
    dropped: pd.DataFrame  # the others, with their reason
    mu_rule: str  # which column says mu is measured
    sources: list  # names: each law, then DATA_SOURCE
    length: LengthCalibration
    calibration_runs: list
    test_runs: list
    predictions: pd.DataFrame  # cohesive.verification.banding.predict, with a column `half` (calibration / test / other)
    widths: pd.DataFrame
    critical: pd.DataFrame  # L_c at the height points, per source
    height: pd.DataFrame | None  # the height test, None when the height runs are absent
    height_note: str
    height_spec: pd.DataFrame
    tables: list  # sentences: which tables entered
    solves: int = 0
    seconds: float = 0.0
    map_H: float = math.nan
    notes: list = field(default_factory=list)
    flow_sources: dict = field(default_factory=dict, repr=False)  # name -> cohesive.verification.banding.FlowSource
    solve_cpu_s: float = 0.0  # CPU time of the continuum solves

    def matrix(self, source: str, half: str = "test") -> pd.DataFrame:
        """The confusion matrix of one source over `half`: "test" (the rows of the test half's banded runs),
        "non-calibration" (every row not of a calibration run: the test half and all unbanded rows) or "all"."""
        p = self.predictions[self.predictions["source"] == source]
        return confusion_matrix(p[_half_mask(p, half)])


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
    intermittent runs); "non-calibration" is test and other together.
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
