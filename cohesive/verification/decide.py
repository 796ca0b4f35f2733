"""The verdicts of one table in one call: analyse the data, bootstrap the runs, run the robustness
variants, decide every claim and the ranking.  `cohesive verify` calls it; so can a notebook or a test.

One set of resampled analyses serves the parameter intervals, the win shares, the figure-1 intervals and
every claim (docs/equations.rst, S3: reuse the resamples; count the failures).
"""
from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from rheology.bootstrap import BootstrapRuns, bootstrap, parameter_intervals, percentile_interval, win_shares

from .analysis import Analysis, analyse
from .claims import Context, evaluate_claims, regime_split
from .robustness import FLOORS, Robustness, headline, robustness


@dataclass
class Decision:
    """Everything decided on one table."""

    data: Analysis  # the analysis of the data (fitted floor)
    runs: BootstrapRuns  # values: the Analysis of each resample (None: failed)
    robustness: Robustness
    verdicts: list  # cohesive.verification.claims.Verdict, one per claim
    context: Context  # the regime split (I_1's interval)
    win_shares: dict  # law -> share of resamples where it has the lowest AICc
    best: str | None  # the best law when the ranking is decided, else None
    headline: str


def decide_claims(table: pd.DataFrame, laws, *, error_model=None, B=200, seed=0, floors=FLOORS, leave_out=True,
                  fits=None, cv_fits=None, series=None, progress=None) -> Decision:
    """Decide the claims and the ranking on a validated table of the rows to fit.

    `fits` (law -> FitResult on `table`, e.g. from `rheology.compare.compare`) are reused for the data;
    `cv_fits` (series label -> {law: FitResult}) from a leave-one-series-out cross-validation are reused
    for the leave-one-out variants; `series` (rheology.selection.series_keys of `table`), where given, names
    the series they leave out.  Each fit of `fits` gets its bootstrap `intervals`, and the figure-1
    fit its intervals of b and I_1.  `progress(stage, done, total)` for the stages 'bootstrap' and
    'robustness'."""
    stage = (lambda name: None) if progress is None else (lambda name: lambda d, t: progress(name, d, t))
    laws = list(laws)
    data = analyse(table, laws, error_model=error_model, fits=fits)
    runs = bootstrap(table, lambda sample: analyse(sample, laws, error_model=error_model, reference=data), B=B,
                     seed=seed, progress=stage("bootstrap"))
    for law, fit in [*data.fits.items(), ("roy (a = 1.47)", data.roy_published)]:
        if fit is None:
            continue
        sample_fits = [None if a is None else (a.roy_published if law == "roy (a = 1.47)" else a.fits.get(law))
                       for a in runs.values]
        fit.intervals = parameter_intervals(sample_fits, reference=fit)
        fit.bootstrap = {"B": runs.B, "failed": sum(f is None for f in sample_fits), "unit": runs.unit,
                         "seed": runs.seed}
    if data.softness is not None:
        data.softness.intervals = parameter_intervals([None if a is None else a.softness for a in runs.values])
    if data.slope_fit is not None:
        data.slope_fit.intervals = {
            name: percentile_interval([getattr(a.slope_fit, name) for a in runs.ok if a.slope_fit is not None],
                                      estimate=getattr(data.slope_fit, name)) for name in ("b", "I_1")}
    shares = win_shares([None if a is None else a.aicc for a in runs.values])
    robust = robustness(table, laws, data, floors=floors, leave_out=leave_out, cv_fits=cv_fits, series=series,
                        progress=stage("robustness"))
    context = regime_split(data, runs.values)
    verdicts = evaluate_claims(data, runs.values, robust.variants, laws=set(data.fits), context=context)
    best, text = headline(data, robust.ranking, shares)
    return Decision(data, runs, robust, verdicts, context, shares, best, text)


__all__ = ["Decision", "decide_claims"]
