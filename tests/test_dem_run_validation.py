"""Slow physics validation of whole runs (marked slow: `pytest -m slow tests/test_dem_run_validation.py`).

Expected values (../shared/reference/literature.md section 8, 2D polydisperse disks, mu_p ~ 0.4-0.5, rigid
limit): mu(I) ~ 0.25-0.30 as I -> 1e-3 rising by ~1 per unit I, phi ~ 0.80-0.82 falling by ~0.3 per unit I.
With K = 1e-3 the grains are slightly soft, so the bands below are generous.  Cohesion raises mu (seed
eqs 4-5: g = 1 + b W/(1 + I_1/I)); at high C and low I the flow localises (Delta v > 0.15).

Cost on one core: several minutes per test.  Each writes its runs under a temporary folder and prints it;
the banding test also plots its velocity profile there (banding_profile.png).
"""
import numpy as np
import pytest

from dem.inputs import RunInputs
from dem.run import run_shear

pytestmark = pytest.mark.slow

N = 2000


def steady_run(tmp_path, I, C, strain, K=1e-3):
    """A run whose mu is steady (what the friction laws use: phi or H may still creep, the row says so)."""
    result = run_shear(RunInputs(I=I, C=C, K=K, N=N, strain=strain), out=tmp_path / f"I{I:g}_C{C:g}",
                       checkpoint_every_s=600)
    assert result.steady_mu, result.window.reason
    assert result.run["lost_contacts"] == 0
    return result


def test_cohesionless_friction_law_in_the_2d_range(tmp_path):
    # the compaction stage takes ~1 strain at I = 0.02 and ~12 at I = 0.3 (its length is set in t_i, and
    # strain = I t): 8 and 20 leave more than min_window = 5 of window
    results = [steady_run(tmp_path, I, 0.0, strain) for I, strain in ((0.02, 8.0), (0.1, 10.0), (0.3, 20.0))]
    mu = np.array([r.averages["mu"].mean for r in results])
    err = np.array([r.averages["mu"].error for r in results])
    phi = np.array([r.averages["phi"].mean for r in results])
    print(tmp_path, "mu", mu, "+-", err, "phi", phi)
    assert np.all((mu > 0.22) & (mu < 0.55))
    assert mu[0] < 0.35  # close to mu_min ~ 0.25-0.30 at small I
    assert np.all(np.diff(mu) > -2 * np.hypot(err[1:], err[:-1]))  # mu rises with I
    assert 0.77 < phi[0] < 0.84 and np.all(np.diff(phi) < 0)  # dilatancy


def test_friction_rises_with_cohesion(tmp_path):
    results = [steady_run(tmp_path, 0.1, C, 20.0) for C in (0.0, 2.0, 5.0)]
    mu = np.array([r.averages["mu"].mean for r in results])
    err = np.array([r.averages["mu"].error for r in results])
    print(tmp_path, "mu(C)", mu, "+-", err)
    assert np.all(np.diff(mu) > 3 * np.hypot(err[1:], err[:-1]))


def test_banding_at_high_cohesion_and_low_inertial_number(tmp_path):
    result = run_shear(RunInputs(I=0.01, C=50.0, K=1e-3, N=N, strain=20.0), out=tmp_path / "band",
                       checkpoint_every_s=600)
    h = result.homogeneity
    print(tmp_path, "Delta v", h.delta_v, "noise floor of Delta v^2", h.delta_v2_noise)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(4, 4))
    p = result.profile
    ax.errorbar(p["vx"] / (result.physical["shear_rate"] * p["y"].iloc[-1] / p["s"].iloc[-1]), p["s"],
                xerr=p["vx_err"] / (result.physical["shear_rate"] * p["y"].iloc[-1] / p["s"].iloc[-1]), fmt="o")
    ax.plot(p["s"] - 0.5, p["s"], "k--", label="affine")
    ax.set(xlabel="v_x / (gdot H)", ylabel="y / H", title=f"I = 0.01, C = 50: Delta v = {h.delta_v:.2f}")
    ax.legend()
    fig.savefig(tmp_path / "banding_profile.png", dpi=100, bbox_inches="tight")
    assert h.delta_v > 0.15 and not h.homogeneous
    assert h.delta_v2 > 10 * h.delta_v2_noise
