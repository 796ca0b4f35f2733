"""dem.stationarity against the references (issue 22): pymbar's statistical inefficiency and equilibration
detection, and pyblock's blocking, on AR(1) series of known error and on real shear-stress series (a DEM
run of data/dem and the LAMMPS runs of examples/lammps)."""
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dem.stationarity import block_mean, equilibration_start, statistical_inefficiency

pymbar_timeseries = pytest.importorskip("pymbar.timeseries")
pyblock = pytest.importorskip("pyblock")

ROOT = Path(__file__).resolve().parents[1]


def ar1(rng, n, phi):
    x = np.empty(n + 200)
    x[0] = rng.normal()
    noise = rng.normal(size=n + 200) * np.sqrt(1 - phi**2)
    for i in range(1, n + 200):
        x[i] = phi * x[i - 1] + noise[i]
    return x[200:]


def real_series():
    from cohesive.reduce.readers import read_series

    out = {}
    ts = pd.read_parquet(ROOT / "data" / "dem" / "I0.07_C0_K0.001_N10000_seed1" / "timeseries.parquet")
    out["dem I0.07"] = ts.loc[ts["stage"] == ts["stage"].max(), "tau"].to_numpy()
    for I in ("0.07", "0.3"):
        frame = read_series(ROOT / "examples" / "lammps" / "runs" / f"I{I}" / "log.plane_shear").frame
        out[f"lammps I{I}"] = -frame.loc[frame["run"] == 2, "Pxy"].to_numpy()
    return out


def pyblock_error(x):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        stats = pyblock.blocking.reblock(x)
        k = pyblock.blocking.find_optimal_block(x.size, stats)[0]
    return float(stats[k].std_err), int(stats[k].ndata)


@pytest.mark.parametrize("phi", [0.6, 0.85])
def test_the_block_error_matches_the_spread_of_means_of_independent_realisations(phi):
    rng = np.random.default_rng(4)
    series = [ar1(rng, 700, phi) for _ in range(150)]
    true = np.std([x.mean() for x in series])
    ours = np.mean([block_mean(x).error for x in series])
    assert ours / true == pytest.approx(1.0, abs=0.1)  # Jonsson's level alone gave 0.79-0.88


@pytest.fixture(scope="module")
def series():
    return real_series()


@pytest.mark.parametrize("name", ["dem I0.07", "lammps I0.07", "lammps I0.3"])
def test_statistical_inefficiency_and_start_agree_with_pymbar(series, name):
    x = series[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0_ref, _, _ = pymbar_timeseries.detect_equilibration(x)
        start, _, _ = equilibration_start(x)
        g_ref = pymbar_timeseries.statistical_inefficiency(x[start:])
    assert abs(start - t0_ref) <= x.size // 100 + 2  # our grid of 100 candidate starts against every sample
    assert statistical_inefficiency(x[start:]) == pytest.approx(g_ref, rel=0.02)


@pytest.mark.parametrize("name", ["dem I0.07", "lammps I0.07", "lammps I0.3"])
def test_the_block_error_agrees_with_pymbar_and_pyblock(series, name):
    x = series[name][equilibration_start(series[name])[0]:]
    ours = block_mean(x).error
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = pymbar_timeseries.statistical_inefficiency(x)
    assert ours == pytest.approx(np.sqrt(g * x.var(ddof=1) / x.size), rel=0.1)
    # pyblock's plateau from a single series is itself uncertain: its optimal block leaves few blocks, and
    # the relative error of a standard error from m blocks is 1/(2 (m - 1))^(1/2)
    reference, blocks = pyblock_error(x)
    assert abs(ours / reference - 1) <= 2.5 / np.sqrt(2 * (blocks - 1))
