"""Stationarity of a sheared run's time series: where the steady state starts, and means with honest error bars.

Statistical inefficiency (Chodera, J. Chem. Theory Comput. 12, 1799 (2016), eq. 4):

    g = 1 + 2 sum_{t=1}^{n-1} (1 - t/n) C(t)/C(0),

the sum stopped at the first lag where the normalised autocovariance C(t)/C(0) is no longer positive.
n/g is the number of effectively independent samples, and the standard error of the mean is
sqrt(g var(x)/n).

Block averaging (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)) with the automatic choice of the
blocking level of Jonsson (Phys. Rev. E 98, 043304 (2018)): the series is halved repeatedly by averaging
neighbouring pairs; at level k it has n_k samples with variance s_k^2 and lag-one autocovariance gamma_k.
The first level k for which

    M_k = sum_{j >= k} n_j (gamma_j / s_j^2)^2  <  chi^2_{0.99}(number of levels j >= k)

is uncorrelated enough, and its standard error of the mean is sqrt(s_k^2/(n_k - 1)).  The error reported
is the larger of that and the statistical-inefficiency error sqrt(g s^2/n): checked against pymbar
(statistical inefficiency) and pyblock (the blocking plateau of Lee et al.) on AR(1) series and on DEM and
LAMMPS shear-stress series (tests/test_stationarity_references.py), Jonsson's first passing level alone is
a block of about g samples, too short for the correlation to have died out, and its error is 12-25 % below
the spread of the mean over independent realisations and below both references; sqrt(g s^2/n) (our g
agrees with pymbar's within 1 %) matches that spread within 5 %.  When no level
passes, or the series holds fewer than MIN_EFFECTIVE_SAMPLES effectively independent samples
(n/g < 20, where Jonsson's test has too little power to be trusted), the series is too short for its
correlation time and the error is marked `converged=False`.

Steady-state criterion (`steady_window`), applied to each monitored series (dem.result monitors mu, as the
linearised ratio series of :func:`ratio_series`, phi and the height H), **each quantity on its own**: a row
says which of its quantities are steady, so that mu can serve the friction laws while phi still creeps.

1. **Start.**  For candidate starts t0 on a grid over the first `max_start_fraction` of the series, the
   number of effectively independent samples after t0, N_eff(t0) = (n - t0)/g(x[t0:]), is computed; the
   start of the series is the t0 that maximises it (Chodera 2016).  A transient inflates g (it looks like
   a long correlation), so starting after it gains more than the samples it discards.  The start of the
   steady window is the latest of the starts of the series `start_from` (default: all monitored; a run's
   analysis starts from mu's alone: a slow, long-correlated series such as H puts its own t0 late in any
   run, and would cut mu's window short; phi and H are then tested over mu's window).  This finds where a
   transient ends; it is not a test of stationarity, which the tests below are.
2. **Tests.**  ``length`` (common to all quantities): at least `min_samples` samples and, given the
   strain, a span of `min_strain`.  Then, per monitored series x (each recorded with its numbers):

   - ``halves:x``: the half-means agree, abs(m1 - m2) <= z (e1^2 + e2^2)^(1/2);
   - ``trend:x``: the drift of a straight line through block means (:func:`linear_drift`, an
     autocorrelation-aware trend test) is within z standard errors of zero, over at least
     MIN_TREND_BLOCKS independent blocks;
   - ``converged:x``: the block errors of both halves converged (Jonsson's test passed and n/g >=
     MIN_EFFECTIVE_SAMPLES): an unconverged error is a lower bound, and the two tests above would then
     pass too easily.

   **Tolerance.**  A drift (halves or trend) smaller than the series' tolerance (`tolerances`, a fraction
   of the mean) is negligible and passes however many sigma it is, and a series whose drifts are both
   negligible needs no converged errors.  With `tolerance_strain` L the tolerance is a rate, tol per L of
   strain: negligible_at = tol abs(mean) span/L (a quasi-steady state, one that changes by less than tol
   over L of strain).

   **Barostat.**  Under the viscous barostat dH/dt = (P - P0)/eta_b exactly, so <P> - P0 = eta_b
   (H_stop - H_start)/T: a window whose mean pressure misses P0 is one in which H still moves.  The
   pressure identity is therefore not a test of its own (it would restate the H test without its
   tolerance); given the pressure series, <P> - P0 is written into the H test's detail.

   A quantity is steady when ``length`` and its own three tests pass (:attr:`SteadyWindow.quantities`);
   the window is steady when every monitored quantity is.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import chi2

from rheology.domain import check_in_interval, check_nonnegative, check_positive

STEADY_SERIES = ("mu", "H")  # steady_window's default series; a run's analysis monitors dem.result.MONITORED
MIN_EFFECTIVE_SAMPLES = 20


def _series(name, x, minimum=4):
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"{name} must be a 1-D series, got shape {x.shape}")
    if x.size < minimum:
        raise ValueError(f"{name} has {x.size} samples; at least {minimum} are needed")
    if not np.isfinite(x).all():
        raise ValueError(f"{name} holds non-finite values (first at index {int(np.argmin(np.isfinite(x)))})")
    return x


def autocorrelation(x) -> np.ndarray:
    """Normalised autocovariance C(t)/C(0), t = 0 .. n-1 (biased estimator, by FFT).  A constant series
    has no fluctuations: its C(t)/C(0) is returned as 1 at t = 0 and 0 elsewhere.

    Parameters
    ----------
    x : array_like, shape (n,)
        The series, n >= 2, finite.

    Returns
    -------
    numpy.ndarray, shape (n,)
        C(t)/C(0) for t = 0 .. n-1.

    Raises
    ------
    ValueError
        `x` not 1-D, shorter than 2 samples, or holding a non-finite value.
    """
    x = _series("x", x, minimum=2)
    n = x.size
    dx = x - x.mean()
    spectrum = np.fft.rfft(dx, 2 * n)
    acov = np.fft.irfft(spectrum * np.conj(spectrum))[:n] / n
    if acov[0] <= 0.0:
        out = np.zeros(n)
        out[0] = 1.0
        return out
    return acov / acov[0]


def statistical_inefficiency(x) -> float:
    """g = 1 + 2 sum_t (1 - t/n) C(t)/C(0), summed while C(t) > 0 (Chodera 2016, eq. 4); g >= 1.

    Parameters
    ----------
    x : array_like, shape (n,)
        The series, n >= 2, finite.

    Returns
    -------
    float
        The statistical inefficiency g, clipped below at 1.

    Raises
    ------
    ValueError
        `x` not 1-D, shorter than 2 samples, or holding a non-finite value.
    """
    x = _series("x", x, minimum=2)
    n = x.size
    rho = autocorrelation(x)[1:]
    nonpositive = np.flatnonzero(rho <= 0.0)
    stop = nonpositive[0] if nonpositive.size else rho.size
    t = np.arange(1, stop + 1)
    g = 1.0 + 2.0 * np.sum((1.0 - t / n) * rho[:stop])
    return max(1.0, float(g))


@dataclass(frozen=True)
class BlockMean:
    """Mean of a correlated series and its standard error from block averaging.

    Attributes
    ----------
    mean : float
        Sample mean.
    error : float
        Standard error of the mean.
    block_length : int
        Samples per block at the chosen blocking level.
    n_blocks : int
        Blocks at that level.
    converged : bool
        False: the series is too short for its correlation time, and the error is then a lower bound.
    """

    mean: float  # sample mean
    error: float  # standard error of the mean
    block_length: int  # samples per block at the chosen blocking level
    n_blocks: int  # blocks at that level
    converged: bool  # False: series too short for its correlation time; the error is then a lower bound


def ratio_mean(numerator, denominator) -> "BlockMean":
    """<a>/<b> of two correlated series and its block-averaging error, by the delta method:
    the error of <a>/<b> is that of the mean of (a - r b)/<b>, r = <a>/<b>.

    The friction of a run is mu = <tau>/<P>: a mean of the ratios tau/P would be biased, and undefined
    wherever a sample's P reaches 0 (cohesive flows under tension).

    Parameters
    ----------
    numerator, denominator : array_like, shape (n,)
        The series a and b, of equal length n >= 4, finite.

    Returns
    -------
    BlockMean
        mean = <a>/<b>; error, blocking level and convergence those of :func:`block_mean` of (a - r b)/<b>.

    Raises
    ------
    ValueError
        A series not 1-D, shorter than 4 samples or non-finite; series of different lengths; or <b> = 0.
    """
    r, deviation = _linearised_ratio(numerator, denominator)
    linear = block_mean(deviation)
    return BlockMean(r, linear.error, linear.block_length, linear.n_blocks, linear.converged)


def _linearised_ratio(numerator, denominator) -> tuple[float, np.ndarray]:
    """r = <a>/<b> and the series (a - r b)/<b> of the delta method, for :func:`ratio_mean` and
    :func:`ratio_series`; the inputs checked as they document."""
    a = _series("numerator", numerator, minimum=4)
    b = _series("denominator", denominator, minimum=4)
    if a.shape != b.shape:
        raise ValueError(f"numerator and denominator have different lengths ({a.size}, {b.size})")
    b_mean = float(b.mean())
    if b_mean == 0:
        raise ValueError("the denominator averages to 0: the ratio of means is undefined")
    r = float(a.mean()) / b_mean
    return r, (a - r * b) / b_mean


def block_mean(x) -> "BlockMean":
    """Mean and its block-averaging standard error (Flyvbjerg & Petersen 1989; level chosen by
    Jonsson 2018: the first level k with M_k below the 99% chi-square quantile).

    The error is the larger of the chosen level's sqrt(s_k^2/(n_k - 1)) and sqrt(g s^2/n) (module docstring).

    Parameters
    ----------
    x : array_like, shape (n,)
        The series, n >= 4, finite.

    Returns
    -------
    BlockMean
        The mean, its error, the level's block length and block count, and whether the error converged
        (a level passed Jonsson's test and n/g >= :data:`MIN_EFFECTIVE_SAMPLES`).

    Raises
    ------
    ValueError
        `x` not 1-D, shorter than 4 samples, or holding a non-finite value.
    """
    x = _series("x", x, minimum=4)
    mean = float(x.mean())
    levels = []  # (n_k, s_k^2, gamma_k)
    blocked = x.copy()
    while blocked.size >= 4:
        n = blocked.size
        d = blocked - mean
        levels.append((n, float(np.mean(d * d)), float(np.sum(d[:-1] * d[1:]) / n)))
        blocked = 0.5 * (blocked[0 : n - n % 2 : 2] + blocked[1 : n - n % 2 : 2])
    n_k = np.array([lv[0] for lv in levels], dtype=float)
    var_k = np.array([lv[1] for lv in levels])
    gamma_k = np.array([lv[2] for lv in levels])
    if var_k[0] == 0.0:
        return BlockMean(mean, 0.0, 1, x.size, True)
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(var_k > 0, n_k * (gamma_k / var_k) ** 2, 0.0)
    tail = np.cumsum(terms[::-1])[::-1]  # M_k = sum_{j >= k}
    dof = np.arange(len(levels), 0, -1)
    passing = np.flatnonzero(tail < chi2.ppf(0.99, dof))
    k = int(passing[0]) if passing.size else len(levels) - 1
    g = statistical_inefficiency(x)
    converged = passing.size > 0 and x.size / g >= MIN_EFFECTIVE_SAMPLES
    # Jonsson's level alone understates the error of a correlated series (module docstring): not below
    # the statistical-inefficiency error sqrt(g s^2/n) (pymbar's)
    error = max(float(np.sqrt(var_k[k] / (n_k[k] - 1))), math.sqrt(g * float(np.var(x, ddof=1)) / x.size))
    return BlockMean(mean, error, 2**k, int(n_k[k]), converged)


def equilibration_start(x, *, max_start_fraction=0.75, n_candidates=100):
    """The start t0 that maximises N_eff(t0) = (n - t0)/g(x[t0:]) over a grid of candidate starts in
    [0, max_start_fraction n] (Chodera 2016).

    Parameters
    ----------
    x : array_like, shape (n,)
        The series, n >= 8, finite.
    max_start_fraction : float
        Starts are searched over this first share of the series, in [0, 1) (and no later than n - 4).
    n_candidates : int
        Points of the grid of candidate starts, > 0 (repeated integer starts counted once).

    Returns
    -------
    t0 : int
        The start that maximises N_eff.
    g : float
        The statistical inefficiency of x[t0:].
    n_eff : float
        N_eff(t0) = (n - t0)/g.

    Raises
    ------
    ValueError
        `x` not 1-D, shorter than 8 samples or non-finite; `max_start_fraction` outside [0, 1);
        `n_candidates` not positive.
    """
    x = _series("x", x, minimum=8)
    check_in_interval("max_start_fraction", max_start_fraction, 0.0, 1.0, high_open=True)
    check_positive("n_candidates", n_candidates)
    n = x.size
    last = min(int(max_start_fraction * n), n - 4)
    candidates = np.unique(np.linspace(0, last, int(n_candidates)).astype(int))
    best = (0, 1.0, -1.0)
    for t0 in candidates:
        g = statistical_inefficiency(x[t0:])
        n_eff = (n - t0) / g
        if n_eff > best[2]:
            best = (int(t0), g, n_eff)
    return best


@dataclass(frozen=True)
class Drift:
    """Linear drift of a series over its whole span, from a straight line through its block means.

    Attributes
    ----------
    drift : float
        Fitted change over the span (last sample minus first), in the series' units.
    error : float
        Standard error of `drift` (inf with fewer than 3 blocks).
    block_length : int
        Samples per block (the blocking level of the detrended series).
    n_blocks : int
        Blocks the line is fitted to.
    converged : bool
        The detrended series' block error converged and there are at least :data:`MIN_TREND_BLOCKS` blocks.
    """

    drift: float  # fitted change over the span (last sample minus first), in the series' units
    error: float  # standard error of `drift`
    block_length: int  # samples per block (the blocking level of the detrended series)
    n_blocks: int  # blocks the line was fitted to
    converged: bool  # the detrended series' block error converged and >= MIN_TREND_BLOCKS blocks


MIN_TREND_BLOCKS = 8


def linear_drift(x):
    """Drift of `x` over its span with an autocorrelation-aware error.

    The series is detrended by a least-squares line; block averaging of the residual (:func:`block_mean`)
    picks a block length beyond the correlation time, free of the drift itself (a drift left in would look
    like a long correlation and inflate the blocks, hiding the drift it is meant to find).  A line through
    the means of blocks of that length then has nearly independent residuals, and its slope's ordinary
    standard error (n_blocks - 2 degrees of freedom) is honest.  drift = slope x span.

    Parameters
    ----------
    x : array_like, shape (n,)
        The series, n >= 8, finite.

    Returns
    -------
    Drift
        The drift over the span, its error and the blocks it is measured on; with fewer than 3 blocks the
        least-squares drift of the samples, error inf, not converged.

    Raises
    ------
    ValueError
        `x` not 1-D, shorter than 8 samples, or holding a non-finite value.
    """
    x = _series("x", x, minimum=8)
    n = x.size
    t = np.arange(n, dtype=float)
    slope, intercept = np.polyfit(t, x, 1)
    detrended = block_mean(x - (slope * t + intercept))
    length = max(1, detrended.block_length)
    n_blocks = n // length
    if n_blocks < 3:
        return Drift(float(slope * (n - 1)), float("inf"), length, n_blocks, False)
    used = n_blocks * length
    means = x[:used].reshape(n_blocks, length).mean(axis=1)
    centres = t[:used].reshape(n_blocks, length).mean(axis=1)
    b_slope, b_intercept = np.polyfit(centres, means, 1)
    resid = means - (b_slope * centres + b_intercept)
    spread = np.sum((centres - centres.mean()) ** 2)
    slope_error = math.sqrt(np.sum(resid**2) / (n_blocks - 2) / spread) if n_blocks > 2 else math.inf
    return Drift(float(b_slope * (n - 1)), float(slope_error * (n - 1)), length, n_blocks,
                 bool(detrended.converged and n_blocks >= MIN_TREND_BLOCKS))


@dataclass(frozen=True)
class SteadyWindow:
    """The steady window [start, stop) of a run's time series, and why it is (not) steady.

    Attributes
    ----------
    start : int
        First sample of the window.
    stop : int
        One past the last sample (the series length).
    steady : bool
        True when every monitored quantity is steady.
    reason : str
        One line: the verdict and, if not steady, which tests failed and by how much.
    starts : dict
        Per series of `start_from`: its own start t0.
    drift_sigma : dict
        Per monitored series: abs(m1 - m2) / (e1^2 + e2^2)^(1/2) of the half-means.
    tests : dict
        Test name (``length``, ``halves:x``, ``trend:x``, ``converged:x``) -> {"passed": bool, "detail": str}.
    decided_by : str
        Per quantity, the tests that failed, e.g. "phi: trend; H: trend" ("all tests passed" when none).
    quantities : dict
        Series -> {"steady": bool, "failed": [test kinds]}.
    """

    start: int  # first sample of the window
    stop: int  # one past the last sample (the series length)
    steady: bool  # True when every monitored quantity is steady
    reason: str  # one line: the verdict and, if not steady, which tests failed and by how much
    starts: dict  # per monitored series: its own start t0
    drift_sigma: dict  # per monitored series: |m1 - m2| / (e1^2 + e2^2)^(1/2) of the half-means
    tests: dict = field(default_factory=dict)  # test name -> {"passed": bool, "detail": str}
    decided_by: str = ""  # per quantity, the tests that failed, e.g. "phi: trend; H: trend" ("all tests passed")
    quantities: dict = field(default_factory=dict)  # series -> {"steady": bool, "failed": [test kinds]}

    def steady_for(self, name: str) -> bool:
        """Whether the monitored series `name` is steady over the window (its own tests and the length).

        Parameters
        ----------
        name : str
            A monitored series (a key of `quantities`).

        Returns
        -------
        bool
            Its ``length`` test and its own three tests passed.

        Raises
        ------
        ValueError
            `name` is not a monitored series.
        """
        if name not in self.quantities:
            raise ValueError(f"{name!r} is not a monitored series; monitored: {list(self.quantities)}")
        return bool(self.quantities[name]["steady"])


def _test(tests, name, passed, detail):
    tests[name] = {"passed": bool(passed), "detail": detail}


def _verdict(tests, names):
    """Per quantity: steady and its failed test kinds; and the decided_by line of the whole window."""
    length = tests["length"]["passed"]
    quantities = {}
    for name in names:
        failed = [kind for kind in ("halves", "trend", "converged")
                  if f"{kind}:{name}" in tests and not tests[f"{kind}:{name}"]["passed"]]
        quantities[name] = {"steady": bool(length and not failed), "failed": failed}
    parts = ([] if length else ["length"]) + [f"{name}: {', '.join(q['failed'])}"
                                               for name, q in quantities.items() if q["failed"]]
    return quantities, "; ".join(parts) if parts else "all tests passed"


def steady_window(series, *, names=STEADY_SERIES, z: float = 3.0, min_samples: int = 32,
                  max_start_fraction: float = 0.75, tolerances=None, tolerance_strain: float | None = None,
                  strain: str | None = None, min_strain: float = 0.0, pressure: str | None = None,
                  target_pressure: float | None = None, height: str = "H", start_from=None) -> "SteadyWindow":
    """Find the steady window of the time series `series` (a mapping name -> 1-D array of equal length,
    such as a DataFrame) by the tests of this module's docstring, applied to each of the series `names`.

    Parameters
    ----------
    series : mapping of str to array_like
        The time series (e.g. a run's timeseries DataFrame).
    names : sequence of str
        The monitored series (a run's analysis monitors mu, phi and H, dem.result.MONITORED).
    z : float
        Standard errors a half-means or trend difference may reach.
    min_samples : int
        The fewest samples a window may hold.
    max_start_fraction : float
        Starts are searched over this first share of the series.
    tolerances : mapping name -> relative tolerance, optional
        A drift (trend or half-means) smaller than this fraction of the mean is too small to matter and
        does not fail the series, however many sigma it is.
    tolerance_strain : float, optional
        The tolerances are rates, per this much strain; needs `strain`.  None: the tolerances apply to the
        drift over the whole window.
    strain : str, optional
        Key of the strain series in `series`; without it only `min_samples` applies.
    min_strain : float
        The smallest strain the window must span (test "length").
    pressure : str, optional
        Key of the pressure series: <P> - P0 is reported in the detail of the `height` series' trend test
        (the barostat identity, module docstring), which decides.
    target_pressure : float, optional
        The imposed pressure P0 (needed with `pressure`).
    height : str
        The series the barostat moves (the cell height).
    start_from : sequence of str, optional
        The monitored series whose starts set the window's (the latest of them); default all of `names`.

    Returns
    -------
    SteadyWindow
        The start, whether steady (each quantity and all), each test with its numbers, and which failed.
    """
    check_positive("z", z)
    check_positive("min_samples", min_samples)
    check_nonnegative("min_strain", min_strain)
    names = tuple(names)
    if not names:
        raise ValueError("names must list at least one series to test for stationarity")
    if tolerance_strain is not None:
        check_positive("tolerance_strain", tolerance_strain)
        if strain is None:
            raise ValueError("steady_window: tolerance_strain (tolerances per strain) needs the strain series")
    wanted = names + tuple(k for k in (strain, pressure) if k is not None and k not in names)
    missing = [name for name in wanted if name not in series]
    if missing:
        raise ValueError(f"steady_window: series {missing} missing; available: {list(series.keys())}")
    if pressure is not None and target_pressure is None:
        raise ValueError("steady_window: a pressure series needs target_pressure (the imposed P0)")
    arrays = {name: _series(name, series[name], minimum=8) for name in wanted}
    lengths = {a.size for a in arrays.values()}
    if len(lengths) != 1:
        raise ValueError(f"steady_window: series have different lengths {sorted(lengths)}")
    n = lengths.pop()
    tolerances = dict(tolerances or {})
    start_from = names if start_from is None else tuple(start_from)
    if not start_from or set(start_from) - set(names):
        raise ValueError(f"steady_window: start_from = {list(start_from)} must name some of the monitored series "
                         f"{list(names)}")
    starts = {name: equilibration_start(arrays[name], max_start_fraction=max_start_fraction)[0] for name in start_from}
    start = max(starts.values())
    length = n - start
    tests, drift = {}, {}
    span = float(arrays[strain][-1] - arrays[strain][start]) if strain is not None else None
    short = length < min_samples or (span is not None and span < min_strain)
    _test(tests, "length", not short, f"{length} samples" + ("" if span is None else f" over strain {span:.3g}")
          + f" after the transient (at least {min_samples}" + ("" if span is None else f" and strain {min_strain:g}")
          + " needed)")
    if length < max(min_samples, 8):
        reason = f"no steady window: {length} samples after the transient, fewer than {min_samples}; run longer"
        quantities, decided = _verdict(tests, names)
        return SteadyWindow(start, n, False, reason, starts, drift, tests, decided, quantities)
    scale = 1.0 if tolerance_strain is None else span / tolerance_strain
    per = "" if tolerance_strain is None else f" per {tolerance_strain:g} strain"
    half = start + length // 2
    for name in names:
        a = arrays[name]
        mean = float(a[start:].mean())
        tolerance = tolerances.get(name, 0.0)
        negligible_at = tolerance * abs(mean) * scale
        first, second = block_mean(a[start:half]), block_mean(a[half:])
        trend = linear_drift(a[start:])
        negligible = max(abs(second.mean - first.mean), abs(trend.drift)) <= negligible_at
        within = f" (tolerance {tolerance:.2%}{per}: {negligible_at:.3g})" if tolerance else ""
        spread = np.hypot(first.error, second.error)
        gap = abs(second.mean - first.mean)
        sigma = float(gap / spread) if spread > 0 else (0.0 if gap == 0 else float("inf"))
        drift[name] = sigma
        _test(tests, f"halves:{name}", sigma <= z or gap <= negligible_at,
              f"{name} drifts from {first.mean:.4g} +- {first.error:.2g} to {second.mean:.4g} +- "
              f"{second.error:.2g} ({sigma:.1f} sigma{within})")
        t_sigma = abs(trend.drift) / trend.error if trend.error > 0 else (0.0 if trend.drift == 0 else math.inf)
        barostat = ""
        if pressure is not None and name == height:
            P = block_mean(arrays[pressure][start:])
            barostat = (f"; <P> = {P.mean:.4g} +- {P.error:.2g} against P0 = {target_pressure:g}, the barostat's "
                        f"mirror of this drift")
        _test(tests, f"trend:{name}", (t_sigma <= z and trend.converged) or abs(trend.drift) <= negligible_at,
              f"{name} trend {trend.drift:+.3g} +- {trend.error:.2g} over the window ({t_sigma:.1f} sigma, "
              f"{trend.n_blocks} blocks of {trend.block_length}"
              + ("" if trend.converged else ", too few independent blocks") + within + ")" + barostat)
        unconverged = [which for which, part in (("first", first), ("second", second)) if not part.converged]
        _test(tests, f"converged:{name}", negligible or not unconverged,
              f"{name}: block errors converged on both halves" if not unconverged else
              f"{name}: block errors not converged on the {' and '.join(unconverged)} half (too short for the "
              f"correlation time)" + (", but its drifts are negligible" if negligible else ""))
    quantities, decided = _verdict(tests, names)
    failed = [k for k, v in tests.items() if not v["passed"]]
    if failed:
        reason = "no steady window: " + "; ".join(tests[k]["detail"] for k in failed) + "; run longer"
        return SteadyWindow(start, n, False, reason, starts, drift, tests, decided, quantities)
    reason = f"steady after {start} of {n} samples: " + ", ".join(
        f"{name} half-means agree within {drift[name]:.1f} sigma" for name in names)
    return SteadyWindow(start, n, True, reason, starts, drift, tests, decided, quantities)


def block_scatter_error(x, block_length: int) -> tuple[float, int]:
    """(standard error of the mean, number of blocks) from the scatter of the means of consecutive blocks
    of `block_length` samples: s_b/n_b^(1/2), s_b the standard deviation of the n_b block means (the
    batch-means error; the incomplete tail is dropped).  NaN with fewer than MIN_SCATTER_BLOCKS blocks.

    Parameters
    ----------
    x : array_like, shape (n,)
        The series, n >= 2, finite.
    block_length : int
        Samples per block, > 0.

    Returns
    -------
    error : float
        s_b/n_b^(1/2); NaN with fewer than :data:`MIN_SCATTER_BLOCKS` blocks.
    n_blocks : int
        The number of complete blocks n_b.

    Raises
    ------
    ValueError
        `x` not 1-D, shorter than 2 samples or non-finite; `block_length` not positive.
    """
    x = _series("x", x, minimum=2)
    check_positive("block_length", block_length)
    n_blocks = x.size // int(block_length)
    if n_blocks < MIN_SCATTER_BLOCKS:
        return math.nan, int(n_blocks)
    means = x[: n_blocks * int(block_length)].reshape(n_blocks, int(block_length)).mean(axis=1)
    return float(np.std(means, ddof=1) / math.sqrt(n_blocks)), int(n_blocks)


MIN_SCATTER_BLOCKS = 4  # block means needed for a scatter error (3 degrees of freedom)
UNDERSTATED_CONFIDENCE = 0.95


def error_understated(error: float, scatter_error: float, n_blocks: int,
                      confidence: float = UNDERSTATED_CONFIDENCE) -> bool:
    """Whether a standard error `error` understates the scatter of n_blocks block means (their error
    `scatter_error`, :func:`block_scatter_error`).

    If `error` were right, (n_b - 1) (scatter_error/error)^2 would follow chi^2 with n_b - 1 degrees of
    freedom (block means of blocks longer than the correlation time are independent and normal): the error
    is understated when that statistic exceeds its `confidence` quantile.  Block means of blocks shorter
    than the correlation time scatter *less* than independent ones, so a flag is never a false alarm of
    correlated blocks: it says the blocking level of `error` was chosen too short for the series.

    Parameters
    ----------
    error : float
        The standard error under test.
    scatter_error : float
        The error from the scatter of the block means (:func:`block_scatter_error`).
    n_blocks : int
        The number of block means behind `scatter_error`.
    confidence : float
        The chi-square quantile beyond which the error counts as understated.

    Returns
    -------
    bool
        True when `error` understates the scatter; False when `scatter_error` is not finite or there are
        fewer than :data:`MIN_SCATTER_BLOCKS` blocks.  An `error` <= 0 is understated by any positive scatter.
    """
    if not (math.isfinite(scatter_error) and n_blocks >= MIN_SCATTER_BLOCKS):
        return False
    if error <= 0:
        return scatter_error > 0
    dof = n_blocks - 1
    return bool(dof * (scatter_error / error) ** 2 > chi2.ppf(confidence, dof))


def ratio_series(numerator, denominator) -> np.ndarray:
    """The linearised ratio series r + (a - r b)/<b>, r = <a>/<b>: its mean is r exactly, and its block
    error that of the delta method (:func:`ratio_mean`); its local means follow the ratio's drift, where
    a sample's own a/b would be undefined (b = 0).

    Parameters
    ----------
    numerator, denominator : array_like, shape (n,)
        The series a and b, of equal length n >= 4, finite.

    Returns
    -------
    numpy.ndarray, shape (n,)
        The linearised ratio series.

    Raises
    ------
    ValueError
        A series not 1-D, shorter than 4 samples or non-finite; series of different lengths; or <b> = 0.
    """
    r, deviation = _linearised_ratio(numerator, denominator)
    return r + deviation
