"""The streaming profile put back on the affine one (dem.streaming): the mean profile only, nothing else."""
import numpy as np
import pytest

from dem import observables
from dem.profile import bin_momentum
from dem.run import RunInputs, ShearRun
from dem.streaming import restore_affine_profile

pytestmark = pytest.mark.usefixtures("one_thread")


def sheared_state():
    run = ShearRun.start(RunInputs(I=0.1, C=0.0, K=1e-3, N=400, strain=1.0, seed=2))
    run.run(max_samples=5)
    return run


def binned_departure(state, params, n_bins):
    y = observables.positions(state)[:, 1]
    v = observables.velocities(state, params)
    mass, momentum = bin_momentum(y, v[:, 0], state.mass, state.height, n_bins)
    centre = (np.arange(n_bins) + 0.5) / n_bins * state.height
    return momentum / mass - params.shear_rate * (centre - 0.5 * state.height), mass


def test_a_sawtooth_left_by_compaction_is_removed_and_the_rest_is_kept():
    run = sheared_state()
    state, params, n_bins = run.state, run.params, 10
    y = observables.positions(state)[:, 1]
    # the profile of a cell 20 % taller: a sawtooth departure of amplitude 0.1 gdot H
    state.gear_pos[:, 1, 0] += params.dt * 0.2 * params.shear_rate * (y - 0.5 * state.height)
    before_momentum = observables.momentum(state, params)
    before = binned_departure(state, params, n_bins)[0]
    bins = np.minimum((y / state.height * n_bins).astype(int), n_bins - 1)
    fluctuation = observables.velocities(state, params)[:, 0] - before[bins]
    removed = restore_affine_profile(state, params.shear_rate, params.dt, n_bins)
    after, mass = binned_departure(state, params, n_bins)
    assert removed > 0.1  # the sawtooth's Delta v is ~0.2/sqrt(3)
    np.testing.assert_allclose(after, np.sum(mass * after) / np.sum(mass), atol=1e-12)  # no departure left
    np.testing.assert_allclose(observables.momentum(state, params), before_momentum, atol=1e-9)
    vx = observables.velocities(state, params)[:, 0]
    index = np.minimum((y / state.height * n_bins).astype(int), n_bins - 1)
    np.testing.assert_allclose(vx - after[index], fluctuation, atol=1e-9)  # fluctuations about the bins kept
    np.testing.assert_array_equal(observables.positions(state)[:, 1], y)


def test_the_shear_stage_starts_from_the_affine_profile():
    run = ShearRun.start(RunInputs(I=0.2, C=0.0, K=1e-3, N=400, strain=3.0, seed=1))
    while run.progress["stage"] != "shear":
        run.run_sample()
    restored = run.progress["profile_restored"]
    assert set(restored) == {"settling", "shear"} and restored["settling"] > 0.0
    departure, mass = binned_departure(run.state, run.params, run.inputs.n_bins)
    assert np.abs(departure - np.sum(mass * departure) / np.sum(mass)).max() < 1e-9
