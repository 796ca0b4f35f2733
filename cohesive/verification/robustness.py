"""How robust the verdicts are: the whole analysis again under fixed error floors and without each series.

The variants are point estimates (no bootstrap inside each, to stay fast):

- the relative floor fixed at f = 0, 2 and 5 % (FLOORS) instead of fitted;
- each (C, K) series left out in turn, the floor fitted (the fits of a leave-one-series-out
  cross-validation, when given, are these very fits and are reused).

The leave-one-series-out variants skip the fixed-K fits and Roy's published a (their claims read n/a
there).  A claim whose holds or fails a variant changes is reported fragile, naming the variant
(:func:`cohesive.verification.claims.evaluate`); the in-sample ranking under each variant is a table, and its
sentence names a best law by AICc only when every variant agrees with the data and the bootstrap
(:func:`headline`).  The headline ranking of `cohesive verify` is by prediction (:mod:`rheology.holdout`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from rheology.error_model import ErrorModel, akaike_weights
from rheology.selection import series_keys

from .analysis import Analysis, analyse

FLOORS = (0.0, 0.02, 0.05)
WIN_SHARE = 0.95  # bootstrap share of wins the headline needs, as a claim needs p >= 0.95


@dataclass
class Robustness:
    """The analyses of the variants and the ranking under each.

    Attributes
    ----------
    variants : dict
        Variant label -> its Analysis, or None where it could not be done.
    ranking : pandas.DataFrame
        One row per variant (the data first): variant, best, weight (the best law's Akaike weight),
        delta_aicc (second minus best) and ranking.
    errors : dict
        Variant label -> why it could not be done.
    """

    variants: dict
    ranking: pd.DataFrame
    errors: dict = field(default_factory=dict)


def floor_label(f) -> str:
    """The label of the variant with the relative floor fixed at `f`.

    Parameters
    ----------
    f : float
        The relative floor, a fraction of mu.

    Returns
    -------
    str
        'floor <100 f> %'.
    """
    return f"floor {100 * f:g} %"


def ranking_row(label, a: Analysis | None) -> dict:
    """One row of the ranking table.

    Parameters
    ----------
    label : str
        The variant's label.
    a : Analysis or None
        The variant's analysis (None: it could not be done).

    Returns
    -------
    dict
        variant, best, weight (the Akaike weight of the best law), delta_aicc (second minus best) and ranking
        (the laws joined by ' > ', the failed ones named); 'n/a' and NaN where no law has a fit.
    """
    if a is None or not a.ranking():
        return {"variant": label, "best": "n/a", "weight": np.nan, "delta_aicc": np.nan, "ranking": ""}
    order = a.ranking()
    aicc = [a.aicc[law] for law in order]
    weights = akaike_weights(aicc)
    failed = [law for law, fit in a.fits.items() if fit is None]
    return {"variant": label, "best": order[0], "weight": float(weights[0]),
            "delta_aicc": float(aicc[1] - aicc[0]) if len(aicc) > 1 else np.nan,
            "ranking": " > ".join(order) + (f" (failed: {', '.join(failed)})" if failed else "")}


def robustness(table: pd.DataFrame, laws, data: Analysis, *, floors=FLOORS, leave_out=True, cv_fits=None,
               series=None, progress=None) -> Robustness:
    """The variants of `data`: fixed relative floors and leave-one-series-out.

    Parameters
    ----------
    table : pandas.DataFrame
        The validated rows that `data` analysed.
    laws : iterable of str
        The laws to fit.
    data : Analysis
        The analysis of `table` with the fitted floor (the reference of every variant).
    floors : tuple of float
        The relative floors to fix, fractions of mu.
    leave_out : bool
        Whether to leave each series out in turn (done when the table has at least two series).
    cv_fits : dict, optional
        Fold label -> {law: FitResult} from a leave-one-series-out cross-validation: the laws' fits of those
        variants.
    series : array_like, optional
        The series key of each row (``rheology.selection.series_keys`` of `table`), computed when None.
    progress : callable, optional
        ``progress(done, total)``, called after each variant.

    Returns
    -------
    Robustness
        The variants' analyses (None where a ValueError stopped one, the message in ``errors``) and the
        ranking table.
    """
    plan = [(floor_label(f), table, ErrorModel("relative", f), None) for f in floors]
    if leave_out:
        keys = series_keys(table) if series is None else np.asarray(series)
        names = sorted(set(keys))
        if len(names) >= 2:
            for name in names:
                fits = None if cv_fits is None else cv_fits.get(name)
                plan.append((f"without {name}", table[keys != name].reset_index(drop=True), None, fits))
    variants, errors = {}, {}
    for done, (label, rows, model, fits) in enumerate(plan, start=1):
        try:
            if model is not None:
                model.check("mu_err" in rows.columns)
            variants[label] = analyse(rows, laws, error_model=model, reference=data, fits=fits,
                                      extras=model is not None)
        except ValueError as exc:
            variants[label], errors[label] = None, str(exc)
        if progress is not None:
            progress(done, len(plan))
    table_rows = [ranking_row("fitted floor (the data)", data)] + [ranking_row(k, v) for k, v in variants.items()]
    return Robustness(variants, pd.DataFrame(table_rows), errors)


def headline(data: Analysis, ranking: pd.DataFrame, shares: dict) -> tuple[str | None, str]:
    """The best law and the headline's sentence.

    A law is named best only if it is best by AICc under the fitted floor, under every variant that could be
    done, and in at least WIN_SHARE of the bootstrap resamples.

    Parameters
    ----------
    data : Analysis
        The analysis of the data.
    ranking : pandas.DataFrame
        The ranking table of :func:`robustness`.
    shares : dict
        Law name -> its bootstrap win share.

    Returns
    -------
    best : str or None
        The best law, or None when undecided.
    sentence : str
        One Markdown sentence: the best law, or the contenders and why it is undecided.
    """
    best = data.best
    bests = [b for b in ranking["best"] if b != "n/a"]
    contenders = sorted(set(bests) | {law for law, s in shares.items() if s >= 0.05})
    share = shares.get(best, 0.0) if best else 0.0
    if best is not None and set(bests) == {best} and share >= WIN_SHARE:
        return best, (f"best law: **{best}** (lowest AICc under the fitted floor and every robustness variant, "
                      f"best in {100 * share:.0f} % of the bootstrap resamples)")
    why = []
    if best is None:
        why.append("not every law could be fitted to the data")
    if len(set(bests)) > 1:
        flips = ranking[ranking["best"] != best]
        why.append("the best law changes under " + ", ".join(flips["variant"]))
    if best is not None and share < WIN_SHARE:
        why.append(f"{best} is best in only {100 * share:.0f} % of the bootstrap resamples")
    return None, f"best law: **undecided** between {', '.join(contenders)} ({'; '.join(why)})"


__all__ = ["robustness", "Robustness", "headline", "FLOORS", "floor_label", "ranking_row", "WIN_SHARE"]
