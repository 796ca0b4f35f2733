"""Cross-code checks against LAMMPS (the wheel, pip install -e '.[lammps]', or a distribution's `lmp` on
PATH such as Debian's 29 Sep 2021, which lacks `damping coeff_restitution` and gets the deck's `tsuji`
variant): a head-on collision of two grains restitutes e with the damping chosen for the `lmp` found; the
slow check runs our DEM and the example deck at I = 0.07, C = 0, K = 1e-3, N = 2,500 and asks them to agree
on mu and phi within Z combined standard errors plus the stated tolerances (benchmarks/cross_code.py)."""
import importlib.util
import subprocess
from pathlib import Path

import pytest

_SPEC = importlib.util.spec_from_file_location(
    "cross_code", Path(__file__).resolve().parents[1] / "benchmarks" / "cross_code.py")
cross_code = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(cross_code)

LMP = cross_code.lammps_executable()
NO_LAMMPS = ("no LAMMPS with the GRANULAR package is importable or on PATH (pip install -e '.[lammps]', "
             "or apt-get install lammps)")
DAMPING = cross_code.damping_variables(LMP) if LMP else None


def needs_lammps():
    if LMP is None:
        pytest.skip(NO_LAMMPS)
    if DAMPING is None:
        version = cross_code.lammps_version(LMP)
        pytest.skip(f"LAMMPS {version} ({LMP}) takes neither damping coeff_restitution nor tsuji")


def test_the_tsuji_input_gives_the_dashpot_of_coeff_restitution():
    # the shared reference decks' value at e = 0.5, and the dashpot identity a(e_in) = 2 alpha(e) at others
    assert cross_code.tsuji_input(0.5) == pytest.approx(0.41139535497, abs=1e-10)
    from rheology.numbers import dissipation_coefficient

    for e in (0.2, 0.7, 0.9):
        x = cross_code.tsuji_input(e)
        assert sum(c * x**j for j, c in enumerate(cross_code.TSUJI)) == pytest.approx(2 * dissipation_coefficient(e))


COLLISION = """units lj
dimension 2
atom_style sphere
atom_modify map array
boundary f f p
region box block -5 5 -5 5 -0.5 0.5
create_box 1 box
create_atoms 1 single -0.55 0 0
create_atoms 1 single 0.55 0 0
set group all diameter 1.0
set group all density/disc 1.0
variable e index 0.5
variable damping index coeff_restitution
variable e_in index ${e}
pair_style granular
pair_coeff * * hooke 1000 ${e_in} damping ${damping} tangential linear_history 500 0.0 0.5
comm_modify vel yes
velocity all set 0 0 0
set atom 1 vx 0.1
set atom 2 vx -0.1
fix move all nve/sphere disc
fix plane all enforce2d
timestep 0.0005
variable v1 equal vx[1]
variable v2 equal vx[2]
thermo_style custom step v_v1 v_v2
thermo 2000
run 2000
"""


def test_two_grains_rebound_with_the_restitution_of_the_deck(tmp_path):
    needs_lammps()
    (tmp_path / "in.collision").write_text(COLLISION)
    subprocess.run([LMP, "-in", "in.collision", *DAMPING, "-log", "log.collision", "-screen", "none"], cwd=tmp_path,
                   check=True, timeout=120)
    from cohesive.reduce.readers import read_series

    last = read_series(tmp_path / "log.collision").frame.iloc[-1]
    e = (last["v_v2"] - last["v_v1"]) / (0.1 - (-0.1))
    damping = DAMPING or "coeff_restitution"
    assert e == pytest.approx(0.5, rel=0.01), f"LAMMPS {cross_code.lammps_version(LMP)}, damping {damping}"


@pytest.mark.slow
def test_our_dem_and_lammps_agree_on_mu_and_phi(tmp_path):
    needs_lammps()
    figures = cross_code.cross_code(tmp_path, I=0.07, K=1e-3, N=2500)
    print(cross_code.report(figures))
    assert figures["dem"]["steady"] and figures["lammps"]["steady"]
    for key in ("mu", "phi"):
        difference, allowed, passed = figures[key]
        assert passed, f"{key}: |difference| {difference:.4f} > allowed {allowed:.4f}"
    assert figures["lammps"]["I"] == pytest.approx(figures["dem"]["I"], rel=0.02)
