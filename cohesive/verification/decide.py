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
    """Everything decided on one table.

    Attributes
    ----------
    data : Analysis
        The analysis of the data (the floor fitted).
    runs : rheology.bootstrap.BootstrapRuns
        The bootstrap; its values are the Analysis of each resample (None where it failed).
    robustness : Robustness
        The robustness variants and the ranking under each.
    verdicts : list of cohesive.verification.claims.Verdict
        One per claim.
    context : Context
        The regime split (I_1's interval).
    win_shares : dict
        Law name -> the share of resamples in which it has the lowest AICc.
    best : str or None
        The best law when the ranking is decided, else None.
    headline : str
        The sentence of the ranking (:func:`cohesive.verification.robustness.headline`).
    """

    data: Analysis
    runs: BootstrapRuns
    robustness: Robustness
    verdicts: list
    context: Context
    win_shares: dict
    best: str | None
    headline: str


def decide_claims(table: pd.DataFrame, laws, *, error_model=None, B=200, seed=0, floors=FLOORS, leave_out=True,
                  fits=None, cv_fits=None, series=None, progress=None) -> Decision:
    """Decide the claims and the ranking on a validated table of the rows to fit.

    Each fit of `fits` gets its bootstrap ``intervals`` (and a ``bootstrap`` record of B, failures, unit and
    seed), the softness fit its intervals, and the figure-1 fit its intervals of b and I_1.

    Parameters
    ----------
    table : pandas.DataFrame
        The validated rows to fit.
    laws : iterable of str
        The laws to fit and rank.
    error_model : rheology.error_model.ErrorModel, optional
        The error model of the laws' fits (None: the fitted law-misfit floor).
    B : int
        The number of bootstrap resamples.
    seed : int
        The seed of the bootstrap.
    floors : tuple of float
        The fixed relative floors of the robustness variants (fractions of mu).
    leave_out : bool
        Whether the robustness variants leave each (C, K) series out in turn.
    fits : dict, optional
        Law name -> FitResult on `table` (e.g. from `rheology.compare.compare`), reused for the data.
    cv_fits : dict, optional
        Series label -> {law: FitResult} from a leave-one-series-out cross-validation, reused for the
        leave-one-out variants.
    series : array_like, optional
        The series key of each row (``rheology.selection.series_keys`` of `table`), naming the series the
        variants leave out; computed when None.
    progress : callable, optional
        ``progress(stage, done, total)``, for the stages 'bootstrap' and 'robustness'.

    Returns
    -------
    Decision
        The analyses, verdicts, win shares and headline.
    """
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
