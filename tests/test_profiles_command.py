"""`cohesive shear --body-force` and `cohesive profiles` end to end on a tiny forced run made here."""
import json

import numpy as np
import pandas as pd
import pytest

from cohesive.cli import main
from cohesive.verification.forced_profiles import creep_length, flowing_width

pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def forced_folder(tmp_path_factory):
    """A pure Kolmogorov flow of 400 grains (H ~ 21 d, peak mu ~ 0.6 at C = 0), 40 t_i."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    folder = tmp_path_factory.mktemp("campaign") / "forced"
    try:
        status = main(["shear", "--I", "0", "--C", "0", "--K", "1e-3", "--N", "400", "--body-force", "0.22",
                       "--sample-strain", "0.2", "--strain", "40", "--bins", "10", "--seed", "2",
                       "--allow-dirty", "--no-progress", "--out", str(folder)])
    finally:
        numba.set_num_threads(before)
    assert status == 0
    return folder


def test_a_forced_run_writes_its_profiles_and_row(forced_folder):
    record = json.loads((forced_folder / "result.json").read_text())
    assert record["body_force"] == 0.22 and record["W"] is None and record["forced"]["tau_0"] > 0
    row = pd.read_csv(forced_folder / "table_row.csv").iloc[0]
    assert row["body_force"] == 0.22 and row["I_imposed"] == 0
    profile = pd.read_parquet(forced_folder / "profile.parquet")
    for column in ("vx", "vx_err", "shear_rate", "tau", "tau_err", "P", "phi", "I", "mu", "tau_balance"):
        assert profile[column].notna().all(), column
    assert "amplitude" in pd.read_parquet(forced_folder / "timeseries.parquet")


@pytest.mark.filterwarnings("error::numpy.exceptions.RankWarning")  # no slope through one stress twice
def test_profiles_compares_the_run_with_the_continuum(forced_folder, tmp_path, capsys):
    out = tmp_path / "profiles"
    status = main(["profiles", str(forced_folder.parent), "--laws", "macaulay", "rognon", "--l-grid", "0.3", "1.0",
                   "--out", str(out)])
    assert status == 0
    printed = capsys.readouterr().out
    assert "forced: C = 0" in printed and "best law on this flow" in printed
    for name in ("report.md", "runs.csv", "errors.csv", "fitted_l.csv", "ranking.csv", "profile_forced.png"):
        assert (out / name).exists(), name
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 1
    run = runs.iloc[0]
    # the best law at its fitted l follows the DEM's velocity profile, which none of them was fitted to
    assert run["error_best"] < 0.3
    assert 0 < run["width_dem"] < run["H"] / 2
    errors = pd.read_csv(out / "errors.csv")
    assert set(errors["l"]) == {0.0, 0.3, 1.0} and set(errors["law"]) == {"macaulay", "rognon"}
    ranking = pd.read_csv(out / "ranking.csv")
    assert list(ranking["rank"]) == [1, 2]
    assert ranking["error_fitted_l"].is_monotonic_increasing


def test_profiles_refuses_folders_without_forced_runs(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["profiles", str(tmp_path / "empty"), "--out", str(tmp_path / "o")]) == 2
    assert "no finished forced run" in capsys.readouterr().err


def test_flowing_width_and_creep_length_on_a_known_profile():
    y = np.linspace(0, 40, 400, endpoint=False)
    rate = np.cos(2 * np.pi * y / 40)       # two zones of |rate| > 1/2, each H/3 wide
    assert flowing_width(y, rate, 40.0) == pytest.approx(40 / 3, rel=0.02)
    # a DEM-like frame whose I decays as exp(-y/lambda) into a zone below mu_s
    from cohesive.verification.forced_profiles import ForcedRun
    s = (np.arange(20) + 0.5) / 20
    mu = 0.6 * np.cos(2 * np.pi * s)
    lam = 1.5
    I = np.where(np.abs(mu) < 0.4, 1e-2 * np.exp(-np.abs(np.abs(mu) - 0.4) * 40 / lam), 0.1)
    frame = pd.DataFrame({"s": s, "y": s * 40, "I": I, "vx_err": 1e-9, "P": 1.0, "vx": 0.0, "shear_rate": I,
                          "mass": 1.0})
    run = ForcedRun("x", 0.0, 1e-3, 0.1, 40.0, 0.8, 1.0, 0.5, 0.6, 0.0, frame)
    creep = creep_length(run, 0.4)
    assert creep["creep_bins"] >= 2 and np.isfinite(creep["creep_A"])


def test_the_kolmogorov_campaign_asks_peak_stresses_above_each_cohesions_yield():
    """data/dem-kolmogorov: two amplitudes per C, peak mu_0 = F N <a>/(2 pi L_x) above mu_s(C) of the shipped
    Macaulay law, and one point in a cell of another height."""
    import math
    from pathlib import Path

    from cohesive.campaign.spec import load_campaign
    from continuum import flow_curve_from_law
    from rheology.laws import LAWS

    campaign = load_campaign(Path(__file__).resolve().parent.parent / "data" / "dem-kolmogorov" / "campaign.toml")
    points = campaign.points
    assert all(p.I == 0 and p.body_force > 0 and p.K == 1e-3 for p in points)
    assert sorted({p.C for p in points}) == [0, 2, 5, 10] and {p.N for p in points} == {10000, 2500}
    grain_area = math.pi / 4 * (1 + 0.2**2 / 3)
    for p in points:
        mu_0 = p.body_force * p.N * grain_area / (2 * math.pi * math.sqrt(p.N))
        mu_s = float(flow_curve_from_law(LAWS["macaulay"], p.C, p.K).mu(0.0))
        assert 1.0 < mu_0 / mu_s < 1.7, p.folder
    for C in (0, 2, 5, 10):
        amplitudes = sorted(p.body_force for p in points if p.C == C and p.N == 10000)
        assert len(amplitudes) == 2 and amplitudes[0] < amplitudes[1]


def test_the_band_length_of_a_plane_shear_table_is_the_l_its_bands_were_made_with():
    # two banded runs whose Delta v the continuum of a weakening law made at l = 0.7 d, and a homogeneous row:
    # band_length gives back 0.7 (what `cohesive profiles --fits --table` sets beside the profiles' l)
    from cohesive.verification.banding import continuum_state, law_source
    from cohesive.verification.forced_profiles import band_length
    from rheology.fit import FitResult
    from rheology.laws import LAWS

    weakening = dict(LAWS["macaulay"].defaults, mu_s=0.27, mu_2=0.75, I_0=0.4, b=0.05, I_1=0.03)
    fit = FitResult(law="macaulay", params=weakening, stderr={}, fixed=(), chisqr=0.0, redchi=0.0, aic=0.0,
                    bic=0.0, ndata=1, nvarys=0, residuals=np.zeros(1))
    rows = pd.DataFrame({"I": [0.01, 0.015, 0.2], "C": 40.0, "K": 1e-3, "H": [60.0, 50.0, 60.0],
                         "banding_class": ["banded", "banded", "homogeneous"], "run": ["a", "b", "c"]})
    rows["mu"] = [float(LAWS["macaulay"].mu(i, 40.0, 1e-3, **weakening)) for i in rows["I"]]
    flow = law_source(fit).flow(rows.iloc[0])
    rows["delta_v"] = [continuum_state(flow, r.I, r.H, 0.7)["delta_v"] if r.banding_class == "banded" else 0.0
                       for r in rows.itertuples()]
    assert (rows["delta_v"][:2] > 0.1).all()
    found = band_length(rows, fit)
    assert found.l == pytest.approx(0.7, rel=0.05) and not found.at_bound
    assert "plane-shear table" in found.source
    with pytest.raises(ValueError, match="no banded row"):
        band_length(rows[rows["banding_class"] == "homogeneous"], fit)


def test_the_pooled_creep_exponent_recovers_a_known_power_law():
    # decay lengths made exactly as A (mu_s - mu)^n in two runs of different mu_s: n and A come back
    from cohesive.verification.forced_profiles import pooled_creep, pooled_creep_sentence

    rng = np.random.default_rng(0)
    frames = []
    for run, mu_s in (("a", 0.3), ("b", 0.5)):
        mu = rng.uniform(0.0, mu_s - 0.02, 12)
        frames.append(pd.DataFrame({"mu": mu, "decay_length": 0.8 * (mu_s - mu) ** -0.5, "mu_s": mu_s, "run": run}))
    creep = pooled_creep(pd.concat(frames, ignore_index=True))
    assert creep["exponent"] == pytest.approx(-0.5, abs=1e-9) and creep["exponent_err"] < 1e-9
    assert creep["A"] == pytest.approx(0.8) and creep["bins"] == 24 and creep["runs"] == 2
    assert "24 bins of 2 runs: exponent -0.5" in pooled_creep_sentence(creep)
    empty = pooled_creep(pd.DataFrame(columns=["mu", "decay_length", "mu_s", "run"]))
    assert empty["bins"] == 0 and "no creeping bin" in pooled_creep_sentence(empty)


def test_a_run_that_does_not_flow_is_left_out_of_l_and_the_ranking_and_tested_on_its_yield(forced_folder):
    # the same run twice, once with its DEM profile error raised above MAX_DEM_PROFILE_ERROR (its velocity within
    # its noise): the ranking rests on the flowing copy alone, and the yield test says which copy flows
    import dataclasses

    from cohesive.verification.forced_profiles import (
        MAX_DEM_PROFILE_ERROR,
        compare_profiles,
        load_forced_run,
        yield_sentence,
    )

    run = load_forced_run(forced_folder)
    assert run.record["forced"]["profile_error"] <= MAX_DEM_PROFILE_ERROR
    still = dataclasses.replace(run, name="still", record={**run.record, "forced": {
        **run.record["forced"], "profile_error": 5.0}})
    both = compare_profiles([run, still], {"macaulay": None}, l_grid=(0.3,))
    alone = compare_profiles([run], {"macaulay": None}, l_grid=(0.3,))
    assert both.ranking["error_fitted_l"].iloc[0] == pytest.approx(alone.ranking["error_fitted_l"].iloc[0])
    assert both.fitted_l["runs"].iloc[0] == 1
    assert both.ranking["runs_common"].iloc[0] == 1  # ranked on the runs every law solved, the flowing one
    assert both.ranking["error_common"].iloc[0] == pytest.approx(alone.ranking["error_common"].iloc[0])
    test = both.yield_test.set_index("run")
    assert bool(test.loc["forced", "dem_flows"]) and not bool(test.loc["still", "dem_flows"])
    assert bool(test.loc["forced", "law_flows"]) == bool(test.loc["forced", "mu_max"] > test.loc["forced", "mu_s"])
    assert "do not flow: still" in yield_sentence(both.yield_test)
