"""Banding over time (dem.shear_bands) on synthetic bin sums whose bands, fluctuations and noise are known."""
import numpy as np
import pytest

from dem.shear_bands import BANDED_FRACTION, HOMOGENEOUS_FRACTION, banding, block_profiles, group_sums
from rheology.homogeneity import delta_v2

N_BINS, HEIGHT, RATE, GROUP_STRAIN = 40, 100.0, 0.05, 0.05
Y = (np.arange(N_BINS) + 0.5) / N_BINS * HEIGHT


def band_profile(centre, width=8.0, background=0.2):
    """u(y) of a band of `width` d at y = centre that carries (1 - background) of the shear."""
    bump = np.exp(-0.5 * (((Y - centre + HEIGHT / 2) % HEIGHT - HEIGHT / 2) / width) ** 2)
    rate = RATE * (background + (1 - background) * bump / bump.mean())
    v = np.cumsum(rate) * HEIGHT / N_BINS
    u = v - RATE * Y
    return u - u.mean()


def bin_sums(u_per_group, rng, noise=0.0, mass=100.0):
    """Grouped mass and momentum sums for the profiles u (n_groups, n_bins), with white noise of standard
    deviation `noise` on each group's bin velocities."""
    n_groups = u_per_group.shape[0]
    v = RATE * Y + u_per_group + noise * rng.standard_normal(u_per_group.shape)
    m = np.full((n_groups, N_BINS), mass)
    return m, m * v, np.full(n_groups, HEIGHT)


def true_delta_v2(u):
    return delta_v2(Y, RATE * Y + u, RATE, HEIGHT)


def test_homogeneous_flow_with_white_noise_is_homogeneous_and_its_noise_is_removed():
    rng = np.random.default_rng(0)
    u = np.zeros((200, N_BINS))
    noise = 0.05 * RATE * HEIGHT  # per group: a raw block Delta v of ~0.1, all noise
    m, p, h = bin_sums(u, rng, noise=noise)
    result = banding(m, p, h, RATE, group_strain=GROUP_STRAIN)
    assert result.classification == "homogeneous"
    assert result.banded_fraction <= HOMOGENEOUS_FRACTION
    # raw block values are well above 0; the corrected ones scatter about 0
    assert np.median(result.track["delta_v2"]) > 5 * abs(np.median(result.track["delta_v2_corrected"]))
    # the window's noise floor (scatter between blocks) accounts for its raw Delta v^2
    assert result.window_delta_v2_corrected == pytest.approx(0.0, abs=0.3 * result.window_delta_v2)


def test_fluctuations_that_renew_every_block_are_noise_not_a_band():
    """Departures from the affine profile that persist for one block and then renew (the correlated
    velocity fluctuations of slow dense flow) are not a band, although each block's raw Delta v > 0.15."""
    rng = np.random.default_rng(1)
    n_blocks, per_block = 20, 10
    u = np.zeros((n_blocks * per_block, N_BINS))
    for b in range(n_blocks):
        u[b * per_block:(b + 1) * per_block] = 1.3 * band_profile(rng.uniform(0, HEIGHT), width=20.0, background=0.6)
    assert np.median([true_delta_v2(row) for row in u]) > 0.15**2
    m, p, h = bin_sums(u, rng, noise=0.005)
    result = banding(m, p, h, RATE, group_strain=GROUP_STRAIN, block_strains=(0.5,))
    # block-to-block fluctuations this large leave each block's value uncertain: never a band
    assert result.classification in ("homogeneous", "unresolved"), result.reason
    # at half their amplitude the blocks are resolved, and homogeneous
    m, p, h = bin_sums(0.5 * u, rng, noise=0.005)
    assert banding(m, p, h, RATE, group_strain=GROUP_STRAIN, block_strains=(0.5,)).classification == "homogeneous"


def test_a_wandering_band_is_banded_although_the_time_average_is_not():
    rng = np.random.default_rng(2)
    n_groups = 300  # 15 strain; the band drifts through the whole cell once
    centres = np.linspace(10.0, 10.0 + HEIGHT, n_groups)
    u = np.array([band_profile(c) for c in centres])
    m, p, h = bin_sums(u, rng, noise=0.01)
    result = banding(m, p, h, RATE, group_strain=GROUP_STRAIN)
    assert result.classification == "banded", result.reason
    assert result.banded_fraction >= BANDED_FRACTION
    assert result.window_delta_v_corrected < 0.15  # the whole-window profile averages the band away
    # the corrected block values recover the band's own Delta v^2
    assert np.median(result.track["delta_v2_corrected"]) == pytest.approx(true_delta_v2(u[0]), rel=0.1)
    # the track follows the band: its centre advances steadily through the cell
    steps = np.diff(np.unwrap(2 * np.pi * result.track["centre"].to_numpy())) / (2 * np.pi)
    assert np.all(steps > -0.05) and steps.sum() == pytest.approx(1.0, abs=0.15)
    # width at half maximum of the local shear rate of a Gaussian band of sigma = 8 d: 2.355 sigma
    assert result.band_width == pytest.approx(2.355 * 8.0, rel=0.2)


