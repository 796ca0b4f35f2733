"""The claims of the seed's section 3, each restated as a rule the data can test, decided by bootstrap.

Macaulay & Rognon (2021, ESI 3.6): existing models "appear to successfully capture either the
cohesive-energy (Berger's, Mandal's, Gu's) or the cohesive-strength (Rognon's, Roy's) regimes. However,
none seem to capture both", while Macaulay's law captures both, with shear-induced weakening at high C
(3.1, 3.3); its two limits (eqs 6-7) say g - 1 is independent of I in the strength regime and scales
with W = C K^(1/2)/I in the energy regime, and the softness enters through C K^(1/2) (3.2, 3.5).

Each :class:`Claim` is a rule fixed in advance that gives True or False (or None: not evaluable; or a
probability of being true, see shear weakening) on an :class:`~cohesive.analysis.Analysis`.  The rule is applied to every bootstrap resample of the runs; its
share p among the resamples where it could be evaluated decides (docs/equations.rst, S3):
holds if p >= 0.95, fails if p <= 0.05, undecided otherwise, and undecided when fewer than half of the
resamples could evaluate it.  A p within 2 Monte Carlo standard errors sqrt(p (1 - p)/n) of its threshold
is undecided too: another seed of the bootstrap could move it across (the knife edge of issue 9).  The thresholds of the rules:

- CAPTURE_TOLERANCE = 0.05: a law *captures* a regime when its extra relative scatter there beyond the
  stat errors, f_R (:func:`rheology.error_model.regime_floor`), is <= 5 % of mu.  Five per cent is what
  separates a description from a miss on these data: the cohesive enhancement g - 1 is 0.5 to 4 at the
  C of the regimes, so a law that misses the regime's trend misses by tens of per cent, while seed-to-seed
  and finite-size (N = 2000) variations of mu in 2D plane shear are a few per cent.  At least
  MIN_REGIME_ROWS = 3 distinct runs are needed in a regime.
- PLATEAU_FACTOR = 2: the strength regime is sampled (g - 1 independent of I below I_1) when figure 1's
  I_1 is at least twice the smallest cohesive I at its softness, so that a(I) there is within 2/3 of its
  plateau a(0).
- EXPONENT_MARGIN = 0.25: g - 1 scales with W in the energy regime when a(I) = A (I + I_1)^-n, fitted to
  figure 1's slopes with A, I_1 and n free, has |n - 1| <= 0.25 (equivalence margin: n = 0, an
  enhancement that does not fall with I, and n = 2 are both far outside).
- SOFTNESS_MARGIN = 0.2: the K-collapse holds when beta in g - 1 ~ C K^beta satisfies |beta - 1/2| <= 0.2,
  which excludes beta = 0 (Roy's and Gu's cohesion terms) and beta = 1.
- Shear weakening: the weighted slope d mu/d ln I below I_1 at the highest C with >= 3 inertial numbers
  there (main softness) is < 0; p >= 0.95 makes it a significant slope.  On so few runs the resamples
  redraw the same points, so each resample contributes P(slope < 0) from the slope's standard error
  rather than a yes or no (p is then the mean of these probabilities).  The series (C, K) is chosen on
  the data and the same series is tested in every resample (not evaluable where it has < 3 inertial
  numbers below the resample's I_1), so that the resamples do not drift to a lower C.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from scipy.stats import norm

from rheology.regimes import ENERGY, STRENGTH

from .analysis import Analysis

CAPTURE_TOLERANCE = 0.05
PLATEAU_FACTOR = 2.0
EXPONENT_MARGIN = 0.25
SOFTNESS_MARGIN = 0.2
HOLDS, FAILS = 0.95, 0.05  # bootstrap fractions that decide
MIN_EVALUATED = 0.5  # share of resamples that must evaluate a rule for it to be decided
MC_Z = 2.0  # a p within MC_Z Monte Carlo standard errors of its threshold decides nothing
MONTE_CARLO = "Monte Carlo error of p (within 2 standard errors of the threshold: raise --bootstrap)"
HOLD, FAIL, UNDECIDED = "holds", "fails", "undecided"


@dataclass(frozen=True)
class Claim:
    """A statement of the seed in a form the data can test."""

    name: str
    statement: str  # the testable form
    seed: str  # what the seed says, and where
    rule: Callable[[Analysis], bool | float | None] = field(repr=False)  # True/False, or P(true), or None
    evidence: Callable[[Analysis], str] = field(repr=False)  # the numbers behind the rule, on one analysis
    laws: tuple = ()  # laws the rule needs


def captures(a: Analysis, law: str, regime: str) -> bool | None:
    """f_R <= CAPTURE_TOLERANCE, or None (the law failed, or too few rows in the regime)."""
    floors = a.floors.get(law)
    if floors is None or floors.get(regime) is None:
        return None
    return floors[regime] <= CAPTURE_TOLERANCE


def _both(x, y):
    return None if x is None or y is None else bool(x and y)


def _floors(law):
    def evidence(a):
        f = a.floors.get(law) or {}
        show = lambda v: "n/a" if v is None else f"{100 * v:.1f} %"  # noqa: E731
        return (f"f_R strength {show(f.get(STRENGTH))}, energy {show(f.get(ENERGY))} "
                f"(tolerance {100 * CAPTURE_TOLERANCE:g} %, I_1 = {a.I_1:.3g})" if a.I_1 else "no Macaulay fit")
    return evidence


def _law_claim(law, good, bad, section):
    statement = (f"{law}'s law captures the cohesive-{good} regime (f_R <= {100 * CAPTURE_TOLERANCE:g} %) "
                 f"and not the cohesive-{bad} regime (f_R > {100 * CAPTURE_TOLERANCE:g} %)")
    rule = lambda a: _both(captures(a, law, good), None if captures(a, law, bad) is None  # noqa: E731
                           else not captures(a, law, bad))
    return Claim(law, statement, f"ESI {section} and 3.6: {law}'s model captures the cohesive-{good} regime only",
                 rule, _floors(law), (law,))


def _plateau(a):
    if a.slope_fit is None or math.isnan(a.I_min):
        return None
    return a.slope_fit.I_1 >= PLATEAU_FACTOR * a.I_min


def _energy(a):
    return None if a.energy_exponent is None else abs(a.energy_exponent[0] - 1.0) <= EXPONENT_MARGIN


def _softness(a):
    return None if a.beta is None else abs(a.beta - 0.5) <= SOFTNESS_MARGIN


def _weakening(a):
    """P(slope < 0) = Phi(-slope/slope_err): the slope comes from 3 to 5 runs, and resampling rows of so
    short a series redraws the same few points, blind to their measurement noise; the slope's own
    standard error puts that noise back (a bootstrap of the rows plus a Gaussian for each row's error)."""
    w = a.weakening
    if w is None:
        return None
    return float(norm.cdf(-w.slope / w.slope_err)) if w.slope_err > 0 else bool(w.slope < 0)


def _evidence_plateau(a):
    if a.slope_fit is None:
        return "figure 1 not available"
    return f"figure-1 I_1 = {a.slope_fit.I_1:.3g}, smallest cohesive I = {a.I_min:.3g}"


def _evidence_energy(a):
    if a.energy_exponent is None:
        return "figure 1 has fewer than 4 inertial numbers"
    n, err = a.energy_exponent
    return f"n = {n:.3g} +/- {err:.2g}"


def _evidence_softness(a):
    if a.softness is None:
        return "one softness among the cohesive rows"
    err = a.softness.stderr.get("beta")
    return f"beta = {a.beta:.3g}" + ("" if err is None else f" +/- {err:.2g}")


def _evidence_weakening(a):
    w = a.weakening
    if w is None:
        return "no cohesion number with 3 inertial numbers below I_1 at the main softness"
    return (f"at C = {w.C:g}, K = {w.K:g}, I = {w.I_range[0]:.3g} to {w.I_range[1]:.3g} ({w.n} inertial numbers): "
            f"d mu/d ln I = {w.slope:+.3g} +/- {w.slope_err:.2g}")


CLAIMS = (
    _law_claim("rognon", STRENGTH, ENERGY, "3.1"),
    _law_claim("roy", STRENGTH, ENERGY, "3.2"),
    _law_claim("berger", ENERGY, STRENGTH, "3.3"),
    _law_claim("mandal", ENERGY, STRENGTH, "3.4"),
    _law_claim("gu", ENERGY, STRENGTH, "3.5"),
    Claim("macaulay", f"Macaulay's law captures both regimes (f_R <= {100 * CAPTURE_TOLERANCE:g} % in each)",
          "ESI 3.6: Macaulay's model reconciles the two regimes", lambda a: _both(captures(a, "macaulay", STRENGTH),
                                                                                 captures(a, "macaulay", ENERGY)),
          _floors("macaulay"), ("macaulay",)),
    Claim("weakening", "at high C, friction falls with I below I_1 (shear-induced weakening): d mu/d ln I < 0 "
          "at the highest C with >= 3 inertial numbers below I_1", "ESI 3.1 and 3.3: shear-induced weakening at "
          "high cohesion numbers", _weakening, _evidence_weakening),
    Claim("strength plateau", f"in the cohesive-strength regime g - 1 is independent of I: a(I) saturates, "
          f"figure 1's I_1 >= {PLATEAU_FACTOR:g} x the smallest cohesive I", "ESI eq. 6: g(I << I_1) = 1 + b C "
          "K^(1/2)/I_1", _plateau, _evidence_plateau),
    Claim("energy scaling", f"in the cohesive-energy regime g - 1 scales with W: a(I) = A (I + I_1)^-n with "
          f"|n - 1| <= {EXPONENT_MARGIN:g} (figure 1's slopes, A, I_1, n fitted)", "ESI eq. 7: g(I >> I_1) = 1 + b W", _energy, _evidence_energy),
    Claim("K-collapse", f"the softness enters through C K^(1/2): g - 1 ~ C K^beta with |beta - 1/2| <= "
          f"{SOFTNESS_MARGIN:g}", "ESI 3.2, 3.4, 3.5: C K^(1/2) drives the effect of cohesion (Roy's and Gu's "
          "cohesion terms lack it)", _softness, _evidence_softness),
)


def decide(p, evaluated, B) -> str:
    """holds / fails / undecided from the bootstrap fraction p of `evaluated` out of B resamples."""
    if p is None or evaluated < MIN_EVALUATED * B:
        return UNDECIDED
    return HOLD if p >= HOLDS else (FAIL if p <= FAILS else UNDECIDED)


@dataclass
class Verdict:
    """A claim decided: the bootstrap fraction, its decision and what the robustness variants say."""

    name: str
    statement: str
    seed: str
    decision: str  # holds / fails / undecided, after the robustness check
    p: float | None  # share of evaluated resamples where the rule holds
    B: int
    evaluated: int
    on_data: bool | None  # the rule on the data themselves
    evidence: str  # on the data
    bootstrap_decision: str  # from p alone
    robustness: dict = field(default_factory=dict)  # variant -> True / False / None
    flipped_by: list = field(default_factory=list)

    @property
    def not_evaluable(self) -> int:
        return self.B - self.evaluated

    def report_line(self) -> str:
        p = "n/a" if self.p is None else f"{self.p:.2f}"
        flips = f"; flipped by {', '.join(self.flipped_by)}" if self.flipped_by else ""
        return (f"**{self.decision}** (p = {p}, {self.evaluated} of {self.B} resamples evaluable{flips}): "
                f"{self.statement}. On the data: {self.evidence}.")


def _truth(value) -> bool | None:
    """A rule's value as True/False: a probability counts as true above 1/2."""
    return None if value is None else bool(value > 0.5)


def evaluate(claim: Claim, data: Analysis, resamples, variants: dict) -> Verdict:
    """Decide `claim` from the analyses of the data, of each bootstrap resample (None: failed), and of
    each robustness variant (label -> Analysis or None)."""
    values = [None if a is None else claim.rule(a) for a in resamples]
    evaluated = [float(v) for v in values if v is not None]
    p = sum(evaluated) / len(evaluated) if evaluated else None
    first = decide(p, len(evaluated), len(values))
    robustness = {label: _truth(None if a is None else claim.rule(a)) for label, a in variants.items()}
    robustness = {"the data (fitted floor)": _truth(claim.rule(data)), **robustness}
    flipped = []
    if first in (HOLD, FAIL):
        flipped = [label for label, v in robustness.items() if v is not None and v != (first == HOLD)]
        threshold = HOLDS if first == HOLD else FAILS
        if abs(p - threshold) < MC_Z * (p * (1 - p) / len(evaluated)) ** 0.5:
            flipped.append(MONTE_CARLO)
    return Verdict(claim.name, claim.statement, claim.seed, UNDECIDED if flipped else first, p, len(values),
                   len(evaluated), robustness["the data (fitted floor)"], claim.evidence(data), first, robustness,
                   flipped)


def evaluate_claims(data: Analysis, resamples, variants: dict, *, laws=None) -> list[Verdict]:
    """Every claim of CLAIMS whose laws are among `laws` (default: all)."""
    return [evaluate(c, data, resamples, variants) for c in CLAIMS
            if laws is None or all(law in laws for law in c.laws)]


__all__ = ["CLAIMS", "Claim", "Verdict", "evaluate", "evaluate_claims", "decide", "captures",
           "CAPTURE_TOLERANCE", "PLATEAU_FACTOR", "EXPONENT_MARGIN", "SOFTNESS_MARGIN", "HOLD", "FAIL", "UNDECIDED"]
