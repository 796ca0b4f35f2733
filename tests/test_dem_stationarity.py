"""Steady-state detection and error bars (dem.stationarity) on synthetic series with known statistics.

An AR(1) series x_t = a x_{t-1} + noise has the exact statistical inefficiency g = (1 + a)/(1 - a), so the
standard error of the mean of n samples of unit variance is sqrt(g/n).
"""
import numpy as np
import pytest

from dem import stationarity as steady


def ar1(n, a, rng, sigma=1.0):
    """Stationary AR(1) series of variance sigma^2 and lag-one correlation a."""
    noise = rng.normal(0.0, sigma * np.sqrt(1.0 - a * a), n)
    x = np.empty(n)
    x[0] = rng.normal(0.0, sigma)
    for t in range(1, n):
        x[t] = a * x[t - 1] + noise[t]
    return x


@pytest.mark.parametrize("a", [0.0, 0.5, 0.9])
def test_statistical_inefficiency_of_ar1(a):
    rng = np.random.default_rng(7)
    g = np.mean([steady.statistical_inefficiency(ar1(4000, a, rng)) for _ in range(10)])
    assert g == pytest.approx((1 + a) / (1 - a), rel=0.15)


@pytest.mark.parametrize("a", [0.0, 0.8])
def test_block_error_matches_the_spread_of_independent_means(a):
    rng = np.random.default_rng(11)
    n = 2048
    results = [steady.block_mean(ar1(n, a, rng)) for _ in range(100)]
    exact = np.sqrt((1 + a) / (1 - a) / n)
    spread = np.std([r.mean for r in results])
    assert np.mean([r.error for r in results]) == pytest.approx(exact, rel=0.2)
    assert spread == pytest.approx(exact, rel=0.25)
    assert all(r.converged for r in results)


def test_block_error_of_a_short_strongly_correlated_series_is_not_converged():
    rng = np.random.default_rng(3)
    result = steady.block_mean(ar1(64, 0.999, rng))
    assert not result.converged


def test_constant_series_has_zero_error_and_unit_inefficiency():
    assert steady.block_mean(np.full(100, 0.3)).error == 0.0
    assert steady.statistical_inefficiency(np.full(100, 0.3)) == 1.0


def relaxation(rng, n=2000, tau=100.0, amplitude=0.2, noise=0.01):
    t = np.arange(n)
    return 0.3 + amplitude * np.exp(-t / tau) + ar1(n, 0.8, rng, noise)


@pytest.mark.parametrize("seed", range(5))
def test_start_lies_after_the_transient(seed):
    rng = np.random.default_rng(seed)
    series = {"mu": relaxation(rng), "H": 50.0 + ar1(2000, 0.8, rng, 0.05)}
    window = steady.steady_window(series)
    assert window.steady, window.reason
    # by 2 tau the transient is 0.027, nearly 3 noise amplitudes; by 7 tau it is far below the noise
    assert 200 <= window.start <= 700
    mean = steady.block_mean(series["mu"][window.start:])
    assert abs(mean.mean - 0.3) < 3 * mean.error + 1e-3


@pytest.mark.parametrize("seed", range(5))
def test_stationary_series_starts_near_zero(seed):
    rng = np.random.default_rng(100 + seed)
    window = steady.steady_window({"mu": ar1(2000, 0.8, rng, 0.01), "H": ar1(2000, 0.8, rng, 0.05)})
    assert window.steady, window.reason
    assert window.start <= 0.25 * 2000


@pytest.mark.parametrize("seed", range(5))
def test_drift_has_no_steady_window(seed):
    rng = np.random.default_rng(200 + seed)
    t = np.arange(2000)
    window = steady.steady_window({"mu": 0.3 + 5e-5 * t + ar1(2000, 0.8, rng, 0.01),
                                   "H": ar1(2000, 0.8, rng, 0.05)})
    assert not window.steady
    assert "mu drifts" in window.reason and "run longer" in window.reason
    assert window.drift_sigma["mu"] > 3.0


def test_too_short_a_series_is_reported():
    rng = np.random.default_rng(0)
    window = steady.steady_window({"mu": ar1(40, 0.5, rng), "H": ar1(40, 0.5, rng)}, min_samples=32)
    assert not window.steady and "fewer than 32" in window.reason


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="missing"):
        steady.steady_window({"mu": np.zeros(100)})
    with pytest.raises(ValueError, match="non-finite"):
        steady.steady_window({"mu": np.r_[np.zeros(50), np.nan, np.zeros(49)], "H": np.zeros(100)})
    with pytest.raises(ValueError, match="different lengths"):
        steady.steady_window({"mu": np.zeros(100), "H": np.zeros(90)})
    with pytest.raises(ValueError, match="max_start_fraction"):
        steady.equilibration_start(np.zeros(100), max_start_fraction=1.0)


