"""The six laws against values computed by hand, their limits, derivatives and domain errors."""
import math

import numpy as np
import pandas as pd
import pytest

from rheology import laws
from rheology.laws import LAWS, berger, gu, macaulay, mandal, mu_d, rognon, roy
from rheology.numbers import dissipation_coefficient

BASE = dict(mu_s=0.25, mu_2=0.85, I_0=0.4)


def hand_mu_d(I):
    return 0.25 + 0.6 / (1 + 0.4 / I)


@pytest.mark.parametrize("I,C,K", [(0.01, 0.0, 1e-3), (0.05, 5.0, 1e-3), (0.2, 30.0, 1e-2), (0.003, 50.0, 1e-4)])
def test_laws_against_hand_values(I, C, K):
    W = C * math.sqrt(K) / I
    assert mu_d(I, **BASE) == pytest.approx(hand_mu_d(I), rel=1e-14)
    assert macaulay(I, C, K, **BASE, b=0.3, I_1=0.02) == pytest.approx(
        hand_mu_d(I) * (1 + 0.3 * W / (1 + 0.02 / I)), rel=1e-12)
    assert rognon(I, C, K, mu_min0=0.26, mu_minC=0.01, b0=1.1, bC=0.05) == pytest.approx(
        (0.26 + 0.01 * C) + (1.1 + 0.05 * C) * I, rel=1e-12)
    assert roy(I, C, K, **BASE, a=1.47, K_0=0.9) == pytest.approx(
        hand_mu_d(I) * (1 - math.sqrt(K / 0.9)) * (1 + 1.47 * C), rel=1e-12)
    Ic = I / math.sqrt(1 + 2.0 * C)
    assert berger(I, C, K, **BASE, a0=0.05, a1=3.0, a2=2.0) == pytest.approx(
        hand_mu_d(I) + 0.05 * C / (1 - 3.0 * math.log(1 - Ic)), rel=1e-12)
    alpha = 0.2
    Ce = C**1.5 * math.sqrt(K) / alpha**0.25
    Ice = I / math.sqrt(1 + 2.0 * Ce)
    assert mandal(I, C, K, alpha=alpha, **BASE, a0=0.05, a1=3.0, a2=2.0) == pytest.approx(
        hand_mu_d(I) + 0.05 * Ce / (1 - 3.0 * math.log(1 - Ice)), rel=1e-12)
    phi = 0.78
    cohesion = 0.0 if C == 0 else 0.4 * phi * (phi - 0.5) * C / (I / (2.0 * math.sqrt(C)) + 1)
    assert gu(I, C, K, phi=phi, **BASE, a0=0.05, a1=0.01, a2=0.4, a3=0.5, a4=2.0) == pytest.approx(
        hand_mu_d(I) + 0.05 / (I * math.sqrt(K) / 0.01 + 1) ** 1.5 + cohesion, rel=1e-12)


def test_macaulay_limits():
    I = np.geomspace(1e-3, 0.5, 20)
    p = dict(**BASE, b=0.5, I_1=0.03)
    # C = 0: the base law
    np.testing.assert_allclose(macaulay(I, 0.0, 1e-3, **p), mu_d(I, **BASE), rtol=1e-14)
    C, K = 20.0, 1e-3
    g = macaulay(I, C, K, **p) / mu_d(I, **BASE)
    # I << I_1: cohesive-strength regime, eq. 6, g -> 1 + b C K^1/2 / I_1
    small = 1e-6
    expected = 1 + 0.5 * C * math.sqrt(K) / 0.03
    assert macaulay(small, C, K, **p) / mu_d(small, **BASE) == pytest.approx(expected, rel=1e-4)
    # I >> I_1: cohesive-energy regime, eq. 7, g -> 1 + b W
    big = 1e3
    assert macaulay(big, C, K, **p) / mu_d(big, **BASE) == pytest.approx(1 + 0.5 * C * math.sqrt(K) / big, rel=1e-4)
    assert np.all(np.diff(g) < 0)  # cohesion matters less as I grows


def test_mandal_equals_berger_when_effective_cohesion_is_C():
    # C_eff = C when C^(1/2) K^(1/2) = alpha^(1/4)
    C, alpha = 4.0, 0.3
    K = alpha**0.5 / C
    I = np.array([0.01, 0.05, 0.2])
    p = dict(**BASE, a0=0.05, a1=3.0, a2=2.0)
    np.testing.assert_allclose(mandal(I, C, K, alpha=alpha, **p), berger(I, C, K, **p), rtol=1e-12)


def test_roy_stiff_limit_and_gu_without_cohesion():
    I = np.array([0.01, 0.1])
    expected = mu_d(I, **BASE) * (1 + 1.47 * 3.0)
    np.testing.assert_allclose(roy(I, 3.0, 1e-14, **BASE, a=1.47, K_0=0.9), expected, rtol=1e-6)
    gp = dict(**BASE, a0=0.05, a1=0.01, a2=0.4, a3=0.5, a4=2.0)
    K = 1e-3
    np.testing.assert_allclose(gu(I, 0.0, K, phi=0.8, **gp),
                               mu_d(I, **BASE) + 0.05 / (I * math.sqrt(K) / 0.01 + 1) ** 1.5, rtol=1e-14)


@pytest.mark.parametrize("name", sorted(LAWS))
def test_derivative_matches_finite_difference(name):
    law = LAWS[name]
    extra = {"phi": 0.8} if name == "gu" else {"alpha": dissipation_coefficient(0.5)} if name == "mandal" else {}
    for I, C, K in [(0.01, 5.0, 1e-3), (0.1, 20.0, 1e-2), (0.05, 0.0, 1e-4)]:
        h = 1e-6 * I
        numeric = (law.mu(I + h, C, K, **extra) - law.mu(I - h, C, K, **extra)) / (2 * h)
        assert law.dmu_dI(I, C, K, **extra) == pytest.approx(numeric, rel=1e-6, abs=1e-9)
        assert law.viscosity(I, C, K, **extra) == pytest.approx(law.mu(I, C, K, **extra) / I)


