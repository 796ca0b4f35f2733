"""Error models: the likelihood and information criteria against hand values, the ML floor against a
brute-force profile likelihood, and recovery of a known systematic floor from synthetic data."""
import numpy as np
import pytest
from scipy.stats import norm

from rheology.bootstrap import bootstrap_fit
from rheology.error_model import ErrorModel, akaike_weights, information_criteria, neg2_log_likelihood, regime_floor
from rheology.fit import fit_law
from rheology.synthetic import synthetic_table

MACAULAY = dict(mu_s=0.28, mu_2=0.75, I_0=0.35, b=0.35, I_1=0.04)
GRID = dict(I=np.geomspace(0.005, 0.3, 7), C=[0.0, 2.0, 5.0, 10.0, 20.0], K=[1e-4, 1e-3, 1e-2])


def test_likelihood_and_criteria_against_hand_values():
    r, var = np.array([0.1, -0.2, 0.05]), np.array([0.01, 0.04, 0.02])
    assert neg2_log_likelihood(r, var) == pytest.approx(-2 * norm.logpdf(r, scale=np.sqrt(var)).sum(), rel=1e-12)
    c = information_criteria(10.0, k=3, n=20)
    assert c["aic"] == 16.0 and c["aicc"] == pytest.approx(16.0 + 24 / 16)
    assert c["bic"] == pytest.approx(10 + 3 * np.log(20))
    assert information_criteria(10.0, k=3, n=4)["aicc"] == np.inf  # n <= k + 1: no finite AICc
    assert akaike_weights([1.0, np.inf]).tolist() == [1.0, 0.0]


def test_error_model_forms_and_messages():
    err, mu = np.array([0.01, 0.02]), np.array([0.5, 1.0])
    np.testing.assert_allclose(ErrorModel("relative").variance(err, mu, 0.1), err**2 + (0.1 * mu) ** 2)
    np.testing.assert_allclose(ErrorModel("absolute").variance(err, mu, 0.1), err**2 + 0.01)
    np.testing.assert_allclose(ErrorModel("none").variance(err, mu, 0.0), err**2)
    assert ErrorModel().fitted and not ErrorModel("relative", 0.02).fitted and not ErrorModel("none").fitted
    expected = r"error model kind 'x' is unknown; allowed: \['relative', 'absolute', 'none'\]"
    with pytest.raises(ValueError, match=expected):
        ErrorModel("x")
    with pytest.raises(ValueError, match=r"error floor = -0.1 is out of range; allowed: floor >= 0"):
        ErrorModel("relative", -0.1)
    table = synthetic_table("macaulay", MACAULAY, **GRID, noise=0.0, seed=1)  # no mu_err column
    with pytest.raises(ValueError, match="kind 'none' needs the table's mu_err column"):
        fit_law(table, "macaulay", error_model=ErrorModel("none"))
    # without mu_err the absolute model is least squares with the ML variance: s^2 = mean residual^2
    fit = fit_law(table.assign(mu=table["mu"] + 0.01 * np.random.default_rng(0).standard_normal(len(table))),
                  "macaulay", error_model=ErrorModel("absolute"), tol=1e-12)  # the identity holds at the optimum
    raw = fit.residuals * fit.sigma
    assert fit.floor == pytest.approx(np.sqrt(np.mean(raw**2)), rel=1e-3)


def test_fitted_floor_is_the_maximum_of_the_profile_likelihood():
    """The one-fit ML (augmented residuals) against a brute-force search: refit at fixed floors."""
    table = synthetic_table("macaulay", MACAULAY, **GRID, noise=0.01, floor=0.04, seed=3)
    joint = fit_law(table, "macaulay")
    grid = joint.floor * np.array([0.8, 0.9, 0.97, 1.0, 1.03, 1.1, 1.25])
    profile = [fit_law(table, "macaulay", error_model=ErrorModel("relative", f)).loglike for f in grid]
    assert int(np.argmax(profile)) == 3  # the fitted floor is the profile's maximum
    assert joint.loglike == pytest.approx(max(profile), abs=1e-6)
    assert joint.nvarys == 6 and joint.aic == pytest.approx(-2 * joint.loglike + 12)
    fixed = fit_law(table, "macaulay", error_model=ErrorModel("relative", joint.floor))
    assert fixed.nvarys == 5 and fixed.aic == pytest.approx(-2 * fixed.loglike + 10)


def test_a_known_systematic_floor_and_the_parameters_are_recovered_with_bootstrap_intervals():
    table = synthetic_table("macaulay", MACAULAY, **GRID, noise=0.01, floor=0.03, seed=7)
    # 99 % intervals: five parameters at once, so that a miss by chance has odds ~5 %, not ~23 %
    fit = bootstrap_fit(table, "macaulay", B=100, seed=1, level=0.99)
    assert fit.bootstrap == {"B": 100, "failed": 0, "unit": "run", "seed": 1}
    # The floor: its Gauss-Newton stderr matched the spread of the ML floor over 40 such tables (0.0026
    # against 0.0025), so 3 stderr is a fair test of recovery.  Its bootstrap interval is too narrow (the
    # resamples see ~63 % distinct runs: rheology.bootstrap), so it is only required to hold the estimate.
    assert fit.floor == pytest.approx(0.03, abs=3 * fit.floor_stderr) and 0.002 < fit.floor_stderr < 0.004
    low, high = fit.intervals["floor"]
    assert low < fit.floor < high and high - low < 0.02
    for name, true in MACAULAY.items():
        low, high = fit.intervals[name]
        assert low <= true <= high, (name, true, fit.intervals[name])
    # with the stat errors only, the same data look 10x worse than their error bars say
    assert fit_law(table, "macaulay", error_model=ErrorModel("none")).redchi > 5 > 1.5 > fit.redchi


def test_regime_floor_recovers_a_known_scatter_and_is_zero_without_one():
    rng = np.random.default_rng(0)
    m = rng.uniform(0.3, 1.5, 4000)
    e = 0.01 * m
    r = rng.standard_normal(m.size) * np.sqrt(e**2 + (0.05 * m) ** 2)
    assert regime_floor(r, e, m) == pytest.approx(0.05, rel=0.05)
    assert regime_floor(rng.standard_normal(m.size) * e, e, m) < 0.002
    assert regime_floor(r, None, m) == pytest.approx(np.sqrt(np.mean((r / m) ** 2)))
