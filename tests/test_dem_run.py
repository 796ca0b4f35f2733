"""Runs as a product (dem.run): inputs, files, the fitting-table row, blow-ups, kill and resume (of a plane
shear and of a Kolmogorov flow)."""
import json

import numpy as np
import pandas as pd
import pytest

from dem import checkpoint, run
from rheology.numbers import inertial_number
from rheology.table import load_table

pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.mark.parametrize("kwargs, match", [
    (dict(I=0.0), r"I = 0.0 is out of range; allowed: I in \(0.0, 1.0\]"),
    (dict(I=-0.1), r"I = -0.1 is out of range"),
    (dict(I=1e300), r"I = 1e\+300 is out of range"),  # once a tqdm TypeError after the first sample
    (dict(C=float("inf")), r"C = inf is not finite"),
    (dict(C=-1.0), r"C = -1.0 is out of range; allowed: C >= 0"),
    (dict(K=0.0), r"K = 0.0 is out of range; allowed: K in \(0.0, 0.1\]"),
    (dict(K=0.2), r"K = 0.2 is out of range"),
    (dict(e=0.0), r"e = 0.0 is out of range; allowed: e in \(0.0, 1.0\]"),
    (dict(e=1.5), r"e = 1.5 is out of range"),
    (dict(N=50), r"N = 50 is out of range; allowed: an integer N >= 100"),
    (dict(N=10**9), r"N = 1000000000 is out of range; allowed: an integer N <= 1000000"),
    (dict(N=150.5), r"N = 150.5 is out of range"),
    (dict(strain=0.0), r"strain = 0.0 is out of range"),
    (dict(seed=-1), r"seed = -1 is out of range; allowed: an integer in \[0, 2\^63 - 1\]"),
    (dict(seed=2**64), r"seed = 18446744073709551616 is out of range"),
    (dict(seed=1.5), r"seed = 1.5 is out of range"),
    (dict(n_bins=1), r"n_bins = 1 is out of range; allowed: 0 \(the default, 8 bins\) or an integer in \[2, N = 200\]"),
    (dict(n_bins=10**6), r"n_bins = 1000000 is out of range"),
    (dict(sample_strain=1e-9), r"sample_strain = 1e-09 is out of range; allowed: sample_strain >= gdot dt"),
])
def test_invalid_inputs_are_one_line_errors(kwargs, match):
    base = dict(I=0.1, C=0.0, K=1e-3, N=200)
    with pytest.raises(ValueError, match=match) as info:
        run.RunInputs(**{**base, **kwargs})
    assert "\n" not in str(info.value)


def test_the_inputs_carry_the_engine_parameters_of_their_numbers():
    from dem.params import ShearParams

    hertz = run.RunInputs(I=0.1, C=1.0, K=1e-2, N=200, contact="hertz", seed=4)
    assert hertz.params == ShearParams.from_numbers(0.1, 1.0, 1e-2, N=200, seed=4, contact="hertz")
    # Hookean grains: dt = t_k/20 with t_k = (m/k)^(1/2) and k = P0 d/K, so dt grows as K^(1/2)
    soft, stiff = (run.RunInputs(I=0.1, C=1.0, K=K, N=200).params.dt for K in (1e-2, 1e-3))
    assert soft / stiff == pytest.approx(10**0.5, rel=1e-12)
    with pytest.raises(TypeError, match="run_shear takes a RunInputs"):
        run.run_shear({"I": 0.1, "C": 0.0, "K": 1e-3})


def test_minimum_grains_fills_the_pair_list_grid():
    # width N^(1/2), height at phi = 0.9 must hold 3 ranges r_list = d_max + skin = 1.5
    n = run.minimum_grains(0.2, 0.3)
    grain_area = np.pi / 4 * (1 + 0.2**2 / 3)
    assert np.sqrt(n) * grain_area / 0.9 >= 3 * 1.5 or n == 100


def row(**values):
    base = {"strain": 1.0, "step": 100, "P": 1.0, "tau": 0.3, "H": 20.0, "phi": 0.8, "max_overlap": 0.01}
    return {**base, **values}


class FakeState:
    gear_pos = np.zeros((3, 5, 2))


@pytest.mark.parametrize("values, cause", [
    (dict(P=float("nan")), "NaN/inf"),
    (dict(max_overlap=0.7), "overlap 0.7 d > 0.5 d"),
    (dict(phi=0.97), "collapsed"),
    (dict(phi=0.1), "exploded"),
])
def test_blow_up_names_what_and_the_likely_cause(values, cause):
    inputs = run.RunInputs(I=0.1, C=10.0, K=0.05, N=200)
    diagnosis = run.blow_up(inputs, row(**values), FakeState())
    assert cause in diagnosis and "likely cause" in diagnosis
    assert run.blow_up(inputs, row(), FakeState()) is None