def test_arrays_and_pandas_columns():
    table = pd.DataFrame({"I": [0.01, 0.1, 0.2], "C": [0.0, 5.0, 10.0], "K": [1e-3, 1e-3, 1e-2]})
    out = LAWS["macaulay"].mu(table["I"], table["C"], table["K"])
    expected = [LAWS["macaulay"].mu(r.I, r.C, r.K) for r in table.itertuples()]
    np.testing.assert_allclose(np.asarray(out), expected, rtol=1e-14)
    # broadcasting a scalar C and K over an array of I
    assert LAWS["roy"].mu(np.array([0.01, 0.1]), 1.0, 1e-3).shape == (2,)


@pytest.mark.parametrize("kwargs,match", [
    (dict(I=0.0, C=1.0, K=1e-3), r"I = 0.0 is out of range; allowed: I > 0"),
    (dict(I=-0.1, C=1.0, K=1e-3), r"I = -0.1"),
    (dict(I=0.1, C=-1.0, K=1e-3), r"C = -1.0 is out of range; allowed: C >= 0"),
    (dict(I=0.1, C=1.0, K=0.0), r"K = 0.0 is out of range; allowed: K > 0"),
    (dict(I=np.nan, C=1.0, K=1e-3), r"I contains NaN"),
    (dict(I=[0.1, 0.2], C=[1.0, np.nan], K=1e-3), r"C contains NaN"),
])
def test_domain_errors_name_parameter_value_and_range(kwargs, match):
    for name, law in LAWS.items():
        extra = {"phi": 0.8} if name == "gu" else {"alpha": 0.2} if name == "mandal" else {}
        with pytest.raises(ValueError, match=match):
            law.mu(kwargs["I"], kwargs["C"], kwargs["K"], **extra)


def test_berger_and_mandal_need_Ic_below_one():
    with pytest.raises(ValueError, match=r"I_c = I/\(1 \+ a2 C\)\^\(1/2\) = 1.5 is out of range"):
        berger(1.5, 0.0, 1e-3, **BASE, a0=0.05, a1=1.0, a2=1.0)
    with pytest.raises(ValueError, match=r"I_c"):
        mandal(2.0, 1.0, 1e-3, alpha=0.2, **BASE, a0=0.05, a1=1.0, a2=0.1)


def test_extra_inputs_missing_or_out_of_range():
    with pytest.raises(ValueError, match=r"law 'gu' needs the input 'phi'"):
        LAWS["gu"].mu(0.1, 1.0, 1e-3)
    with pytest.raises(ValueError, match=r"phi = 1.2 is out of range"):
        LAWS["gu"].mu(0.1, 1.0, 1e-3, phi=1.2)
    with pytest.raises(ValueError, match=r"law 'mandal' needs the input 'alpha'"):
        LAWS["mandal"].mu(0.1, 1.0, 1e-3)
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match=rf"alpha = {bad} is out of range; allowed: alpha in \(0.0, 1.0\]"):
            LAWS["mandal"].mu(0.1, 1.0, 1e-3, alpha=bad)
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['bb'\] for law 'macaulay'"):
        LAWS["macaulay"].mu(0.1, 1.0, 1e-3, bb=1.0)


def test_registry_metadata():
    from rheology.laws import SEED_LAWS

    assert [law.name for law in SEED_LAWS] == ["macaulay", "rognon", "roy", "berger", "mandal", "gu"]
    assert set(LAWS) == {law.name for law in SEED_LAWS} | {"roy_published", "macaulay_beta", "macaulay_kdry"}
    assert LAWS["roy"].defaults["a"] == 1.47 and "published" in LAWS["roy"].sources["a"]
    assert LAWS["gu"].extra_inputs == ("phi",) and LAWS["mandal"].extra_inputs == ("alpha",)
    for law in LAWS.values():
        assert set(law.bounds) == set(law.parameters) == set(law.defaults) == set(law.sources)
        for name, (lo, hi) in law.bounds.items():
            assert lo <= law.defaults[name] <= hi
    # the law functions name their parameters in their signatures, as the registry does
    import inspect
    for law in LAWS.values():
        kwonly = [p.name for p in inspect.signature(law.function).parameters.values() if p.kind == p.KEYWORD_ONLY]
        assert set(kwonly) == set(law.parameters) | set(law.extra_inputs)
    assert laws.__all__


def test_fitted_defaults_replace_starting_values_but_not_published_constants(tmp_path):
    import json

    from rheology.laws import with_fitted_defaults

    record = {"dataset": "data/dem/table.parquet", "command": "python scripts/fit_defaults.py x", "version": "9",
              "laws": {"macaulay": {"b": 0.123, "I_1": 0.045}, "roy": {"a": 2.0, "K_0": 0.3}}}
    path = tmp_path / "fitted_defaults.json"
    path.write_text(json.dumps(record))
    laws = with_fitted_defaults(LAWS, path)
    assert laws["macaulay"].defaults["b"] == 0.123 and "fit to data/dem/table.parquet" in laws["macaulay"].sources["b"]
    assert laws["macaulay"].defaults["mu_s"] == LAWS["macaulay"].defaults["mu_s"]
    assert laws["roy"].defaults["a"] == 1.47 and laws["roy"].defaults["K_0"] == 0.3  # published a is kept
    assert with_fitted_defaults(LAWS, tmp_path / "absent.json") is LAWS