@pytest.mark.parametrize("share", [0.4, 0.6])
def test_a_band_present_part_of_the_time_gives_that_banded_fraction(share):
    rng = np.random.default_rng(3)
    n_blocks, per_block = 40, 10
    banded_blocks = np.zeros(n_blocks, dtype=bool)
    episode = 4  # blocks: bands come and go in episodes of 2 strain
    for start in range(0, n_blocks, episode * 5):
        banded_blocks[start:start + int(round(share * 5)) * episode] = True
    u = np.zeros((n_blocks * per_block, N_BINS))
    for b in np.flatnonzero(banded_blocks):
        u[b * per_block:(b + 1) * per_block] = band_profile(30.0)
    m, p, h = bin_sums(u, rng, noise=0.01)
    result = banding(m, p, h, RATE, group_strain=GROUP_STRAIN, block_strains=(0.5,))
    assert result.classification == "intermittent", result.reason
    assert result.banded_fraction == pytest.approx(banded_blocks.mean(), abs=0.05)


def test_noise_comparable_to_the_threshold_is_unresolved():
    """A persistent profile just above the threshold under noise whose Q is four times the threshold: the
    class then rests on the noise estimate, and the flow is reported unresolved, not guessed."""
    rng = np.random.default_rng(4)
    band = band_profile(50.0, width=25.0, background=0.5)
    band *= 0.17 / np.sqrt(true_delta_v2(band))  # Delta v = 0.17, just above 0.15
    u = np.tile(band, (100, 1))  # 5 strain: 10 blocks of 0.5, 20 of 0.25
    m, p, h = bin_sums(u, rng, noise=0.29 * RATE * HEIGHT)  # block noise ~0.1 with blocks of 0.5 strain
    result = banding(m, p, h, RATE, group_strain=GROUP_STRAIN)
    assert result.classification == "unresolved", result.reason
    assert "decides between" in result.reason
    # the same flow with ten times less noise is resolved, and banded
    m, p, h = bin_sums(u, rng, noise=0.029 * RATE * HEIGHT)
    assert banding(m, p, h, RATE, group_strain=GROUP_STRAIN).classification == "banded"


def test_too_short_a_window_is_unresolved():
    rng = np.random.default_rng(5)
    m, p, h = bin_sums(np.zeros((30, N_BINS)), rng, noise=0.01)  # 1.5 strain: 3 blocks of 0.5
    result = banding(m, p, h, RATE, group_strain=GROUP_STRAIN)
    assert result.classification == "unresolved" and "fewer than" in result.reason


def test_block_profiles_are_ratio_estimators_of_the_grouped_sums():
    rng = np.random.default_rng(6)
    mass = rng.uniform(50, 150, (20, N_BINS))
    velocity = RATE * Y + rng.normal(0, 0.1, (20, N_BINS))
    momentum = mass * velocity
    profiles = block_profiles(mass, momentum, np.full(20, HEIGHT), RATE, per_block=5, group_strain=GROUP_STRAIN)
    first = momentum[:5].sum(0) / mass[:5].sum(0) - RATE * Y
    np.testing.assert_allclose(profiles.u[0], first - first.mean(), atol=1e-12)
    assert profiles.delta_v2[0] == pytest.approx(true_delta_v2(first - first.mean()))
    np.testing.assert_allclose(group_sums(np.arange(7.0), 3), [3.0, 12.0])


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="must be"):
        banding(np.ones((10, 4)), np.ones((10, 5)), np.ones(10), RATE, group_strain=0.05)
    with pytest.raises(ValueError, match="group_strain"):
        banding(np.ones((10, 4)), np.ones((10, 4)), np.ones(10), RATE, group_strain=0.0)
    empty = np.ones((10, 4))
    empty[:, 2] = 0.0
    with pytest.raises(ValueError, match="no grain"):
        banding(empty, empty, np.ones(10), RATE, group_strain=0.05)