def test_ratio_of_means_and_its_delta_method_error():
    from dem.stationarity import ratio_mean

    rng = np.random.default_rng(7)
    n, reps = 4000, 300
    estimates, errors = [], []
    for _ in range(reps):
        P = 1.0 + 0.5 * rng.standard_normal(n)  # fluctuates through 0 now and then
        tau = 0.4 * P + 0.05 * rng.standard_normal(n)
        r = ratio_mean(tau, P)
        estimates.append(r.mean)
        errors.append(r.error)
    estimates = np.array(estimates)
    assert (P <= 0).any()  # a mean of tau/P would be undefined or wild here
    assert estimates.mean() == pytest.approx(0.4, abs=3 * estimates.std() / np.sqrt(reps))
    # the error estimate matches the scatter of independent estimates
    assert np.mean(errors) == pytest.approx(estimates.std(ddof=1), rel=0.15)
    exact = ratio_mean(0.3 * np.arange(1.0, 9.0), np.arange(1.0, 9.0))
    assert exact.mean == pytest.approx(0.3) and exact.error == pytest.approx(0.0, abs=1e-15)


def test_a_negligible_drift_does_not_fail_the_window():
    rng = np.random.default_rng(3)
    n = 2000
    H = 50.0 + 1e-4 * rng.standard_normal(n) + np.linspace(0.0, 0.02, n)  # 0.04 % drift, many sigma
    mu = 0.4 + 0.01 * rng.standard_normal(n)
    frame = {"mu": mu, "H": H}
    strict = steady.steady_window(frame)
    assert not strict.steady and "H drifts" in strict.reason
    tolerant = steady.steady_window(frame, tolerances={"H": 0.002})
    assert tolerant.steady
    # a drift above the tolerance still fails
    big = {"mu": mu, "H": 50.0 + np.linspace(0.0, 1.0, n)}
    assert not steady.steady_window(big, tolerances={"H": 0.002}).steady


def test_linear_drift_error_is_honest_for_correlated_noise():
    """Over many AR(1) series without a trend the fitted drift scatters as its error says, and a drift of
    six such errors is found every time."""
    rng = np.random.default_rng(21)
    z = []
    for _ in range(60):
        x = ar1(4000, 0.9, rng)
        d = steady.linear_drift(x)
        assert d.converged
        z.append(d.drift / d.error)
    assert 0.7 < np.std(z) < 1.4 and np.mean(np.abs(np.array(z)) > 3) < 0.05
    x = ar1(4000, 0.9, rng)
    error = steady.linear_drift(x).error
    assert abs(steady.linear_drift(x + np.linspace(0, 6 * error, 4000)).drift) > 3 * error


def frame(rng, n=2000, P_mean=1.0):
    return {"tau": 0.4 + ar1(n, 0.8, rng, 0.01), "H": 50.0 + ar1(n, 0.8, rng, 0.05),
            "P": P_mean + ar1(n, 0.8, rng, 0.05), "strain": np.linspace(0.0, 10.0, n)}


def test_the_pressure_identity_is_the_H_test_with_its_tolerance():
    """A mean pressure off P0 is a moving H (the barostat): it no longer fails a window on its own; the H
    test decides, and an H drift within its tolerance passes whatever <P> is."""
    rng = np.random.default_rng(22)
    args = dict(names=("tau", "H"), strain="strain", min_strain=5.0, pressure="P", target_pressure=1.0)
    off = steady.steady_window(frame(rng, P_mean=0.97), **args)  # ~10 sigma below P0, H stationary
    assert off.steady and off.decided_by == "all tests passed" and "pressure" not in off.tests
    assert "against P0 = 1" in off.tests["trend:H"]["detail"]
    creeping = frame(rng, P_mean=0.97)
    creeping["H"] = creeping["H"] + np.linspace(0.0, 0.05, creeping["H"].size)  # 0.1 % of H, many sigma
    assert not steady.steady_window(creeping, **args).steady_for("H")
    tolerant = steady.steady_window(creeping, **args, tolerances={"H": 0.002}, tolerance_strain=10.0)
    assert tolerant.steady_for("H") and tolerant.steady


def test_a_window_shorter_than_the_minimum_strain_is_not_steady():
    rng = np.random.default_rng(23)
    window = steady.steady_window(frame(rng), names=("tau", "H"), strain="strain", min_strain=12.0)
    assert not window.steady and window.decided_by == "length" and "strain 12 needed" in window.reason
    assert not window.steady_for("tau") and not window.steady_for("H")


def test_errors_not_converged_are_not_a_steady_window():
    """A series far longer correlated than the window: its half-means may agree, but only because their
    errors are lower bounds; that quantity is not steady, the other is."""
    rng = np.random.default_rng(24)
    series = {"tau": ar1(400, 0.995, rng, 0.01), "H": 50.0 + ar1(400, 0.5, rng, 0.05)}
    window = steady.steady_window(series, names=("tau", "H"))
    assert not window.steady and "tau: " in window.decided_by and "converged" in window.decided_by
    assert not window.tests["converged:tau"]["passed"] and window.tests["converged:H"]["passed"]
    assert window.steady_for("H") and not window.steady_for("tau")


