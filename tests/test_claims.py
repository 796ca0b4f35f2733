"""The claims decided on synthetic data with a known answer, and the decision rules themselves."""
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from cohesive.claims import MONTE_CARLO, Claim, decide, evaluate
from cohesive.decide import decide_claims
from rheology.synthetic import synthetic_table
from rheology.table import validate_table

# like the shipped campaign: a full (I, C) grid at the main softness K = 1e-3, fewer C at K = 1e-4 and 1e-2
MAIN = dict(I=np.geomspace(0.004, 0.3, 9), C=[0.0, 2.0, 5.0, 10.0, 20.0, 40.0], K=[1e-3])
SIDE = dict(I=np.geomspace(0.005, 0.3, 7), C=[0.0, 5.0, 20.0], K=[1e-4, 1e-2])
WEAKENING = dict(mu_s=0.27, mu_2=0.75, I_0=0.4, b=0.05, I_1=0.03)  # d mu/dI < 0 at high C, low I
NO_WEAKENING = dict(WEAKENING, b=0.002)  # the same law with a weak cohesion: mu rises with I everywhere
B = 40


def verdicts(name, params, laws, *, seed=0, floor=0.03, leave_out=True, B=B):
    parts = [synthetic_table(name, params, **grid, noise=0.01, floor=floor, seed=seed + k)
             for k, grid in enumerate((MAIN, SIDE))]
    table = validate_table(pd.concat(parts, ignore_index=True))
    decision = decide_claims(table, laws, B=B, seed=1, leave_out=leave_out)
    return decision, {v.name: v for v in decision.verdicts}


@pytest.fixture(scope="module")
def macaulay_data():
    return verdicts("macaulay", WEAKENING, ["macaulay"])


def test_macaulay_data_decide_macaulays_claims_the_right_way(macaulay_data):
    decision, v = macaulay_data
    assert set(v) == {"macaulay", "weakening", "strength plateau", "energy scaling", "K-collapse"}  # its laws only
    # The exponent n of a(I) is known to about +/- 0.3 on such data (20 tables: mean 1.08, sd 0.31), more
    # than its margin 0.25: the energy-scaling claim cannot hold here, and must not fail.
    assert v.pop("energy scaling").decision != "fails"
    for name in v:
        assert v[name].decision == "holds", (name, v[name].p, v[name].flipped_by, v[name].evidence)
        assert v[name].p >= 0.95 and v[name].evaluated >= B / 2
        assert all(value is not False for value in v[name].robustness.values()), v[name].robustness
    macaulay = decision.data.fits["macaulay"]
    assert macaulay.floor == pytest.approx(0.03, abs=3 * macaulay.floor_stderr)  # the hidden floor, recovered
    assert decision.data.beta == pytest.approx(0.5, abs=0.05)
    assert len(decision.robustness.ranking) == 1 + 3 + 12  # the data, three floors, 12 series left out


def test_a_law_without_the_K_collapse_or_the_energy_regime_makes_those_claims_fail():
    # Roy's law: g = 1 + a C for every I and K (its softness factor multiplies mu_d): beta = 0 and n = 0
    _, v = verdicts("roy", dict(mu_s=0.27, mu_2=0.75, I_0=0.4, a=0.05, K_0=0.9), ["macaulay"],
                    leave_out=False, B=15)
    for name in ("K-collapse", "energy scaling"):
        assert v[name].decision == "fails" and v[name].p <= 0.05, (name, v[name].p, v[name].evidence)


def test_weakening_fails_where_the_generating_law_has_none():
    decision, v = verdicts("macaulay", NO_WEAKENING, ["macaulay"], floor=0.01, leave_out=False, B=20)
    assert v["weakening"].decision == "fails" and v["weakening"].p <= 0.05
    assert decision.data.weakening.slope > 0


def test_the_decision_rule_and_a_verdict_that_flips_under_a_variant_is_undecided():
    assert decide(0.95, 100, 100) == "holds" and decide(0.05, 100, 100) == "fails"
    assert decide(0.5, 100, 100) == decide(1.0, 40, 100) == decide(None, 0, 100) == "undecided"
    claim = Claim("toy", "x is true", "nowhere", lambda a: a.x, lambda a: f"x = {a.x}")
    yes, no, na = SimpleNamespace(x=True), SimpleNamespace(x=False), SimpleNamespace(x=None)
    steady = evaluate(claim, yes, [yes] * 99 + [no], {"floor 0 %": yes, "without A": na})
    assert steady.decision == "holds" and steady.p == pytest.approx(0.99) and not steady.flipped_by
    flipped = evaluate(claim, yes, [yes] * 100, {"floor 0 %": yes, "floor 5 %": no})
    assert flipped.bootstrap_decision == "holds" and flipped.decision == "undecided"
    assert flipped.flipped_by == ["floor 5 %"] and "flipped by floor 5 %" in flipped.report_line()
    failing = evaluate(claim, no, [no] * 60 + [na] * 40, {"without A": yes})
    assert failing.decision == "undecided" and failing.evaluated == 60 and failing.not_evaluable == 40
    # p = 0.96 from 100 resamples is 0.5 Monte Carlo standard errors above 0.95: another seed could flip it
    marginal = evaluate(claim, yes, [yes] * 96 + [no] * 4, {})
    assert marginal.bootstrap_decision == "holds" and marginal.decision == "undecided"
    assert marginal.flipped_by == [MONTE_CARLO]
    assert evaluate(claim, yes, [yes] * 1000 + [no] * 20, {}).decision == "holds"  # 0.98 +/- 0.004