def test_a_bin_empty_in_short_blocks_leaves_them_out_and_the_longer_blocks_decide():
    """A dilute or clustered flow (C = 63, K = 1e-4 at I = 0.3 in the N = 10^4 campaign) leaves a bin
    without grains in some short blocks: those blocks cannot be measured, the longer ones can."""
    rng = np.random.default_rng(7)
    u = np.array([band_profile(30.0) for _ in range(400)])   # a steady band: 20 strain of groups
    m, p, h = bin_sums(u, rng, noise=0.002)
    m[::8, 5] = 0.0   # every 8th group (0.4 strain) has no grain in bin 5
    p[::8, 5] = 0.0
    m[1::8, 5] = 0.0
    p[1::8, 5] = 0.0
    # blocks of one group (0.05 strain) hit the empty groups; blocks of 0.5 strain always hold full groups
    result = banding(m, p, h, RATE, group_strain=GROUP_STRAIN, block_strains=(0.05, 0.5))
    assert result.classification == "banded" and result.block_strain == 0.5
    # no block length measurable: unresolved, and the reason says why
    m_all = m.copy()
    m_all[:, 5] = 0.0
    m_all[0, 5] = 1.0   # the window as a whole has a grain in every bin
    result = banding(m_all, p, h, RATE, group_strain=GROUP_STRAIN, block_strains=(0.25, 0.5, 1.0))
    assert result.classification == "unresolved" and "without grains" in result.reason
    assert result.window_delta_v2 > 0 and np.isnan(result.banded_fraction)


def wandering_band(rng, n_blocks, per_block, step, width, present):
    """Profiles (n_blocks * per_block groups) of a band of `width` d whose centre stays put within a block
    and jumps by a normal step of rms `step` d between blocks, present in the blocks where `present`."""
    centres = 30.0 + np.cumsum(rng.normal(0.0, step, n_blocks))
    u = np.zeros((n_blocks * per_block, N_BINS))
    for b in np.flatnonzero(present):
        u[b * per_block:(b + 1) * per_block] = band_profile(centres[b] % HEIGHT, width=width)
    return u


def test_a_wandering_band_is_a_steady_state_of_known_width_wander_and_delta_v():
    """A band of sigma = 6 d (FWHM 14.1 d) in every block, its centre jumping by 5 d rms between blocks of
    0.5 strain (10 d per unit strain): width, wandering, banded fraction and block Delta v come back with
    their errors, and the banded fraction is stationary."""
    rng = np.random.default_rng(4)
    n_blocks, per_block = 60, 10
    u = wandering_band(rng, n_blocks, per_block, 5.0, 6.0, np.ones(n_blocks, bool))
    m, p, h = bin_sums(u, rng, noise=0.01)
    result = banding(m, p, h, RATE, group_strain=GROUP_STRAIN, block_strains=(0.5,))
    assert result.classification == "banded" and result.steady, result.steady_detail
    assert result.banded_fraction == 1.0 and 0 < result.banded_fraction_err < 0.05
    assert result.band_width == pytest.approx(2.355 * 6.0, abs=max(3 * result.band_width_err, 2.5))
    assert result.band_width_err < 0.2 * result.band_width
    assert result.band_wander == pytest.approx(5.0 / 0.5, rel=0.2)
    band = np.sqrt(true_delta_v2(band_profile(30.0, width=6.0)))
    # within 5 %: a band that jumps between blocks enters the neighbour differences the noise comes from
    assert result.delta_v_block == pytest.approx(band, abs=3 * result.delta_v_block_err + 0.05 * band)


@pytest.mark.parametrize("share", [0.5, 0.7])
def test_an_intermittent_band_gives_its_fraction_with_an_error_that_covers_it(share):
    rng = np.random.default_rng(5)
    n_blocks, per_block = 80, 10
    present = np.zeros(n_blocks, bool)
    for start in range(0, n_blocks, 10):  # episodes of 5 strain, the band there for `share` of each
        present[start:start + int(round(share * 10))] = True
    u = wandering_band(rng, n_blocks, per_block, 2.0, 6.0, present)
    m, p, h = bin_sums(u, rng, noise=0.01)
    result = banding(m, p, h, RATE, group_strain=GROUP_STRAIN, block_strains=(0.5,))
    assert result.steady, result.steady_detail
    assert abs(result.banded_fraction - share) <= max(2 * result.banded_fraction_err, 0.03)
    # episodes of 10 blocks: the indicator is correlated, so its error exceeds the binomial one
    assert result.banded_fraction_err > np.sqrt(share * (1 - share) / n_blocks)


def test_a_band_that_sets_in_half_way_is_not_a_steady_banded_fraction():
    rng = np.random.default_rng(6)
    n_blocks, per_block = 60, 10
    present = np.arange(n_blocks) >= n_blocks // 2
    u = wandering_band(rng, n_blocks, per_block, 2.0, 6.0, present)
    m, p, h = bin_sums(u, rng, noise=0.01)
    result = banding(m, p, h, RATE, group_strain=GROUP_STRAIN, block_strains=(0.5,))
    assert result.banded_fraction == pytest.approx(0.5, abs=0.05)
    assert not result.steady and "drifts" in result.steady_detail
