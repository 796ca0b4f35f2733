"""The Kolmogorov flow of the DEM (dem.kolmogorov): the body force F sin(2 pi y/H) in the kernel, momentum,
the binned stress against the momentum balance (its bit-identity on 1 and 2 threads is tested in
tests/test_dem_determinism.py, through kill-and-resume in tests/test_dem_run.py)."""
import dataclasses
import math

import numba
import numpy as np
import pytest

import dem
from dem import ShearParams, advance, run
from dem.kolmogorov import balance_profile, kolmogorov_amplitude, mode_amplitude
from rheology.selection import FORCED, select_rows


def test_balance_profile_is_the_bin_average_of_the_integrated_force():
    """Bin averages of b = F sin(2 pi y/H) give the bin averages of tau = (F H/2 pi) cos(2 pi y/H) exactly."""
    n, height, F = 10, 37.0, 0.3
    edges = 2 * np.pi * np.arange(n + 1) / n
    body = F * (np.cos(edges[:-1]) - np.cos(edges[1:])) / (2 * np.pi / n)
    tau = F * height / (2 * np.pi) * (np.sin(edges[1:]) - np.sin(edges[:-1])) / (2 * np.pi / n)
    assert np.allclose(balance_profile(body, height), tau, atol=1e-14)
    centre = 2 * np.pi * (np.arange(n) + 0.5) / n
    mode = 2 * np.mean(tau * np.cos(centre)) / np.sinc(1 / n)
    assert kolmogorov_amplitude(F, 1.0, height) == pytest.approx(mode, rel=1e-12)


def test_a_free_grain_gains_the_velocity_of_its_height(one_thread):
    """Grains placed apart, at rest, in a fixed cell without shear: each one's v_x after n steps is
    F sin(2 pi y/H) (n - 1/2) dt (the force is constant along its path; the Gear corrector starting from
    r2 = 0 lags by half a step), v_y stays 0."""
    F = 0.05
    params = dataclasses.replace(ShearParams.from_numbers(0.0, 0.0, 1e-3, N=120, seed=2, body_force=F),
                                 eta_b=math.inf)
    state = dem.prepare(params)
    y0 = state.gear_pos[:, 0, 1].copy()
    advance(state, params, 40)
    assert np.count_nonzero(state.pair_touching) == 0
    t = (40 - 0.5) * params.dt
    v = state.gear_pos[:, 1, :] / params.dt
    assert np.allclose(v[:, 0], F * np.sin(2 * np.pi * y0 / state.height) * t, rtol=1e-9, atol=1e-14)
    assert np.array_equal(v[:, 1], np.zeros(state.n_grains))
    still = dataclasses.replace(params, body_force=0.0)
    other = dem.prepare(still)
    advance(other, still, 40)
    assert np.array_equal(other.gear_pos[:, 1, :], np.zeros_like(other.gear_pos[:, 1, :]))


def forced_run(N, F, strain, n_bins, target_error=0.0, min_window=5.0, sample_strain=0.2):
    inputs = run.RunInputs(I=0.0, C=5.0, K=1e-3, N=N, strain=strain, sample_strain=sample_strain, body_force=F,
                           n_bins=n_bins, min_window=min_window, seed=1, target_error=target_error)
    return run.ShearRun.start(inputs).run()


@pytest.fixture(scope="module")
def small():
    """A pure Kolmogorov flow of 400 grains (H ~ 21 d), peak mu ~ 0.65, 40 t_i."""
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield forced_run(400, 0.25, 40.0, 8)
    finally:
        numba.set_num_threads(before)


def check_balance(result, steady):
    profile, forced = result.profile, result.forced
    residual = profile["tau"] - profile["tau_balance"]
    scatter = np.sqrt(np.mean(profile["tau_err"] ** 2))
    # the binned stress is the integrated body force within its errors ...
    assert forced.balance_rms < max(3 * scatter, 0.1 * forced.tau_0)
    # ... and that is decisive: the stress varies by far more than that across the cell
    assert np.sqrt(np.mean((profile["tau"] - profile["tau"].mean()) ** 2)) > 5 * forced.balance_rms
    # in the steady state tau(y) ~ tau_0 cos(2 pi y/H): its first cosine mode is tau_0 (uniform rho_b within
    # phi's spread); while the flow still accelerates (the short run) the balance holds with that term
    mode = 2 * np.mean(profile["tau"] * np.cos(2 * np.pi * profile["s"])) / np.sinc(1 / len(profile))
    if steady:
        assert result.steady and np.max(np.abs(profile["acceleration"])) < 0.1 * np.max(np.abs(profile["body"]))
        assert mode == pytest.approx(forced.tau_0, rel=0.15)
    # v_x flows the way the force pushes; mu = tau/P spans 0 to its peak
    assert np.corrcoef(profile["vx"], np.sin(2 * np.pi * profile["s"]))[0, 1] > 0.95
    assert forced.mu_max > 0.4 and np.min(np.abs(profile["mu"])) < 0.5 * forced.mu_max
    assert residual.size == len(profile)


