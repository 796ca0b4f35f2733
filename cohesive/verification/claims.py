"""The claims of the seed's section 3, each as the sentence it tests, a statistic with its 95 % interval,
and a verdict: holds, fails, undecided, or fragile.

Macaulay & Rognon (2021, ESI 3.1-3.6) compare six cohesive friction laws.  Each :class:`Claim` quotes the
seed's sentence verbatim, names the statistic that tests it and the rule, fixed in advance, that turns the
statistic's 95 % interval into a verdict.  The interval is the percentile interval over the bootstrap
resamples of the runs, except for a statistic with its own standard error from the stat errors (the
shear-weakening slope: 3 to 5 runs, which resampling only redraws), whose interval is +- 1.96 of it.

- *Regimes* (ESI eqs 6-7): cohesive rows below the Macaulay fit's I_1 (all rows, all softnesses) are the
  cohesive-strength regime, the others the cohesive-energy regime; each resample splits at its own I_1,
  so that I_1's uncertainty is carried into the intervals of the regime statistics (the report gives
  I_1's interval and how many rows change regime between resamples).  A law *captures* a
  regime when the upper end of the interval of its extra relative scatter there, f_R
  (:func:`rheology.error_model.regime_floor`), is <= CAPTURE_TOLERANCE = 5 % of mu; it *misses* it when
  the lower end is > 5 % (the cohesive enhancement g - 1 is 0.5 to 4 at the C of the regimes: a law that
  misses the trend misses by tens of per cent; seed-to-seed variations are a few per cent).  Each regime
  claim is judged twice: at the main softness alone (the laws fitted to its rows) and across softness
  (fitted to all rows), so that a law that fails across K but not at fixed K fails on softness, not on
  the regimes.  Roy's law is judged with its published a = 1.47 and with a refitted.
- *K-collapse*: beta of g - 1 ~ C K^beta: holds when 1/2 is inside beta's interval and 1/3 (the Hertz/DMT
  exponent of the seed's eq. 2) is not; fails when 1/2 is outside it; undecided when both are inside.
- *Energy scaling*: n of a(I) = A (I + I_1)^-n: holds when its interval lies inside 1 +- EXPONENT_MARGIN
  (0.25), fails when it lies outside, else undecided (an equivalence test).
- *Strength plateau*: a(I_min)/a(0) = I_1/(I_min + I_1) of figure 1 at its smallest cohesive I: holds
  when the lower end is >= 2/3 (the rows reach the plateau); otherwise undecided (the rows do not reach
  I << I_1: the claim is not tested, it does not fail).
- *Shear weakening*: d mu/d ln I at high C below I_1: holds when its interval lies below 0, fails when
  above.
- *Mandal at low I* (ESI 3.4): the mean relative residual (mu_Mandal - mu)/mu over the strength regime:
  holds when its interval lies below 0; fails when its lower end is above -UNDERESTIMATE_MARGIN (1 %: no
  underestimate beyond the seed-to-seed scatter).

Sensitivity: each robustness variant (fixed floors, each series left out) recomputes every statistic; its
verdict is the rule applied to the data's interval shifted by the variant's change of the statistic (or to
its own interval, for a statistic with its own error).  A holds or fails that some variant changes is
reported **fragile**, naming the variants; the table of every variant's verdict is in the report.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from rheology.bootstrap import percentile_interval
from rheology.regimes import ENERGY, STRENGTH, regime_floors, regime_masks

from .analysis import ROY_PUBLISHED_A, Analysis

CAPTURE_TOLERANCE = 0.05
PLATEAU_RATIO = 2.0 / 3.0
EXPONENT_MARGIN = 0.25
UNDERESTIMATE_MARGIN = 0.01
LEVEL = 0.95
Z = 1.959963984540054  # the 97.5 % normal quantile
MIN_EVALUATED = 0.5  # share of resamples that must evaluate a statistic for its interval to count
HOLD, FAIL, UNDECIDED, FRAGILE = "holds", "fails", "undecided", "fragile"
NA = "n/a"


@dataclass(frozen=True)
class Context:
    """What one verification's claims share: I_1 and its 95 % interval over the resamples, and how many
    rows change regime between resamples.

    Attributes
    ----------
    split : tuple of float
        (I_1 low, I_1 high), the 95 % interval of I_1 over the resamples.
    I_1 : float
        The data's I_1 (NaN where the Macaulay fit failed).
    switching : int
        The cohesive rows with I inside the interval: on both sides of some resample's I_1.
    """

    split: tuple
    I_1: float = math.nan
    switching: int = 0


@dataclass(frozen=True)
class Claim:
    """A sentence of the seed, the statistic that tests it and the rule on its interval.

    Attributes
    ----------
    name : str
        The claim's short name.
    quote : str
        The seed's sentence, verbatim.
    where : str
        Its section of the seed.
    statement : str
        What is tested, and the rule.
    statistics : callable
        (Analysis, Context) -> {statistic name: value, or None where it cannot be evaluated}.
    rule : callable
        {statistic name: (low, high)} -> (verdict, reason).
    own_errors : callable or None
        Analysis -> {statistic name: standard error}, for a statistic with its own error (its interval is then
        +- 1.96 of it instead of the bootstrap's).
    laws : tuple of str
        The laws the statistic needs.
    """

    name: str
    quote: str
    where: str
    statement: str
    statistics: Callable = field(repr=False)
    rule: Callable = field(repr=False)
    own_errors: Callable | None = field(default=None, repr=False)
    laws: tuple = ()


# ---------------------------------------------------------------- the statistics

def _regime_floors(a: Analysis, ctx: Context, law: str, fixed_K: bool, published: bool = False) -> dict:
    fit = a.roy_published if published else (a.fixed_K.get(law) if fixed_K else a.fits.get(law))
    rows = a.at_K_main if fixed_K else a.table
    if fit is None or rows is None:
        return {STRENGTH: None, ENERGY: None}
    if a.I_1 is None:
        return {STRENGTH: None, ENERGY: None}
    return regime_floors(fit, rows, a.I_1)


def _mandal_low(a: Analysis, ctx: Context) -> dict:
    fit = a.fits.get("mandal")
    if fit is None or a.table is None:
        return {"mean residual": None}
    if a.I_1 is None:
        return {"mean residual": None}
    mask = regime_masks(a.table, a.I_1)[STRENGTH]
    if mask.sum() < 3:
        return {"mean residual": None}
    rows = a.table[mask]
    mu = rows["mu"].to_numpy(float)
    return {"mean residual": float(np.mean((fit.predict(rows) - mu) / mu))}


def _beta(a: Analysis, ctx: Context) -> dict:
    return {"beta": a.beta}


def _n(a: Analysis, ctx: Context) -> dict:
    return {"n": None if a.energy_exponent is None else a.energy_exponent[0]}


def _plateau(a: Analysis, ctx: Context) -> dict:
    if a.slope_fit is None or math.isnan(a.I_min):
        return {"a(I_min)/a(0)": None}
    return {"a(I_min)/a(0)": a.slope_fit.I_1 / (a.I_min + a.slope_fit.I_1)}


def _slope(a: Analysis, ctx: Context) -> dict:
    return {"d mu/d ln I": None if a.weakening is None else a.weakening.slope}


def _slope_error(a: Analysis) -> dict:
    return {"d mu/d ln I": None if a.weakening is None else a.weakening.slope_err}


# ---------------------------------------------------------------- the rules

def _captures(iv) -> bool:
    return iv[1] <= CAPTURE_TOLERANCE


def _misses(iv) -> bool:
    return iv[0] > CAPTURE_TOLERANCE


def _regime_rule(good, bad):
    def rule(iv):
        g, b = iv[good], iv[bad]
        if _misses(g):
            return FAIL, f"it misses the cohesive-{good} regime (f_R > {100 * CAPTURE_TOLERANCE:g} %)"
        if _captures(b):
            return FAIL, f"it captures the cohesive-{bad} regime too (f_R <= {100 * CAPTURE_TOLERANCE:g} %)"
        if _captures(g) and _misses(b):
            return HOLD, f"it captures the cohesive-{good} regime and misses the cohesive-{bad} one"
        return UNDECIDED, f"an interval of f_R straddles {100 * CAPTURE_TOLERANCE:g} %"
    return rule


def _both_rule(iv):
    s, e = iv[STRENGTH], iv[ENERGY]
    if _misses(s) or _misses(e):
        return FAIL, "it misses " + " and ".join(r for r, x in ((STRENGTH, s), (ENERGY, e)) if _misses(x)) + " regime"
    if _captures(s) and _captures(e):
        return HOLD, "it captures both regimes"
    return UNDECIDED, f"an interval of f_R straddles {100 * CAPTURE_TOLERANCE:g} %"


def _beta_rule(iv):
    lo, hi = iv["beta"]
    half, third = lo <= 0.5 <= hi, lo <= 1 / 3 <= hi
    if not half:
        return FAIL, "1/2 is outside beta's interval" + (" (1/3, the Hertz/DMT exponent, is inside)" if third else "")
    if third:
        return UNDECIDED, "both 1/2 and 1/3 (Hertz/DMT) are inside beta's interval"
    return HOLD, "1/2 is inside beta's interval and 1/3 (Hertz/DMT) is not"


def _n_rule(iv):
    lo, hi = iv["n"]
    if 1 - EXPONENT_MARGIN <= lo and hi <= 1 + EXPONENT_MARGIN:
        return HOLD, f"n's interval lies inside 1 +- {EXPONENT_MARGIN:g}"
    if hi < 1 - EXPONENT_MARGIN or lo > 1 + EXPONENT_MARGIN:
        return FAIL, f"n's interval lies outside 1 +- {EXPONENT_MARGIN:g}"
    return UNDECIDED, f"n's interval overlaps the edge of 1 +- {EXPONENT_MARGIN:g}"


def _plateau_rule(iv):
    lo, _ = iv["a(I_min)/a(0)"]
    if lo >= PLATEAU_RATIO:
        return HOLD, "the smallest cohesive I is on the plateau: a(I_min) >= 2/3 a(0)"
    return UNDECIDED, "the rows do not reach I << I_1 (a(I_min) may be below 2/3 of a(0)): not tested"


def _negative_rule(name, what):
    def rule(iv):
        lo, hi = iv[name]
        if hi < 0:
            return HOLD, f"the interval lies below 0 ({what})"
        if lo > 0:
            return FAIL, "the interval lies above 0"
        return UNDECIDED, "the interval includes 0"
    return rule


def _underestimate_rule(iv):
    lo, hi = iv["mean residual"]
    if hi < 0:
        return HOLD, "Mandal's law underestimates mu at low I"
    if lo > -UNDERESTIMATE_MARGIN:
        return FAIL, f"Mandal's law does not underestimate mu at low I by more than {100 * UNDERESTIMATE_MARGIN:g} %"
    return UNDECIDED, "the interval includes 0"


# ---------------------------------------------------------------- the claims, quoting the seed

SUMMARY = ("In summary, existing models appear to successfully capture either the cohesive-energy (Berger's, "
           "Mandal's, Gu's) or the cohesive-strength (Rognon's, Roy's) regimes.")
ROGNON = ("Consistently, Rognon's model does not predict the cohesive-energy rheology (Eq. 7) or the shear-induced "
          "weakening (decrease of μ with I at high cohesion numbers) captured in Macaulay's.")
ROY = ("However, it does not capture the existence of the cohesive-energy regime, characterised by a coefficient a "
       "decreasing with higher inertial numbers, as shown in figure 1.")
BERGER = ("This does not capture the behaviour observed in Macaulay's cohesive-strength regime (Eq. 6), in which the "
          "inertial number no longer influences to the role of cohesion C on friction.")
MANDAL = "The observation made is that this model captures the measured friction at high inertial numbers well."
MANDAL_LOW = "However, it underestimates the friction at low inertial numbers."
MACAULAY = ("In identifying the existence of these two rheological regimes, Macaulay's model provides a way to "
            "understand the origin of their differences and to reconcile these seemingly different rheologies.")
COLLAPSE = ("Qualitatively, these results are consistent with Macaulay's observation in that a quantity resembling "
            "$CK^{\\frac{1}{2}}$ drives the effect of cohesion.")
FIGURE_1 = ("To help with model comparison, figure 1 plots our measured function $g = \\mu/\\mu_d$, and how its "
            "slope $a = \\frac{\\partial g}{\\partial C}$ decreases with the inertial number.")
SECTIONS = {"rognon": ("3.1", ROGNON), "roy": ("3.2", ROY), "berger": ("3.3", BERGER), "mandal": ("3.4", MANDAL),
            "gu": ("3.6", SUMMARY)}
GOOD = {"rognon": STRENGTH, "roy": STRENGTH, "berger": ENERGY, "mandal": ENERGY, "gu": ENERGY}


def _regime_claim(law, *, fixed_K, published=False):
    good = GOOD[law]
    bad = ENERGY if good == STRENGTH else STRENGTH
    where, quote = SECTIONS[law]
    scope = "at the main softness alone" if fixed_K else "across softness (all K)"
    label = f"{law}{f' (a = {ROY_PUBLISHED_A:g})' if published else ''} ({'fixed K' if fixed_K else 'all K'})"
    statement = (f"{law}'s law{f' with the published a = {ROY_PUBLISHED_A:g}' if published else ''}, fitted "
                 f"{scope}, captures the cohesive-{good} regime and misses the cohesive-{bad} regime: f_R "
                 f"<= {100 * CAPTURE_TOLERANCE:g} % in one, > {100 * CAPTURE_TOLERANCE:g} % in the other")
    also = "" if where == "3.6" else " (and 3.6)"
    return Claim(label, quote, f"ESI {where}{also}", statement,
                 lambda a, ctx: _regime_floors(a, ctx, law, fixed_K, published), _regime_rule(good, bad),
                 laws=(law,))


def _macaulay_claim(fixed_K):
    scope = "at the main softness alone" if fixed_K else "across softness (all K)"
    return Claim(f"macaulay ({'fixed K' if fixed_K else 'all K'})", MACAULAY, "ESI 3.6",
                 f"Macaulay's law, fitted {scope}, captures both regimes: f_R <= {100 * CAPTURE_TOLERANCE:g} % in each",
                 lambda a, ctx: _regime_floors(a, ctx, "macaulay", fixed_K), _both_rule, laws=("macaulay",))


def claims_for(laws) -> list[Claim]:
    """The claims whose laws are among `laws`, in the report's order.

    Parameters
    ----------
    laws : collection of str
        The laws fitted.

    Returns
    -------
    list of Claim
        The claims (module docstring) whose every needed law is in `laws`.
    """
    out = [Claim("K-collapse", COLLAPSE, "ESI 3.4 (and eq. 5: W = C K^(1/2)/I)",
                 "the softness enters through C K^(1/2): beta of g - 1 ~ C K^beta has 1/2 inside its interval and "
                 "1/3 (Hertz/DMT, the seed's eq. 2) outside it", _beta, _beta_rule),
           _macaulay_claim(True), _macaulay_claim(False)]
    for law in ("rognon", "roy", "berger", "mandal", "gu"):
        out += [_regime_claim(law, fixed_K=True), _regime_claim(law, fixed_K=False)]
        if law == "roy":
            out.append(_regime_claim(law, fixed_K=False, published=True))
    out += [Claim("mandal at low I", MANDAL_LOW, "ESI 3.4",
                  "Mandal's law fitted to all rows underestimates mu in the cohesive-strength regime: the mean of "
                  "(mu_Mandal - mu)/mu there is below 0", _mandal_low, _underestimate_rule, laws=("mandal",)),
            Claim("weakening", ROGNON, "ESI 3.1 (and 3.3)",
                  "at high C, friction falls with I below I_1: d mu/d ln I < 0 at the highest C with >= 3 inertial "
                  "numbers below I_1 (main softness), weighted by the stat errors", _slope,
                  _negative_rule("d mu/d ln I", "shear-induced weakening"), own_errors=_slope_error),
            Claim("strength plateau", BERGER, "ESI 3.3 (eq. 6)",
                  "below I_1 the inertial number no longer changes the effect of C: figure 1's a(I) reaches its "
                  "plateau, a(I_min)/a(0) = I_1/(I_min + I_1) >= 2/3 at the smallest cohesive I", _plateau,
                  _plateau_rule),
            Claim("energy scaling", FIGURE_1, "ESI figure 1 (and eq. 7)",
                  f"in the cohesive-energy regime g - 1 scales with W = C K^(1/2)/I: a(I) = A (I + I_1)^-n with n "
                  f"inside 1 +- {EXPONENT_MARGIN:g} (figure 1's slopes on the stat errors)", _n, _n_rule)]
    return [c for c in out if all(law in laws for law in c.laws)]


# ---------------------------------------------------------------- deciding

@dataclass
class Verdict:
    """A claim decided: its statistic with the interval, the verdict, and each variant's verdict.

    Attributes
    ----------
    name, quote, where, statement : str
        The claim's (:class:`Claim`).
    estimates : dict
        Statistic -> its value on the data (None: not evaluable).
    intervals : dict
        Statistic -> (low, high) at 95 % (NaN: not evaluable).
    verdict : str
        holds / fails / undecided / fragile.
    decided : str
        holds / fails / undecided, before the sensitivity check.
    reason : str
        Why, as a phrase.
    evaluated : int
        The resamples that evaluated every statistic (B for a statistic with its own error).
    B : int
        The number of resamples.
    sensitivity : dict
        Variant label -> holds / fails / undecided / n/a.
    fragile_by : list of str
        The variants whose verdict differs from a holds or fails.
    """

    name: str
    quote: str
    where: str
    statement: str
    estimates: dict
    intervals: dict
    verdict: str
    decided: str
    reason: str
    evaluated: int
    B: int
    sensitivity: dict = field(default_factory=dict)
    fragile_by: list = field(default_factory=list)

    def statistic_text(self) -> str:
        """The statistics as text.

        Returns
        -------
        str
            'name = value [low, high]' for each statistic, joined by '; ' (percentages for the regime floors
            and the mean residual; n/a where not evaluable, no interval where it is not finite).
        """
        parts = []
        for name, value in self.estimates.items():
            lo, hi = self.intervals.get(name, (math.nan, math.nan))
            shown = "n/a" if value is None else _fmt(name, value)
            interval = "" if not np.isfinite([lo, hi]).all() else f" [{_fmt(name, lo)}, {_fmt(name, hi)}]"
            parts.append(f"{name} = {shown}{interval}")
        return "; ".join(parts)

    def report_line(self) -> str:
        """The verdict as one Markdown line of the report.

        Returns
        -------
        str
            The verdict in bold (with the variants that make it fragile), the statement, the statistic with
            its 95 % interval and the reason.
        """
        fragile = f" (fragile: {', '.join(self.fragile_by)} give another verdict)" if self.fragile_by else ""
        return (f"**{self.verdict}**{fragile}: {self.statement}. Statistic (95 % interval): {self.statistic_text()}; "
                f"{self.reason}.")


def _fmt(name, value) -> str:
    if name in (STRENGTH, ENERGY) or name == "mean residual":
        return f"{100 * value:.1f} %"
    return f"{value:.3g}"


def _interval(values, level=LEVEL):
    return percentile_interval(values, level) if values else (math.nan, math.nan)


def evaluate(claim: Claim, data: Analysis, resamples, variants: dict, ctx: Context) -> Verdict:
    """Decide `claim` from the analyses of the data, of each bootstrap resample and of each robustness variant.

    The rule is applied to the 95 % interval when every statistic's interval is finite (a bootstrap interval
    needs at least MIN_EVALUATED of the resamples to evaluate it); otherwise the claim is undecided.

    Parameters
    ----------
    claim : Claim
        The claim.
    data : Analysis
        The analysis of the data.
    resamples : sequence of Analysis or None
        The analysis of each bootstrap resample (None: failed).
    variants : dict
        Robustness variant label -> Analysis, or None.
    ctx : Context
        The regime split.

    Returns
    -------
    Verdict
        The estimates, intervals, verdict and each variant's verdict.
    """
    estimates = claim.statistics(data, ctx)
    B = len(resamples)
    if claim.own_errors is not None:
        errors = claim.own_errors(data)
        intervals = {k: ((v - Z * errors[k], v + Z * errors[k]) if v is not None and errors.get(k) is not None
                         else (math.nan, math.nan)) for k, v in estimates.items()}
        evaluated = B
    else:
        sampled = [None if a is None else claim.statistics(a, ctx) for a in resamples]
        complete = [s for s in sampled if s is not None and all(v is not None for v in s.values())]
        evaluated = len(complete)
        enough = evaluated >= MIN_EVALUATED * B and evaluated > 0
        intervals = {k: (_interval([s[k] for s in complete]) if enough and estimates[k] is not None
                         else (math.nan, math.nan)) for k in estimates}
    if all(np.isfinite(iv).all() for iv in intervals.values()):
        decided, reason = claim.rule(intervals)
    else:
        decided, reason = UNDECIDED, "not evaluable (too few rows, or too few resamples could compute it)"
    sensitivity = {}
    for label, a in variants.items():
        values = None if a is None else claim.statistics(a, ctx)
        if (values is None or any(v is None for v in values.values())
                or decided == UNDECIDED and reason.startswith("not")):
            sensitivity[label] = NA
            continue
        if claim.own_errors is not None:
            errs = claim.own_errors(a)
            shifted = {k: (v - Z * errs[k], v + Z * errs[k]) for k, v in values.items()}
        else:
            shifted = {k: (intervals[k][0] + v - estimates[k], intervals[k][1] + v - estimates[k])
                       for k, v in values.items()}
        sensitivity[label] = claim.rule(shifted)[0]
    fragile_by = ([label for label, v in sensitivity.items() if v not in (decided, NA)]
                  if decided in (HOLD, FAIL) else [])
    return Verdict(claim.name, claim.quote, claim.where, claim.statement, estimates, intervals,
                   FRAGILE if fragile_by else decided, decided, reason, evaluated, B, sensitivity, fragile_by)


def regime_split(data: Analysis, resamples, level=LEVEL) -> Context:
    """The Context of a verification: the regime split at the interval of I_1 over the resamples.

    Parameters
    ----------
    data : Analysis
        The analysis of the data.
    resamples : sequence of Analysis or None
        The analysis of each bootstrap resample (None: failed).
    level : float
        The level of the percentile interval.

    Returns
    -------
    Context
        The interval of I_1 (the data's I_1 at both ends when fewer than two resamples have one; NaN when the
        data has none), the data's I_1 and the number of rows that switch regime.
    """
    values = [a.I_1 for a in resamples if a is not None and a.I_1 is not None]
    if data.I_1 is None:
        return Context((math.nan, math.nan))
    if len(values) < 2:
        return Context((data.I_1, data.I_1), data.I_1)
    lo, hi = percentile_interval(values, level)
    switching = 0
    if data.table is not None:
        I, C = data.table["I"].to_numpy(float), data.table["C"].to_numpy(float)
        switching = int(np.sum((C > 0) & (I >= lo) & (I < hi)))
    return Context((lo, hi), data.I_1, switching)


def evaluate_claims(data: Analysis, resamples, variants: dict, *, laws=None, context: Context | None = None
                    ) -> list[Verdict]:
    """Every claim of :func:`claims_for` whose laws are among `laws`, decided by :func:`evaluate`.

    Parameters
    ----------
    data : Analysis
        The analysis of the data.
    resamples : sequence of Analysis or None
        The analysis of each bootstrap resample (None: failed).
    variants : dict
        Robustness variant label -> Analysis, or None.
    laws : collection of str, optional
        The laws whose claims are decided (default: those fitted in `data`).
    context : Context, optional
        The regime split (default: :func:`regime_split` of `data` and `resamples`).

    Returns
    -------
    list of Verdict
        One per claim, in the report's order.
    """
    ctx = regime_split(data, resamples) if context is None else context
    laws = set(data.fits) if laws is None else set(laws)
    return [evaluate(c, data, resamples, variants, ctx) for c in claims_for(laws)]


__all__ = ["Claim", "Context", "Verdict", "claims_for", "evaluate", "evaluate_claims", "regime_split",
           "CAPTURE_TOLERANCE", "PLATEAU_RATIO", "EXPONENT_MARGIN", "UNDERESTIMATE_MARGIN", "HOLD", "FAIL",
           "UNDECIDED", "FRAGILE", "NA"]
