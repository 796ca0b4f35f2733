"""The bootstrap over runs: resample the rows of a table with replacement, recompute a statistic on each.

Each row of a DEM table is one run (its own simulation), so the resampling unit is the run (case
resampling); `unit="series"` draws whole (C, K) series instead, for data whose rows within a series are
correlated (docs/equations.rst, S3: with few series the intervals come out too narrow).  The generator
is seeded, so a bootstrap is reproducible.  A statistic that raises ValueError on a resample (a refit
that cannot be done on it) is counted as failed, never dropped in silence.

For an ML variance-like quantity such as the error floor the resamples' fits see about 63 % distinct
runs, so their floors come out low (by about p/N_distinct) and too tightly spread: the bias-corrected
interval of :func:`percentile_interval` recentres them, but on synthetic tables (Macaulay's law, 105 rows,
a 3 % floor) the 95 % interval of the floor still covered the true floor in only 7 of 10 tables, while
the Gauss-Newton stderr of the fit matched the floor's spread over 40 tables.  Read the floor's interval
as a lower bound on its uncertainty; the law's parameters' intervals covered in 8 to 10 of 10.

One set of resamples serves everything: :func:`bootstrap` returns the per-resample values, and
:func:`percentile_interval`, :func:`parameter_intervals` and :func:`win_shares` turn them into parameter
intervals and how often each law is best.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.stats import norm

from .error_model import akaike_weights
from .fit import FLOOR, fit_law
from .selection import series_keys
from .table import validate_table

logger = logging.getLogger(__name__)

UNITS = ("run", "series")
REFIT_TOL = 1e-6  # solver tolerance of the refits from a warm start (see rheology.fit.fit_law)


def resample_indices(table: pd.DataFrame, B: int, seed: int = 0, unit: str = "run") -> list[np.ndarray]:
    """B arrays of row indices, each a resample with replacement of the table's runs (or whole series).

    Parameters
    ----------
    table : pandas.DataFrame
        The rows.
    B : int
        Number of resamples.
    seed : int
        Seed of numpy's default_rng.
    unit : {"run", "series"}
        Draw runs (rows), or whole (C, K) series.

    Returns
    -------
    list of numpy.ndarray
        Row indices of each resample.
    """
    if unit not in UNITS:
        raise ValueError(f"bootstrap unit '{unit}' is unknown; allowed: {list(UNITS)}")
    if int(B) != B or B < 1:
        raise ValueError(f"B = {B} is out of range; allowed: an integer >= 1")
    rng = np.random.default_rng(seed)
    n = len(table)
    if unit == "run":
        return [rng.integers(0, n, n) for _ in range(int(B))]
    keys = series_keys(table)
    names = sorted(set(keys))
    members = [np.flatnonzero(keys == name) for name in names]
    return [np.concatenate([members[i] for i in rng.integers(0, len(names), len(names))]) for _ in range(int(B))]


@dataclass
class BootstrapRuns:
    """The values of a statistic on B resamples; None where it failed (its message in `errors`)."""

    B: int
    seed: int
    unit: str
    values: list = field(repr=False)
    errors: list = field(default_factory=list)  # (resample number, message)

    @property
    def failed(self) -> int:
        return len(self.errors)

    @property
    def ok(self) -> list:
        return [v for v in self.values if v is not None]

    def describe(self) -> str:
        return f"{self.B} resamples of {self.unit}s (seed {self.seed}), {self.failed} failed"


def bootstrap(table: pd.DataFrame, statistic, *, B: int = 200, seed: int = 0, unit: str = "run",
              progress=None) -> BootstrapRuns:
    """statistic(resampled table) on B seeded resamples.

    Parameters
    ----------
    table : pandas.DataFrame
        The rows.
    statistic : callable
        ``statistic(resampled_table)``; a ValueError marks the resample failed (kept, never dropped).
    B, seed : int
        Number of resamples and their seed.
    unit : {"run", "series"}
        What is drawn with replacement.
    progress : callable, optional
        ``progress(done, B)`` after each resample.

    Returns
    -------
    BootstrapRuns
        The values (None where failed) and the failures' messages.
    """
    values, errors = [], []
    for i, idx in enumerate(resample_indices(table, B, seed, unit)):
        try:
            values.append(statistic(table.iloc[idx].reset_index(drop=True)))
        except ValueError as exc:
            values.append(None)
            errors.append((i, str(exc)))
            logger.info("bootstrap resample %d failed: %s", i, exc)
        if progress is not None:
            progress(i + 1, B)
    return BootstrapRuns(int(B), int(seed), unit, values, errors)


def percentile_interval(values, level: float = 0.95, estimate: float | None = None) -> tuple[float, float]:
    """The central `level` percentile interval of the finite values (NaN, NaN if there are none).

    With `estimate` (the value on the full data) it is Efron's bias-corrected percentile interval: the
    percentiles are shifted by z0 = Phi^-1(share of values below the estimate).  For an ML variance-like
    quantity such as the error floor the resamples (with repeated runs) come out low, and the plain
    percentile interval would sit below the estimate; for a symmetric distribution z0 = 0 and the two
    intervals agree."""
    values = np.asarray([v for v in values if v is not None], dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return float("nan"), float("nan")
    tails = np.array([(1 - level) / 2, 1 - (1 - level) / 2])
    if estimate is not None and np.isfinite(estimate):
        below = (np.sum(values < estimate) + 0.5 * np.sum(values == estimate)) / values.size
        z0 = norm.ppf(np.clip(below, 1 / (values.size + 1), values.size / (values.size + 1)))
        tails = norm.cdf(2 * z0 + norm.ppf(tails))
    low, high = np.percentile(values, 100 * tails)
    return float(low), float(high)


def parameter_intervals(fits, level: float = 0.95, reference=None) -> dict:
    """name -> interval over the successful fits in `fits` (FitResults or None), bias-corrected about the
    `reference` fit's values when given (:func:`percentile_interval`); the floor is included when fitted."""
    good = [f for f in fits if f is not None and f.success]
    if not good:
        return {}
    names = [p for p in good[0].params if p not in good[0].fixed]
    point = (lambda p: None) if reference is None else (lambda p: reference.params.get(p))  # noqa: E731
    out = {p: percentile_interval([f.params[p] for f in good], level, point(p)) for p in names}
    if good[0].floor_fitted:
        out[FLOOR] = percentile_interval([f.floor for f in good], level,
                                         None if reference is None else reference.floor)
    return out


