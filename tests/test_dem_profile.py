"""Velocity profiles and their homogeneity (dem.profile) on prescribed grain velocities."""
import numpy as np
import pytest

from dem import profile


def sample(rng, velocity_of_y, n_samples=50, n_grains=2000, height=40.0, noise=0.0):
    """Per-sample bin sums for grains at uniform random y with v_x = velocity_of_y(y) + noise."""
    n_bins = 20
    masses, momenta = [], []
    for _ in range(n_samples):
        y = rng.uniform(0.0, height, n_grains)
        m = np.pi * rng.uniform(0.8, 1.2, n_grains) ** 2 / 4
        vx = velocity_of_y(y) + rng.normal(0.0, noise, n_grains) if noise else velocity_of_y(y)
        bm, bp = profile.bin_momentum(y, vx, m, height, n_bins)
        masses.append(bm)
        momenta.append(bp)
    return np.array(masses), np.array(momenta), np.full(n_samples, height)


def test_default_bins_are_about_two_diameters_thick():
    assert profile.default_bins(10000) == 50
    assert profile.default_bins(2000) == 22
    assert profile.default_bins(10) == 8


def test_bins_are_mass_weighted_brute_force():
    rng = np.random.default_rng(0)
    y, vx, m = rng.uniform(0, 10, 200), rng.normal(size=200), rng.uniform(0.5, 1.5, 200)
    bm, bp = profile.bin_momentum(y, vx, m, 10.0, 5)
    for b in range(5):
        inside = (y >= 2 * b) & (y < 2 * b + 2)
        assert bm[b] == pytest.approx(m[inside].sum())
        assert bp[b] / bm[b] == pytest.approx(np.sum(m[inside] * vx[inside]) / m[inside].sum())


def test_linear_profile_is_homogeneous_and_recovered():
    rng = np.random.default_rng(1)
    gdot, height = 0.1, 40.0
    masses, momenta, heights = sample(rng, lambda y: gdot * (y - height / 2), noise=0.05, height=height)
    frame, hom = profile.window_profile(masses, momenta, heights, gdot)
    assert np.all(np.abs(frame["deviation"]) < 4 * frame["vx_err"] + 1e-3)
    assert hom.homogeneous and hom.delta_v < 0.05
    assert hom.delta_v2 == pytest.approx(hom.delta_v2_noise, rel=0.6)  # what is left is noise


def test_two_sliding_blocks_give_one():
    rng = np.random.default_rng(2)
    gdot, height = 0.1, 40.0
    masses, momenta, heights = sample(rng, lambda y: np.where(y < height / 2, -0.5, 0.5) * gdot * height,
                                      n_samples=5, height=height)
    frame, hom = profile.window_profile(masses, momenta, heights, gdot)
    assert hom.delta_v2 == pytest.approx(1.0, rel=0.01)  # midpoint rule on 20 bins: 1 - 1/n^2
    assert not hom.homogeneous
    assert hom.delta_v2_noise < 1e-20  # rigid blocks: no scatter inside a bin


def test_error_bar_matches_the_grain_scatter():
    rng = np.random.default_rng(3)
    sigma, n_samples, n_grains = 0.2, 60, 2000
    masses, momenta, heights = sample(rng, lambda y: 0.0 * y, n_samples=n_samples, n_grains=n_grains,
                                      noise=sigma)
    frame, _ = profile.window_profile(masses, momenta, heights, 0.1)
    per_bin = n_grains / 20 * n_samples
    # mass-weighted mean of independent velocities: sigma^2 sum m^2/(sum m)^2; <m^2>/<m>^2 = <d^4>/<d^2>^2 = 1.0521 for
    # d in U[0.8, 1.2]
    expected = sigma * np.sqrt(1.0521 / per_bin)
    assert np.median(frame["vx_err"]) == pytest.approx(expected, rel=0.2)
    assert np.std(frame["vx"]) == pytest.approx(expected, rel=0.35)


def test_empty_bin_and_positions_outside_the_cell_are_errors():
    with pytest.raises(ValueError, match=r"y must lie in \[0, height"):
        profile.bin_momentum([0.5, 10.0], [0, 0], [1, 1], 10.0, 4)
    masses = np.ones((5, 4))
    masses[:, 2] = 0.0
    with pytest.raises(ValueError, match=r"bins \[2\] of 4 received no grain"):
        profile.window_profile(masses, np.zeros((5, 4)), np.full(5, 10.0), 0.1)