def test_a_blow_up_stops_the_run_and_keeps_the_last_good_checkpoint(tmp_path):
    # C K = 5: a bond pulls two grains 5 d into each other, far past MAX_OVERLAP
    with pytest.raises(run.RunAborted, match=r"overlap .* likely cause: .*C K = 5") as info:
        run.run_shear(run.RunInputs(I=0.1, C=50.0, K=0.1, N=100, strain=5.0), out=tmp_path, checkpoint_every_s=0.0)
    assert "last good checkpoint is kept" in str(info.value)
    kept = checkpoint.load_checkpoint(tmp_path / run.CHECKPOINT)
    assert run.max_overlap(kept.state) <= run.MAX_OVERLAP
    assert json.loads((tmp_path / "result.json").read_text())["status"] == "aborted"


def test_out_folder_of_another_run_is_refused(tmp_path):
    (tmp_path / run.CHECKPOINT).write_bytes(b"")
    with pytest.raises(ValueError, match="already holds a run"):
        run.run_shear(run.RunInputs(I=0.1, C=0.0, K=1e-3, N=100, strain=0.1), out=tmp_path)


def short_inputs(strain):
    return run.RunInputs(I=0.1, C=0.5, K=1e-3, N=120, strain=strain, seed=3, sample_strain=0.02)


@pytest.mark.parametrize("inputs, killed_after", [
    (short_inputs(0.3), 6),
    (run.RunInputs(I=0.0, C=0.5, K=1e-3, N=120, strain=4.0, seed=3, sample_strain=0.2, body_force=0.2), 12),
], ids=["plane shear", "body force"])
def test_killed_and_resumed_run_is_bit_identical(tmp_path, same_state, inputs, killed_after):
    whole = run.ShearRun.start(inputs).run()
    first = run.ShearRun.start(inputs, out=tmp_path)
    first.run(max_samples=killed_after)  # ... then the process dies; only the checkpoint survives
    del first
    second = run.ShearRun.resume(tmp_path)
    assert second.progress["samples"] == killed_after
    assert [s["session"] for s in second.progress["sessions"]] == [1, 2]
    second.run()
    assert whole.progress["samples"] == second.progress["samples"] == whole.total_samples
    same_state(whole.state, second.state)
    a, b = whole.accumulators(), second.accumulators()
    assert set(a) == set(b) and ("amplitude" in a) == (inputs.body_force > 0)  # a forced run's own sums
    for name in a:
        assert np.array_equal(a[name], b[name], equal_nan=True), name


def test_resume_to_a_larger_strain_continues_the_same_trajectory(tmp_path):
    whole = run.ShearRun.start(short_inputs(0.3)).run()
    run.ShearRun.start(short_inputs(0.2), out=tmp_path).run()
    longer = run.ShearRun.resume(tmp_path, strain=0.3).run()
    assert np.array_equal(longer.timeseries()["P"], whole.timeseries()["P"])
    with pytest.raises(checkpoint.CheckpointError, match=r"another run; C: checkpoint 0.5, requested 0.0"):
        run.ShearRun.resume(tmp_path, expect=run.RunInputs(I=0.1, C=0.0, K=1e-3, N=120, seed=3, sample_strain=0.02))