def win_shares(criteria) -> dict[str, float]:
    """law -> share of resamples in which it has the lowest criterion (AICc), from a list of dicts
    law -> criterion; a resample where any law is missing (failed) is left out."""
    complete = [c for c in criteria if c is not None and all(v is not None and np.isfinite(v) for v in c.values())]
    if not complete:
        return {}
    laws = list(complete[0])
    wins = {law: 0 for law in laws}
    for c in complete:
        wins[min(c, key=c.get)] += 1
    return {law: wins[law] / len(complete) for law in laws}


def mean_weights(criteria) -> dict[str, float]:
    """law -> mean Akaike weight over the complete resamples."""
    complete = [c for c in criteria if c is not None and all(v is not None and np.isfinite(v) for v in c.values())]
    if not complete:
        return {}
    laws = list(complete[0])
    w = np.array([akaike_weights([c[law] for law in laws]) for c in complete])
    return dict(zip(laws, w.mean(axis=0)))


def bootstrap_laws(table: pd.DataFrame, fits: dict, *, error_model=None, B: int = 200, seed: int = 0,
                   unit: str = "run", level: float = 0.95, progress=None) -> BootstrapRuns:
    """Refit the laws of `fits` (law -> FitResult on the validated `table`) on B resamples, from warm
    starts; fills each fit's `intervals` (percentile, at `level`) and `bootstrap` (B, failed refits,
    unit) and returns the runs, whose values are dicts law -> FitResult or None (failed refit)."""
    def refit(sample):
        out = {}
        for law, full in fits.items():
            try:
                fit = fit_law(sample, full._law(), error_model=error_model, tol=REFIT_TOL,
                              initial=full.starting_point(), fixed={k: full.params[k] for k in full.fixed})
            except ValueError:
                fit = None
            out[law] = fit if fit is not None and fit.success else None
        return out

    runs = bootstrap(table, refit, B=B, seed=seed, unit=unit, progress=progress)
    for law, full in fits.items():
        sample_fits = [None if v is None else v[law] for v in runs.values]
        full.intervals = parameter_intervals(sample_fits, level, reference=full)
        full.interval_level = level
        full.bootstrap = {"B": runs.B, "failed": sum(f is None for f in sample_fits), "unit": unit, "seed": seed}
    return runs


def aicc_of(runs: BootstrapRuns) -> list:
    """Per resample, law -> AICc (None for a failed refit), for :func:`win_shares`."""
    return [None if v is None else {law: (None if f is None else f.aicc) for law, f in v.items()} for v in runs.values]


def bootstrap_fit(table: pd.DataFrame, name, *, error_model=None, fixed=None, B: int = 200, seed: int = 0,
                  unit: str = "run", level: float = 0.95, progress=None):
    """fit_law on the table and on B resamples of it: the full fit with `intervals` and `bootstrap` filled.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows in the schema of :mod:`rheology.table`.
    name : str or Law
        The law.
    error_model : ErrorModel, optional
        How rows are weighted (default: mu_err plus a fitted relative floor).
    fixed : dict or sequence of str, optional
        Parameters held fixed (as in :func:`rheology.fit.fit_law`).
    B : int
        Number of resamples.
    seed : int
        Seed of the resampling.
    unit : {"run", "series"}
        What is drawn with replacement: rows, or whole (C, K) series.
    level : float
        Coverage of the bias-corrected percentile intervals.
    progress : callable, optional
        ``progress(done, B)`` after each resample.

    Returns
    -------
    FitResult
        The fit to the whole table, its `intervals` (name -> (low, high), the floor included) and
        `bootstrap` (B, failed refits, unit) filled; its report shows them.
    """
    table = validate_table(table)
    full = fit_law(table, name, error_model=error_model, fixed=fixed)
    bootstrap_laws(table, {full.law: full}, error_model=error_model, B=B, seed=seed, unit=unit, level=level,
                   progress=progress)
    return full


__all__ = ["bootstrap", "BootstrapRuns", "resample_indices", "percentile_interval", "parameter_intervals",
           "win_shares", "mean_weights", "bootstrap_fit", "bootstrap_laws", "aicc_of", "UNITS", "REFIT_TOL"]