def test_a_creeping_phi_with_a_stationary_mu_is_steady_in_mu_only():
    """phi falls by 0.3 % per 10 strain (above its 0.2 % tolerance, many sigma) while mu is stationary:
    the window says mu is steady and phi is not, and the verdict names phi alone."""
    rng = np.random.default_rng(25)
    n = 4000
    strain = np.linspace(0.0, 40.0, n)
    phi = 0.65 * (1.0 - 0.003 * strain / 10.0) + ar1(n, 0.8, rng, 2e-4)
    mu = 0.45 + ar1(n, 0.8, rng, 0.02)
    tolerances = {"mu": 0.01, "phi": 0.002}
    window = steady.steady_window({"mu": mu, "phi": phi, "strain": strain}, names=("mu", "phi"), strain="strain",
                                  tolerances=tolerances, tolerance_strain=10.0)
    assert window.steady_for("mu") and not window.steady_for("phi") and not window.steady
    assert window.decided_by.startswith("phi: ") and "mu:" not in window.decided_by
    # the same creep at half the rate is within the tolerance: steady in both
    slow = 0.65 * (1.0 - 0.001 * strain / 10.0) + ar1(n, 0.8, rng, 2e-4)
    both = steady.steady_window({"mu": mu, "phi": slow, "strain": strain}, names=("mu", "phi"), strain="strain",
                                tolerances=tolerances, tolerance_strain=10.0)
    assert both.steady and both.decided_by == "all tests passed"


def test_a_tolerance_per_strain_is_a_rate():
    """tolerance_strain: H creeping by 0.15 % per 10 strain passes a tolerance of 0.2 % per 10 strain over
    a window of 10 strain and of 40 (a rate, not a total), and fails one of 0.1 % (many sigma).  (A start
    searched over most of the series would put a steady drift down to a transient and cut the window.)"""
    rng = np.random.default_rng(26)
    for span in (10.0, 40.0):
        n = int(100 * span)
        strain = np.linspace(0.0, span, n)
        H = 50.0 * (1.0 + 0.0015 * strain / 10.0) + ar1(n, 0.5, rng, 1e-3)
        series = {"H": H, "mu": 0.4 + ar1(n, 0.5, rng, 0.01), "strain": strain}
        for tolerance, passes in ((0.002, True), (0.001, False)):
            window = steady.steady_window(series, names=("mu", "H"), strain="strain", tolerances={"H": tolerance},
                                          tolerance_strain=10.0, max_start_fraction=0.05)  # the whole series
            assert window.start < 0.05 * n
            assert window.steady_for("H") is passes, window.tests["trend:H"]["detail"]
    with pytest.raises(ValueError, match="tolerance_strain"):
        steady.steady_window({"mu": np.zeros(100), "H": np.zeros(100)}, tolerance_strain=10.0)


def test_an_understated_error_is_detected_on_an_ar1_series():
    """AR(1) with a = 0.96 (g = 49): blocks of 1000 samples, 40 g long, scatter as the true error
    sqrt(g/n) says.  The white-noise error 1/sqrt(n), 7 times too small, is flagged; the block-averaging
    error is not, and neither is the true error on most series (5 % false alarms by construction)."""
    rng = np.random.default_rng(27)
    a, n, length = 0.96, 40000, 1000
    exact = np.sqrt((1 + a) / (1 - a) / n)
    flagged_true, scatters = 0, []
    for _ in range(20):
        x = ar1(n, a, rng)
        scatter, n_blocks = steady.block_scatter_error(x, length)
        scatters.append(scatter)
        assert n_blocks == 40
        assert steady.error_understated(1.0 / np.sqrt(n), scatter, n_blocks)
        assert not steady.error_understated(steady.block_mean(x).error * 1.3, scatter, n_blocks)
        flagged_true += steady.error_understated(exact, scatter, n_blocks)
    assert np.mean(scatters) == pytest.approx(exact, rel=0.15)
    assert flagged_true <= 3
    assert np.isnan(steady.block_scatter_error(np.zeros(100), 40)[0])  # 2 blocks: no scatter error
    assert not steady.error_understated(0.1, np.nan, 2)


def test_the_ratio_series_has_the_ratio_as_mean_and_follows_its_drift():
    rng = np.random.default_rng(28)
    n = 4000
    P = 1.0 + 0.5 * rng.standard_normal(n)
    mu_t = 0.4 + 0.05 * np.arange(n) / n  # mu drifts by 0.05 over the series
    tau = mu_t * P + 0.02 * rng.standard_normal(n)
    series = steady.ratio_series(tau, P)
    assert series.mean() == pytest.approx(tau.mean() / P.mean(), rel=1e-12)
    assert steady.linear_drift(series).drift == pytest.approx(0.05, abs=0.015)
    assert steady.ratio_mean(tau, P).error == pytest.approx(steady.block_mean(series).error, rel=1e-9)
