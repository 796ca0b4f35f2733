"""Cross-code check (slow, needs LAMMPS: pip install -e '.[lammps]'): our DEM and LAMMPS with the same
contact model, grains and barostat at I = 0.07, C = 0, K = 1e-3, N = 2,500 agree on mu and phi within
Z combined standard errors plus the stated tolerances (benchmarks/cross_code.py)."""
import importlib.util
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

_SPEC = importlib.util.spec_from_file_location(
    "cross_code", Path(__file__).resolve().parents[1] / "benchmarks" / "cross_code.py")
cross_code = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(cross_code)


@pytest.mark.skipif(cross_code.lammps_executable() is None,
                    reason="LAMMPS with the GRANULAR package is not installed (pip install -e '.[lammps]')")
def test_our_dem_and_lammps_agree_on_mu_and_phi(tmp_path):
    figures = cross_code.cross_code(tmp_path, I=0.07, K=1e-3, N=2500)
    print(cross_code.report(figures))
    assert figures["dem"]["steady"] and figures["lammps"]["steady"]
    for key in ("mu", "phi"):
        difference, allowed, passed = figures[key]
        assert passed, f"{key}: |difference| {difference:.4f} > allowed {allowed:.4f}"
    assert figures["lammps"]["I"] == pytest.approx(figures["dem"]["I"], rel=0.02)
