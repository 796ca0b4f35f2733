"""The claims decided on synthetic data with a known answer, and the decision rules themselves."""
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from cohesive.verification.claims import Claim, Context, evaluate
from cohesive.verification.decide import decide_claims
from rheology.regimes import softness_law
from rheology.synthetic import synthetic_table
from rheology.table import validate_table

# like the shipped campaign: a full (I, C) grid at the main softness K = 1e-3, fewer C at K = 1e-4 and 1e-2
MAIN = dict(I=np.geomspace(0.004, 0.3, 9), C=[0.0, 2.0, 5.0, 10.0, 20.0, 40.0], K=[1e-3])
SIDE = dict(I=np.geomspace(0.005, 0.3, 7), C=[0.0, 5.0, 20.0], K=[1e-4, 1e-2])
WEAKENING = dict(mu_s=0.27, mu_2=0.75, I_0=0.4, b=0.05, I_1=0.03)  # d mu/dI < 0 at high C, low I
NO_WEAKENING = dict(WEAKENING, b=0.002)  # the same law with a weak cohesion: mu rises with I everywhere
B = 30


def verdicts(law, params, laws, *, seed=0, floor=0.02, leave_out=False, B=B):
    parts = [synthetic_table(law, params, **grid, noise=0.01, floor=floor, seed=seed + k)
             for k, grid in enumerate((MAIN, SIDE))]
    table = validate_table(pd.concat(parts, ignore_index=True))
    decision = decide_claims(table, laws, B=B, seed=1, leave_out=leave_out)
    return decision, {v.name: v for v in decision.verdicts}


@pytest.mark.parametrize("beta, verdict", [(0.5, "holds"), (1 / 3, "fails")])
def test_the_K_collapse_holds_at_beta_one_half_and_fails_at_one_third(beta, verdict):
    # Macaulay's law with C K^(1/2) -> C K_ref^(1/2) (K/K_ref)^beta: beta = 1/2 is the seed's W, 1/3 Hertz/DMT's
    law = softness_law(1e-3)
    decision, v = verdicts(law, {**WEAKENING, "beta": beta}, ["macaulay"])
    collapse = v["K-collapse"]
    assert collapse.verdict == verdict, (collapse.statistic_text(), collapse.reason)
    low, high = collapse.intervals["beta"]
    assert low <= beta <= high and high - low < 0.1  # the interval covers the truth and separates 1/2 from 1/3
    assert collapse.quote.startswith("Qualitatively, these results are consistent with Macaulay's observation")


@pytest.fixture(scope="module")
def macaulay_data():
    return verdicts("macaulay", WEAKENING, ["macaulay", "rognon"], leave_out=True, B=20)


def test_macaulay_data_decide_macaulays_claims_the_right_way(macaulay_data):
    decision, v = macaulay_data
    for name in ("macaulay (fixed K)", "macaulay (all K)", "weakening", "K-collapse"):
        assert v[name].decided == "holds", (name, v[name].statistic_text(), v[name].reason)
    assert v["energy scaling"].verdict != "fails"  # n is known to about +-0.3 on such data: it may not decide
    # Rognon's law has no softness in it: fitted across K it misses a regime
    assert v["rognon (all K)"].decided == "fails", v["rognon (all K)"].statistic_text()
    assert set(v["weakening"].intervals) == {"d mu/d ln I"} and v["weakening"].intervals["d mu/d ln I"][1] < 0
    ctx = decision.context
    assert ctx.split[0] <= decision.data.I_1 <= ctx.split[1]  # I_1's interval, carried into the split
    labels = set(v["macaulay (all K)"].sensitivity)
    assert {"floor 0 %", "floor 2 %", "floor 5 %"} <= labels and any(k.startswith("without ") for k in labels)
    assert all(x == "n/a" for k, x in v["macaulay (fixed K)"].sensitivity.items() if k.startswith("without "))


def test_weakening_fails_where_the_generating_law_has_none():
    decision, v = verdicts("macaulay", NO_WEAKENING, ["macaulay"], floor=0.01, B=10)
    assert v["weakening"].verdict == "fails" and decision.data.weakening.slope > 0


def test_a_verdict_that_a_variant_changes_is_fragile_not_silenced():
    sign = lambda iv: ("holds", "below") if iv["x"][1] < 0 else (("fails", "above") if iv["x"][0] > 0  # noqa: E731
                                                               else ("undecided", "straddles"))
    claim = Claim("toy", "x is negative.", "nowhere", "x < 0", lambda a, ctx: {"x": a.x}, sign)
    ctx = Context((0.1, 0.2))
    at = lambda x: SimpleNamespace(x=x)  # noqa: E731
    resamples = [at(x) for x in np.linspace(-1.5, -0.5, 100)]
    steady = evaluate(claim, at(-1.0), resamples, {"floor 0 %": at(-0.9), "without A": at(None)}, ctx)
    assert steady.verdict == steady.decided == "holds" and not steady.fragile_by
    assert steady.intervals["x"][1] < 0 and steady.sensitivity == {"floor 0 %": "holds", "without A": "n/a"}
    # a variant that moves x by +1.2 shifts the interval [-1.48, -0.52] across 0: the holds is fragile
    fragile = evaluate(claim, at(-1.0), resamples, {"floor 0 %": at(-0.9), "floor 5 %": at(0.2)}, ctx)
    assert fragile.decided == "holds" and fragile.verdict == "fragile" and fragile.fragile_by == ["floor 5 %"]
    assert "fragile: floor 5 %" in fragile.report_line()
    # too few resamples evaluate it: undecided, never fragile
    sparse = evaluate(claim, at(-1.0), [at(-1.0)] * 10 + [at(None)] * 90, {"floor 5 %": at(0.5)}, ctx)
    assert sparse.verdict == "undecided" and sparse.evaluated == 10 and sparse.sensitivity["floor 5 %"] == "n/a"