def test_the_binned_stress_balances_the_body_force(small):
    result = small.result()
    check_balance(result, steady=False)
    row = result.table_row().iloc[0]
    assert row["body_force"] == 0.25 and row["tau_0"] == pytest.approx(result.forced.tau_0)
    kept, dropped = select_rows(result.table_row(), steady=False, homogeneous=False)
    assert kept.empty and list(dropped["reason"]) == [FORCED]


@pytest.mark.slow
def test_the_binned_stress_balances_the_body_force_in_a_larger_cell(one_thread):
    """N = 2,500 (H ~ 54 d), peak mu ~ 0.65, bins 2.7 d thick, run until measured (steady over 30 t_i, profile
    error 2 %; about 90 t_i)."""
    check_balance(forced_run(2500, 0.1, 200.0, 20, target_error=0.02, min_window=30.0, sample_strain=0.5).result(),
                  steady=True)


def test_x_momentum_changes_only_by_the_net_body_force(small, one_thread):
    """Contacts conserve momentum, so the x momentum changes by the impulse of the net body force
    F sum_i m_i sin(2 pi y_i/H), which is not 0 for discrete grains but fluctuates about 0: the centre of
    mass drifts by a small fraction of the flow's speed."""
    state, params = small.state.copy(), small.params
    mass = state.mass
    p0 = np.sum(mass * state.gear_pos[:, 1, 0]) / params.dt
    impulse = one_sided = 0.0
    for _ in range(400):
        net = params.body_force * mass * np.sin(2 * np.pi * state.gear_pos[:, 0, 1] / state.height)
        impulse += params.dt * net.sum()
        one_sided += params.dt * np.abs(net).sum()
        advance(state, params, 1)
    p1 = np.sum(mass * state.gear_pos[:, 1, 0]) / params.dt
    assert abs((p1 - p0) - impulse) < 1e-3 * one_sided
    assert abs(impulse) < 0.05 * one_sided
    drift = abs(p1) / mass.sum()
    assert drift < 0.1 * small.result().forced.v_peak


def test_mode_amplitude_reads_a_sine_profile():
    y = np.linspace(0, 10, 1000, endpoint=False)
    assert mode_amplitude(y, 0.3 * np.sin(2 * np.pi * y / 10), np.ones_like(y), 10.0) == pytest.approx(0.3)


def test_zero_mean_shear_needs_a_body_force():
    with pytest.raises(ValueError, match=r"I = 0.0 is out of range; allowed: I in \(0.0, 1.0\]"):
        run.RunInputs(I=0.0, C=0.0, K=1e-3, N=120)
    with pytest.raises(ValueError, match=r"body_force = -0.1 is out of range"):
        run.RunInputs(I=0.1, C=0.0, K=1e-3, N=120, body_force=-0.1)
    assert run.RunInputs(I=0.0, C=0.0, K=1e-3, N=120, body_force=0.1).clock_rate == 1.0
    assert "body_force" not in run.RunInputs(I=0.1, C=0.0, K=1e-3, N=120).identity()


def test_a_body_force_on_top_of_the_mean_shear(one_thread):
    """With a Lees-Edwards mean shear the stress is tau_m + tau_0 cos(2 pi y/H), tau_m > 0 resisting the shear,
    and the binned stress still balances the body force."""
    result = run.ShearRun.start(run.RunInputs(I=0.1, C=0.0, K=1e-3, N=400, strain=6.0, sample_strain=0.02,
                                              body_force=0.1, n_bins=8, min_window=1.0, seed=1)).run().result()
    profile, forced = result.profile, result.forced
    assert profile["tau"].mean() > 0.1 and forced.balance_rms < 0.15 * forced.tau_0
    mode = 2 * np.mean(profile["tau"] * np.cos(2 * np.pi * profile["s"])) / np.sinc(1 / len(profile))
    assert mode > 0.5 * forced.tau_0


SPLIT_CHECK = """
import numpy as np
from dem.kolmogorov import _split
rng = np.random.default_rng(3)
for n_bins in (50, 100, 108, 37):
    out = np.zeros((1, n_bins))
    edges = [(b + 1.0) / n_bins for b in range(n_bins)]
    starts = list(edges) + list(rng.uniform(-0.2, 1.0, 400))
    total = 0.0
    for s_lo in starts:
        s_hi = s_lo + rng.uniform(0.0, 3.0 / n_bins)
        _split(s_lo, s_hi, 0.5, n_bins, out, 0, 2.0)
        total += 1.0
    print(repr(float(out.sum())), repr(total))
"""


def test_a_pair_split_over_the_bins_ends_and_keeps_its_whole_weight():
    # the reproduction: with 50 bins (N = 10^4) a pair whose span ran through s = 29/50 looped forever, since
    # floor(29/50 * 50) = 28; run apart so that such a hang fails the test instead of stopping the suite
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", SPLIT_CHECK], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    for line in done.stdout.split("\n"):
        if line:
            added, pairs = map(float, line.split())
            assert added == pytest.approx(pairs, rel=1e-12)  # a * weight = 1 per pair, split or not
