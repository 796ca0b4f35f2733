"""Shear banding measured over time: the seed's Delta v^2 (ESI eq. 1) of short blocks, corrected for noise.

A run stores its velocity profile as bin sums (dem.profile): in every sample, the mass m_tj and x momentum
p_tj of each bin j of y/H, summed here over groups of consecutive samples (what `bins.npz` of a run folder
holds).  Over a block b of groups (a strain of `block_strain`) the profile is the ratio estimator
v_bj = sum p / sum m, and u_bj = v_bj - gdot y_j (mean over j removed: a Lees-Edwards cell has no fixed
reference velocity) is its departure from the affine profile.  D_b = Delta v^2 of block b, computed by
:func:`rheology.homogeneity.delta_v2`, the function the continuum solver uses too.

Noise.  Delta v^2 is a quadratic form Q of u, so noise in u adds Q of its variance to every D_b
(:func:`rheology.homogeneity.delta_v2_noise`).  What counts as noise here is what does not persist from one
block to the next: in slow flows the profile of a short block departs from the affine one by Delta v ~ 0.1
even without cohesion, and these departures renew within a strain of order 0.5 (they are the correlated
velocity fluctuations of dense flow, not a band).  The per-bin variance of that part is estimated from
the differences of neighbouring blocks, var_j = <(u_bj - u_b+1,j)^2>/2, which a band persisting over
several blocks does not enter; its Q is the block noise nu.  Each block's corrected value is D_b - nu
(signed: averaging signed values keeps the estimate unbiased).  The scatter of the sub-samples within one
block would be far too small a noise estimate (those samples are correlated over the whole block).

The time-averaged profile of the whole window has its own noise floor: the scatter *between* blocks,
c sum_j var_b(u_bj)/n_blocks (the batch-means error of the window's mean profile), subtracted from the
seed's Delta v^2 of the window.  A band that wanders is averaged away in that value: the blocks keep it.

Classification (threshold D* = HOMOGENEOUS_DELTA_V^2 = 0.0225, the seed's Delta v <= 0.15 applied to the
noise-corrected block values):

- with f the fraction of blocks whose corrected D_b exceeds D*: *homogeneous* if f <= HOMOGENEOUS_FRACTION,
  *banded* if f >= BANDED_FRACTION, else *intermittent*;
- *unresolved*: noise comparable to the threshold, at every block length tried (BLOCK_STRAINS, with at
  least MIN_BLOCKS blocks): the class changes when the blocks within two single-block noise deviations
  of the threshold are counted either way, or when nu is moved by two of its standard errors; or the
  window is too short for MIN_BLOCKS blocks.

The C = 0 runs at the same N and I are the baseline of what homogeneous flow looks like: their class and
banded fraction are reported beside the cohesive runs' (:func:`baseline_check`).

Band position.  For each block the band centre is where the local shear rate, the smoothed derivative of
the block's velocity profile (periodic in y), is largest; the track of these positions (in y/H) shows a
band that wanders.  The width of the band is the full width at half maximum of the local shear rate of the
banded blocks' profiles (crossings interpolated between bins), each rolled so that its band centre sits at
y/H = 1/2, then averaged (above half way between its minimum and maximum, as continuum.profile measures the
continuum's bands).

A banded flow as a steady state.  A band wanders, but what it is does not: the banded fraction, the band
width and the blocks' Delta v are stationary where the flow is, and are measured with errors:

- banded fraction f: its error is the Wilson score half-width (Wilson, J. Am. Stat. Assoc. 22, 209 (1927),
  at one sigma) with n_eff = n/g blocks, g the statistical inefficiency of the banded indicator
  (dem.stationarity): finite at f = 0 or 1, where the binomial sqrt(f(1-f)/n) would claim certainty;
- band width: the jackknife error over JACKKNIFE_GROUPS consecutive groups of banded blocks (a group's
  blocks are correlated; the groups nearly independent), sigma^2 = (G-1)/G sum_g (w_(g) - w_(.))^2;
- wandering: the rms displacement of the band centre between consecutive banded blocks (periodic in y,
  the smaller of the two ways round), in d per unit strain of a block;
- Delta v of the blocks: (mean of the noise-corrected D_b)^(1/2) (the signed mean is unbiased, clipped at
  0 only then), its error by the delta method from the block error of D_b;
- steadiness: the drift of the banded indicator over the window (dem.stationarity.linear_drift), steady
  when within 3 sigma or below FRACTION_TOLERANCE, which is smaller than any class's span of f.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from rheology.domain import check_positive
from rheology.homogeneity import HOMOGENEOUS_DELTA_V, delta_v2, delta_v2_noise

from .stationarity import linear_drift, statistical_inefficiency

BLOCK_STRAINS = (0.5, 0.25, 1.0)  # block lengths tried in this order (strain units)
MIN_BLOCKS = 8  # blocks needed for a banded fraction and a noise estimate
HOMOGENEOUS_FRACTION = 0.25  # at most this fraction of banded blocks: homogeneous
BANDED_FRACTION = 0.75  # at least this fraction: banded (in between: intermittent)
CLASSES = ("homogeneous", "banded", "intermittent", "unresolved")
THRESHOLD = HOMOGENEOUS_DELTA_V**2
JACKKNIFE_GROUPS = 8  # consecutive groups of banded blocks for the band width's error
FRACTION_TOLERANCE = 0.2  # a drift of the banded fraction below this is negligible (classes span >= 0.25)
Z_FRACTION = 3.0  # standard errors a banded-fraction drift may reach


def group_sums(values: np.ndarray, group: int) -> np.ndarray:
    """Sums over consecutive groups of `group` rows of a (n_samples, ...) array; the incomplete tail is
    dropped.

    Parameters
    ----------
    values : array_like, shape (n_samples, ...)
        The rows summed.
    group : int
        Rows per group, > 0.

    Returns
    -------
    numpy.ndarray, shape (n_samples // group, ...)
        The sum of each complete group.

    Raises
    ------
    ValueError
        `group` not positive.
    """
    values = np.asarray(values, dtype=float)
    check_positive("group", group)
    n = values.shape[0] // int(group)
    return values[: n * int(group)].reshape((n, int(group)) + values.shape[1:]).sum(axis=1)


@dataclass(frozen=True)
class BlockProfiles:
    """Velocity profiles of consecutive blocks: departures u from the affine profile, one row per block.

    Attributes
    ----------
    strain : numpy.ndarray, shape (n_blocks,)
        Strain at the middle of each block, from the window's start.
    height : numpy.ndarray, shape (n_blocks,)
        Mean cell height H of each block (d).
    u : numpy.ndarray, shape (n_blocks, n_bins)
        v_x - gdot y of each bin, the mean over the bins removed.
    delta_v2 : numpy.ndarray, shape (n_blocks,)
        Delta v^2 of each block, not corrected for noise.
    """

    strain: np.ndarray  # (n_blocks,) strain at the middle of each block, from the window's start
    height: np.ndarray  # (n_blocks,) mean cell height of each block
    u: np.ndarray  # (n_blocks, n_bins) v_x - gdot y, mean over the bins removed
    delta_v2: np.ndarray  # (n_blocks,) Delta v^2 of each block (raw)


def block_profiles(mass: np.ndarray, momentum: np.ndarray, height: np.ndarray, shear_rate: float, per_block: int,
                   group_strain: float) -> "BlockProfiles":
    """Profiles of blocks of `per_block` groups from grouped bin sums.

    The profile of block b is v_bj = sum p / sum m over its groups, and u_bj = v_bj - gdot y_j with the mean
    over j removed (module docstring).

    Parameters
    ----------
    mass, momentum : array_like, shape (n_groups, n_bins)
        Bin sums of mass and x momentum of each group of samples.
    height : array_like, shape (n_groups,)
        Mean cell height H of each group.
    shear_rate : float
        Imposed shear rate gdot, > 0.
    per_block : int
        Groups per block; the incomplete tail is dropped.
    group_strain : float
        Strain spanned by one group.

    Returns
    -------
    BlockProfiles
        One row per complete block.

    Raises
    ------
    ValueError
        `shear_rate` not positive, or a block has a bin that no grain entered.
    """
    check_positive("shear_rate", shear_rate)
    mass, momentum, height = (np.asarray(a, dtype=float) for a in (mass, momentum, height))
    n_blocks = mass.shape[0] // per_block
    n_bins = mass.shape[1]
    s = (np.arange(n_bins) + 0.5) / n_bins
    m = group_sums(mass[: n_blocks * per_block], per_block)
    p = group_sums(momentum[: n_blocks * per_block], per_block)
    if n_blocks and (m <= 0).any():
        raise ValueError("a block has an empty bin: too many bins for the grains; use fewer bins")
    H = height[: n_blocks * per_block].reshape(n_blocks, per_block).mean(axis=1) if n_blocks else np.zeros(0)
    u = p / m - shear_rate * s * H[:, None] if n_blocks else np.zeros((0, n_bins))
    u = u - u.mean(axis=1, keepdims=True)
    d2 = np.array([delta_v2(s * Hb, ub + shear_rate * s * Hb, shear_rate, Hb) for ub, Hb in zip(u, H)])
    strain = (np.arange(n_blocks) + 0.5) * per_block * group_strain
    return BlockProfiles(strain, H, u, d2)


def _has_empty_bin(mass: np.ndarray, per_block: int) -> bool:
    """Whether some block of `per_block` groups has a bin that no grain entered."""
    n_blocks = mass.shape[0] // per_block
    return bool(n_blocks) and bool((group_sums(mass[: n_blocks * per_block], per_block) <= 0).any())


def band_centre(u: np.ndarray, shear_rate: float, height: float, smooth: int = 2) -> float:
    """y/H of the largest local shear rate of one profile u (periodic central differences, smoothed by a
    periodic running mean over 2 `smooth` + 1 bins).

    Parameters
    ----------
    u : numpy.ndarray, shape (n_bins,)
        Departure of one block's profile from the affine one (:attr:`BlockProfiles.u`).
    shear_rate : float
        Imposed shear rate gdot.
    height : float
        Cell height H of the block (d).
    smooth : int
        Half-width of the running mean, in bins (0: no smoothing).

    Returns
    -------
    float
        The band centre in y/H, at a bin centre, in (0, 1).
    """
    n = u.size
    rate = shear_rate + (np.roll(u, -1) - np.roll(u, 1)) / (2 * height / n)
    kernel = np.ones(2 * smooth + 1) / (2 * smooth + 1)
    padded = np.concatenate([rate[-smooth:], rate, rate[:smooth]]) if smooth else rate
    smoothed = np.convolve(padded, kernel, mode="valid")
    return (int(np.argmax(smoothed)) + 0.5) / n


def band_width(profiles: BlockProfiles, banded: np.ndarray, shear_rate: float) -> float:
    """Full width at half maximum (in d) of the local shear rate of the banded blocks, each rolled so that
    its band centre sits in the middle, then averaged; NaN without banded blocks.

    Parameters
    ----------
    profiles : BlockProfiles
        The blocks' profiles.
    banded : array_like of bool, shape (n_blocks,)
        Which blocks are banded.
    shear_rate : float
        Imposed shear rate gdot.

    Returns
    -------
    float
        The band width (d), half-maximum crossings interpolated between bin centres; NaN without banded
        blocks.
    """
    rows = np.flatnonzero(banded)
    if rows.size == 0:
        return math.nan
    return _width_of(profiles, rows, shear_rate)


def _width_of(profiles, rows, shear_rate):
    n = profiles.u.shape[1]
    rates = []
    for b in rows:
        u, H = profiles.u[b], profiles.height[b]
        shift = n // 2 - int(band_centre(u, shear_rate, H) * n)
        rates.append(np.roll(shear_rate + (np.roll(u, -1) - np.roll(u, 1)) / (2 * H / n), shift))
    rate = np.mean(rates, axis=0)
    half = 0.5 * (rate.min() + rate.max())  # the continuum's definition (continuum.profile)
    above = rate > half
    centre = n // 2
    left, right = centre, centre
    while left > 0 and above[left - 1]:
        left -= 1
    while right < n - 1 and above[right + 1]:
        right += 1
    # the half-maximum crossings, linearly interpolated between bin centres (a width in whole bins would
    # be a step function of the profile, and its jackknife error would miss the bin's width)
    x_left = left - 0.5 if left == 0 else left - 1 + (half - rate[left - 1]) / (rate[left] - rate[left - 1])
    x_right = right + 0.5 if right == n - 1 else right + (rate[right] - half) / (rate[right] - rate[right + 1])
    return float((x_right - x_left) * np.mean(profiles.height[rows]) / n)


def band_width_error(profiles: BlockProfiles, banded: np.ndarray, shear_rate: float,
                     groups: int = JACKKNIFE_GROUPS) -> float:
    """Jackknife standard error of :func:`band_width` over `groups` consecutive groups of the banded
    blocks (module docstring); NaN with fewer than 2 groups.

    Parameters
    ----------
    profiles : BlockProfiles
        The blocks' profiles.
    banded : array_like of bool, shape (n_blocks,)
        Which blocks are banded.
    shear_rate : float
        Imposed shear rate gdot.
    groups : int
        Consecutive groups of banded blocks, each left out in turn (at most one per banded block).

    Returns
    -------
    float
        sigma = ((G-1)/G sum_g (w_(g) - w_(.))^2)^(1/2) (d); NaN with fewer than 2 banded blocks or groups.
    """
    rows = np.flatnonzero(banded)
    if rows.size < 2:
        return math.nan
    parts = [part for part in np.array_split(rows, min(int(groups), rows.size)) if part.size]
    if len(parts) < 2:
        return math.nan
    widths = np.array([_width_of(profiles, np.setdiff1d(rows, part), shear_rate) for part in parts])
    G = len(parts)
    return float(math.sqrt((G - 1) / G * np.sum((widths - widths.mean()) ** 2)))


def band_wander(centres: np.ndarray, banded: np.ndarray, height: np.ndarray, block_strain: float) -> float:
    """rms displacement (in d) of the band centre between consecutive banded blocks, per unit strain of a
    block: centres in y/H, the periodic minimum image of each step times the blocks' mean H; NaN with
    fewer than 2 such pairs.

    Parameters
    ----------
    centres : array_like, shape (n_blocks,)
        Band centre of each block, in y/H (:func:`band_centre`).
    banded : array_like of bool, shape (n_blocks,)
        Which blocks are banded.
    height : array_like, shape (n_blocks,)
        Mean cell height H of each block (d).
    block_strain : float
        Strain of one block, > 0.

    Returns
    -------
    float
        The rms displacement, in d per unit strain; NaN with fewer than 2 pairs of consecutive banded blocks.

    Raises
    ------
    ValueError
        `block_strain` not positive.
    """
    check_positive("block_strain", block_strain)
    centres, banded = np.asarray(centres, float), np.asarray(banded, bool)
    pairs = banded[1:] & banded[:-1]
    if pairs.sum() < 2:
        return math.nan
    step = np.diff(centres)[pairs]
    step = step - np.round(step)  # the shorter way round the periodic cell
    H = 0.5 * (np.asarray(height, float)[1:] + np.asarray(height, float)[:-1])[pairs]
    return float(math.sqrt(np.mean((step * H) ** 2)) / block_strain)


def banded_fraction_error(banded: np.ndarray) -> float:
    """Wilson's score half-width (one sigma) of the banded fraction with n/g effective blocks (module
    docstring); NaN without blocks.

    Parameters
    ----------
    banded : array_like of bool, shape (n_blocks,)
        Which blocks are banded, in the order of the window.

    Returns
    -------
    float
        (f(1-f)/n_eff + 1/(4 n_eff^2))^(1/2) / (1 + 1/n_eff), n_eff = n/g; NaN without blocks.
    """
    banded = np.asarray(banded, float)
    n = banded.size
    if n == 0:
        return math.nan
    f = float(banded.mean())
    g = statistical_inefficiency(banded) if 0.0 < f < 1.0 and n >= 2 else 1.0
    n_eff = n / g
    return float(math.sqrt(f * (1 - f) / n_eff + 1 / (4 * n_eff**2)) / (1 + 1 / n_eff))


def block_delta_v(corrected: np.ndarray) -> tuple[float, float]:
    """(Delta v of the blocks, its error): (mean corrected D_b)^(1/2), clipped at 0, and the delta-method
    error from the block error of the mean of D_b (statistical inefficiency of the block series).

    Parameters
    ----------
    corrected : array_like, shape (n_blocks,)
        The noise-corrected block values D_b - nu (signed).

    Returns
    -------
    delta_v : float
        (mean D_b - nu)^(1/2), 0 where that mean is not positive; NaN with fewer than 2 blocks.
    error : float
        Its delta-method error (the square root of the mean's error where the value is 0); NaN with fewer
        than 2 blocks.
    """
    corrected = np.asarray(corrected, float)
    if corrected.size < 2:
        return math.nan, math.nan
    mean = float(corrected.mean())
    error = math.sqrt(statistical_inefficiency(corrected) * np.var(corrected, ddof=1) / corrected.size)
    if mean <= 0:
        return 0.0, math.sqrt(error)  # the value is 0 within its error; sqrt(error) bounds Delta v
    return math.sqrt(mean), error / (2 * math.sqrt(mean))


def fraction_drift(banded: np.ndarray) -> tuple[bool, str]:
    """(steady, detail): the drift of the banded indicator over the window within Z_FRACTION standard
    errors (dem.stationarity.linear_drift) or below FRACTION_TOLERANCE.

    Parameters
    ----------
    banded : array_like of bool, shape (n_blocks,)
        Which blocks are banded, in the order of the window.

    Returns
    -------
    steady : bool
        The banded fraction is stationary; False with fewer than 8 blocks, True when every block is alike.
    detail : str
        One line: the drift, its error and the tolerance, or why none was measured.
    """
    banded = np.asarray(banded, float)
    if banded.size < 8:
        return False, f"{banded.size} blocks, too few for a drift of the banded fraction"
    if np.all(banded == banded[0]):
        return True, f"every block {'banded' if banded[0] else 'homogeneous'}"
    d = linear_drift(banded)
    sigma = abs(d.drift) / d.error if d.error > 0 else math.inf
    steady = abs(d.drift) <= FRACTION_TOLERANCE or (sigma <= Z_FRACTION and d.converged)
    return steady, (f"banded fraction drifts by {d.drift:+.2f} +- {d.error:.2f} over the window ({sigma:.1f} sigma, "
                    f"tolerance {FRACTION_TOLERANCE:g})")


@dataclass(frozen=True)
class Banding:
    """Banding of a run over its steady window (see the module docstring).

    Attributes
    ----------
    classification : str
        One of :data:`CLASSES`.
    reason : str
        One line: why this class.
    block_strain : float
        Strain of each block (NaN when no block length resolved).
    n_blocks : int
        Number of blocks of that length.
    block_noise : float
        nu: Q of the non-persistent part of a block's profile.
    banded_fraction : float
        Share of blocks with corrected Delta v^2 > :data:`THRESHOLD` (NaN if unresolved).
    block_delta_v_median : float
        Square root of the median corrected block Delta v^2 (clipped at 0).
    window_delta_v2 : float
        The seed's Delta v^2 of the window's mean profile (raw).
    window_noise : float
        Its noise floor from the scatter between blocks.
    window_delta_v2_corrected : float
        window_delta_v2 - window_noise (signed).
    band_width : float
        FWHM of the banded blocks' local shear rate (d); NaN without banded blocks.
    track : pandas.DataFrame
        Per block: strain, delta_v2, and when resolved delta_v2_corrected, banded, centre (y/H).
    banded_fraction_err : float
        Wilson half-width of the banded fraction with n/g effective blocks.
    band_width_err : float
        Jackknife error of the band width over consecutive groups of banded blocks (d).
    band_wander : float
        rms band-centre displacement between consecutive banded blocks, d per unit strain.
    delta_v_block : float
        (mean corrected block Delta v^2)^(1/2).
    delta_v_block_err : float
        Its delta-method error.
    steady : bool
        The banded fraction is stationary (:func:`fraction_drift`); False when unresolved.
    steady_detail : str
        One line from :func:`fraction_drift`.
    """

    classification: str  # one of CLASSES
    reason: str  # one line: why this class
    block_strain: float  # strain of each block (NaN when no block length resolved)
    n_blocks: int
    block_noise: float  # nu: Q of the non-persistent part of a block's profile
    banded_fraction: float  # share of blocks with corrected Delta v^2 > THRESHOLD (NaN if unresolved)
    block_delta_v_median: float  # sqrt of the median corrected block Delta v^2 (clipped at 0)
    window_delta_v2: float  # the seed's Delta v^2 of the window's mean profile (raw)
    window_noise: float  # its noise floor from the scatter between blocks
    window_delta_v2_corrected: float  # window_delta_v2 - window_noise (signed)
    band_width: float  # FWHM of the banded blocks' local shear rate (d); NaN without banded blocks
    track: pd.DataFrame = field(repr=False)  # per block: strain, delta_v2, delta_v2_corrected, banded, centre
    banded_fraction_err: float = math.nan  # Wilson half-width with n/g effective blocks
    band_width_err: float = math.nan  # jackknife over consecutive groups of banded blocks
    band_wander: float = math.nan  # rms band-centre displacement between banded blocks, d per unit strain
    delta_v_block: float = math.nan  # (mean corrected block Delta v^2)^(1/2)
    delta_v_block_err: float = math.nan
    steady: bool = False  # the banded fraction is stationary (fraction_drift); False when unresolved
    steady_detail: str = ""

    @property
    def homogeneous(self) -> bool:
        return self.classification == "homogeneous"

    @property
    def window_delta_v_corrected(self) -> float:
        return math.sqrt(max(0.0, self.window_delta_v2_corrected))

    def summary(self) -> dict:
        """The scalar fields (what result.json and the table row carry).

        Returns
        -------
        dict
            Field name -> value, every field but `track`.
        """
        return {k: v for k, v in self.__dict__.items() if k != "track"}


def _block_noise(profiles, shear_rate, height):
    """(nu, its standard error, the noise of one block's value) from the differences of neighbouring blocks.

    Each difference d = (u_b+1 - u_b)/2^(1/2) holds twice the non-persistent part of one block; its Q is one
    estimate of nu.  Differences across the start or end of a band episode are outliers of these estimates
    (a change of the flow, not noise) and are left out: those above the median by more than 4 scaled median
    absolute deviations.  nu is Q of the mean squared kept difference; the scatter of the kept estimates is
    the noise of one block's value, and that over (n_kept/2)^(1/2) the error of nu (neighbouring differences
    share a block)."""
    difference = np.diff(profiles.u, axis=0) / math.sqrt(2.0)
    single = np.array([delta_v2_noise(d**2, shear_rate, height) for d in difference])
    median = float(np.median(single))
    mad = 1.4826 * float(np.median(np.abs(single - median)))
    kept = single <= median + 4.0 * mad
    nu = float(delta_v2_noise(np.mean(difference[kept] ** 2, axis=0), shear_rate, height))
    spread = float(np.std(single[kept], ddof=1)) if kept.sum() > 1 else math.inf
    return nu, spread * math.sqrt(2.0 / kept.sum()), spread


def _label(fraction):
    if fraction <= HOMOGENEOUS_FRACTION:
        return "homogeneous"
    return "banded" if fraction >= BANDED_FRACTION else "intermittent"


def _window_floor(profiles, shear_rate, height):
    if profiles.u.shape[0] < 2:
        return math.inf
    variance = profiles.u.var(axis=0, ddof=1) / profiles.u.shape[0]
    return float(delta_v2_noise(variance, shear_rate, height))


def banding(mass: np.ndarray, momentum: np.ndarray, height: np.ndarray, shear_rate: float, *, group_strain: float,
            block_strains=BLOCK_STRAINS, min_blocks: int = MIN_BLOCKS) -> Banding:
    """Classify the flow of a window from its grouped bin sums (see the module docstring).

    Parameters
    ----------
    mass, momentum : arrays (n_groups, n_bins)
        Bin sums of mass and x momentum, each row a group of consecutive samples spanning `group_strain`.
    height : array (n_groups,)
        Mean cell height of each group.
    shear_rate : float
        Imposed shear rate gdot.
    group_strain : float
        Strain spanned by one group, > 0.
    block_strains : sequence of float
        Block lengths (strain) tried in this order; the first that resolves the class is used.
    min_blocks : int
        Blocks needed at a block length for a banded fraction and a noise estimate.

    Returns
    -------
    Banding
        The class, its reason, the noise-corrected block values and the band's measures; ``unresolved``
        when no block length resolves the class.

    Raises
    ------
    ValueError
        `group_strain` not positive, arrays of inconsistent shapes, or a bin that no grain entered over the
        window.
    """
    check_positive("group_strain", group_strain)
    mass, momentum, height = (np.asarray(a, dtype=float) for a in (mass, momentum, height))
    if mass.ndim != 2 or mass.shape != momentum.shape or height.shape != mass.shape[:1]:
        raise ValueError(f"mass {mass.shape}, momentum {momentum.shape} and height {height.shape} must be "
                         f"(n_groups, n_bins), (n_groups, n_bins), (n_groups,)")
    if (mass.sum(axis=0) <= 0).any():
        raise ValueError("a bin received no grain over the window; use fewer bins")
    n_bins = mass.shape[1]
    H = float(height.mean())
    s = (np.arange(n_bins) + 0.5) / n_bins
    v = momentum.sum(axis=0) / mass.sum(axis=0)
    window_d2 = float(delta_v2(s * H, v, shear_rate, H))
    tried = []
    chosen = None
    usable = None  # the first block length whose blocks have grains in every bin
    for strain in block_strains:
        per_block = max(1, int(round(strain / group_strain)))
        if _has_empty_bin(mass, per_block):
            tried.append(f"blocks of strain {strain:g} leave a bin without grains (a flow too dilute or clustered "
                         f"for {n_bins} bins over so short a block)")
            continue
        profiles = block_profiles(mass, momentum, height, shear_rate, per_block, group_strain)
        if usable is None:
            usable = profiles
        n_blocks = profiles.u.shape[0]
        if n_blocks < min_blocks:
            tried.append(f"{n_blocks} blocks of strain {strain:g} (fewer than {min_blocks})")
            continue
        nu, nu_error, spread = _block_noise(profiles, shear_rate, H)
        labels = set()
        for shift in (-2.0 * nu_error, 0.0, 2.0 * nu_error):
            corrected = profiles.delta_v2 - (nu + shift)
            surely = corrected > THRESHOLD + 2.0 * spread
            maybe = corrected > THRESHOLD - 2.0 * spread
            labels |= {_label(np.mean(surely)), _label(np.mean(maybe))}
        if len(labels) > 1:
            tried.append(f"with blocks of strain {strain:g} the noise (nu = {nu:.3g} +- {nu_error:.2g}, one block "
                         f"+- {spread:.2g}) decides between {' and '.join(sorted(labels))}")
            continue
        chosen = (strain, profiles, nu)
        break
    if chosen is None:
        if usable is None:  # no block length resolves the bins: the window's value alone, its floor unknown
            track = pd.DataFrame({"strain": np.zeros(0), "delta_v2": np.zeros(0)})
            return Banding("unresolved", "unresolved: " + "; ".join(tried), math.nan, 0, math.nan, math.nan,
                           math.nan, window_d2, math.nan, math.nan, math.nan, track)
        profiles = usable
        floor = _window_floor(profiles, shear_rate, H)
        track = pd.DataFrame({"strain": profiles.strain, "delta_v2": profiles.delta_v2})
        return Banding("unresolved", "unresolved: " + "; ".join(tried), math.nan, int(profiles.u.shape[0]),
                       math.nan, math.nan, math.nan, window_d2, floor, window_d2 - floor, math.nan, track)
    strain, profiles, nu = chosen
    corrected = profiles.delta_v2 - nu
    banded = corrected > THRESHOLD
    fraction = float(banded.mean())
    centres = np.array([band_centre(u, shear_rate, Hb) for u, Hb in zip(profiles.u, profiles.height)])
    label = _label(fraction)
    reason = (f"{label}: {int(banded.sum())} of {banded.size} blocks of strain {strain:g} have a noise-corrected "
              f"Delta v above {HOMOGENEOUS_DELTA_V} (block noise {nu:.3g})")
    floor = _window_floor(profiles, shear_rate, H)
    track = pd.DataFrame({"strain": profiles.strain, "delta_v2": profiles.delta_v2, "delta_v2_corrected": corrected,
                          "banded": banded, "centre": centres})
    dv, dv_err = block_delta_v(corrected)
    stationary, detail = fraction_drift(banded)
    return Banding(label, reason, float(strain), int(banded.size), nu, fraction,
                   math.sqrt(max(0.0, float(np.median(corrected)))), window_d2, floor, window_d2 - floor,
                   band_width(profiles, banded, shear_rate), track, banded_fraction_error(banded),
                   band_width_error(profiles, banded, shear_rate), band_wander(centres, banded, profiles.height,
                                                                              float(strain)),
                   dv, dv_err, stationary, detail)


def baseline_check(table: pd.DataFrame) -> pd.DataFrame:
    """For each cohesive row, the class and banded fraction of the C = 0 run at the same N, K and imposed
    I (columns baseline_class, baseline_banded_fraction; empty where the table has no such run).

    Parameters
    ----------
    table : pandas.DataFrame
        Rows with N, K (or K_imposed), I_imposed, C (or C_imposed), banding_class and banded_fraction.

    Returns
    -------
    pandas.DataFrame
        A copy of `table` with the columns baseline_class ('' where no C = 0 run matches, or where the table
        lacks banding_class or a key column) and baseline_banded_fraction (NaN there).
    """
    keys = [k for k in ("N", "K_imposed" if "K_imposed" in table else "K", "I_imposed") if k in table]
    out = table.copy()
    out["baseline_class"] = ""
    out["baseline_banded_fraction"] = math.nan
    if "banding_class" not in table or len(keys) < 3:
        return out
    dry = table[table["C_imposed" if "C_imposed" in table else "C"] == 0].set_index(keys)
    for i, row in out.iterrows():
        key = tuple(row[k] for k in keys)
        if key in dry.index:
            base = dry.loc[[key]].iloc[0]
            out.at[i, "baseline_class"] = base["banding_class"]
            out.at[i, "baseline_banded_fraction"] = base.get("banded_fraction", math.nan)
    return out