def test_run_writes_the_files_and_a_table_row_the_fitter_reads(tmp_path):
    result = run.run_shear(run.RunInputs(I=0.1, C=0.0, K=1e-3, N=150, strain=3.5), out=tmp_path, checkpoint_every_s=1e9)
    for name in ("result.json", "timeseries.parquet", "profile.parquet", "table_row.csv", run.CHECKPOINT):
        assert (tmp_path / name).exists(), name
    ts = pd.read_parquet(tmp_path / "timeseries.parquet")
    assert list(ts.columns) == list(run.COLUMNS)
    assert np.all(np.diff(ts["step"]) > 0) and ts["stage"].is_monotonic_increasing
    table = load_table(tmp_path / "table_row.csv")
    for column in ("I", "C", "K", "mu", "mu_err", "phi", "phi_err", "Z", "e", "alpha", "W", "delta_v", "N",
                   "strain", "seed", "I_imposed"):
        assert column in table.columns, column
    record = json.loads((tmp_path / "result.json").read_text())
    # the measured I comes from the measured P and the imposed shear rate
    assert table["I"][0] == pytest.approx(float(inertial_number(record["physical"]["shear_rate"],
                                                                P=record["averages"]["P"]["mean"])))
    assert table["I_imposed"][0] == 0.1
    # window averages are those of the time series over the window
    window = ts.iloc[record["steady_window"]["start_sample"]:]
    # mu is the ratio of the window means <tau>/<P>, not a mean of ratios
    assert record["averages"]["mu"]["mean"] == pytest.approx(window["tau"].mean() / window["P"].mean())
    assert np.all(window["stage"] == 1)
    assert record["provenance"]["version"] and record["provenance"]["seed"] == 0
    assert record["run"]["steps"] == int(ts["step"].iloc[-1]) and record["run"]["lost_contacts"] == 0
    profile = pd.read_parquet(tmp_path / "profile.parquet")
    assert np.corrcoef(profile["y"], profile["vx"])[0, 1] > 0.95  # a sheared profile, roughly linear
    assert result.homogeneity.delta_v2 >= 0


def test_max_overlap_sees_contacts_across_the_lees_edwards_seam():
    from dem.state import new_state
    # grain 1 sits just below the top; its image one period down is shifted by -delta (dem.boundary):
    # (5.0 - 2.5, 9.6 - 10) = (2.5, -0.4), and grain 0 at (2.8, 0.1) is 0.3 right of it and 0.5 above
    state = new_state(np.array([1.0, 1.2, 1.0]), np.array([[2.8, 0.1], [5.0, 9.6], [2.0, 5.0]]), np.zeros((3, 2)),
                      10.0, 10.0, dt=0.01)
    state.shift = 2.5
    state.pair_i = np.array([0, 0], dtype=np.int32)
    state.pair_j = np.array([1, 2], dtype=np.int32)
    state.pair_touching = np.array([1, 0], dtype=np.uint8)
    expected = 0.5 * (1.0 + 1.2) - np.hypot(0.3, 0.5)
    assert run.max_overlap(state) == pytest.approx(expected, abs=1e-12)
    state.pair_touching[:] = 0
    assert run.max_overlap(state) == 0.0


def test_a_run_folder_reanalysed_from_its_files_gives_the_same_row(tmp_path):
    from dem.result import BINS, ShearResult

    live = run.run_shear(run.RunInputs(I=0.1, C=2.0, K=1e-3, N=150, strain=3.5, min_window=1.0), out=tmp_path,
                         checkpoint_every_s=1e9)
    (tmp_path / run.CHECKPOINT).unlink()  # the grouped bin sums of bins.npz are enough
    assert (tmp_path / BINS).exists() and (tmp_path / "banding.parquet").exists()
    again = ShearResult.from_folder(tmp_path)
    pd.testing.assert_frame_equal(again.table_row(), live.table_row())
    assert again.provenance["git_commit"] == live.provenance["git_commit"] and "reanalysis" in again.provenance
    # the numbers of the row are those at the measured pressure, the imposed ones beside them
    row = live.table_row().iloc[0]
    f0, k, P = live.physical["f0"], live.physical["k"], live.averages["P"].mean
    assert row["C"] == pytest.approx(f0 / P) and row["K"] == pytest.approx(P / k) and row["C_imposed"] == 2.0
    assert row["H"] == pytest.approx(live.averages["H"].mean) and row["homogeneous"] <= row["steady_mu"]


def test_a_run_with_a_target_error_stops_once_measured_and_says_why(tmp_path):
    inputs = dict(I=0.3, C=0.0, K=1e-3, N=150, min_window=1.0)
    result = run.run_shear(run.RunInputs(strain=30.0, target_error=0.2, **inputs), out=tmp_path,  # a loose target:
                           checkpoint_every_s=1e9)                                                # met early
    stop = json.loads((tmp_path / "result.json").read_text())["run"]["stop_reason"]
    assert stop.startswith("measured at strain") and result.steady_mu
    assert float(result.timeseries["strain"].iloc[-1]) < 30.0
    assert result.averages["mu"].error / result.averages["mu"].mean <= 0.2
    other = tmp_path / "strict"
    strict = run.run_shear(run.RunInputs(strain=8.0, target_error=1e-6, **inputs), out=other, checkpoint_every_s=1e9)
    reason = json.loads((other / "result.json").read_text())["run"]["stop_reason"]
    assert reason.startswith("strain 8 reached: not converged") and strict.table_row()["stop_reason"][0] == reason
