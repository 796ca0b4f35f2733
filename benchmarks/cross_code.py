"""Cross-code check: this project's DEM and LAMMPS at the same point, mu and phi with their errors, and the
throughput of both codes in that run.

    .venv/bin/pip install -e '.[lammps]'      # LAMMPS from PyPI (GRANULAR package), once
    .venv/bin/python benchmarks/cross_code.py [--I 0.07] [--K 1e-3] [--N 2500] [--out out/cross_code]

Both codes start from the same grains (examples/lammps/write_grains.py: the placement of `cohesive shear`
for the same N and seed) with the same contact model at C = 0 and the same barostat
(examples/lammps/in.plane_shear); both rows come out of the same analysis (LAMMPS's log through
`cohesive reduce`, ours through dem.result).  Each code runs on one core (`--threads 1`, one MPI process,
one OpenMP thread).  Agreement: |mu_LAMMPS - mu_DEM| <= Z (e_1^2 + e_2^2)^(1/2) + MU_TOLERANCE, the same for
phi with PHI_TOLERANCE: the tolerances cover what the two codes do differently on purpose (Gear against
velocity Verlet, affine dilation against the periodic seam taking the height change, the Coulomb cap's
normal force, the contact point's lever arm).  Throughput: particle-steps per second of the whole run for
our DEM (compaction included) and of the production loop for LAMMPS (its log's "Loop time").
"""
from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DECK = ROOT / "examples" / "lammps" / "in.plane_shear"
MAP = ROOT / "examples" / "lammps" / "map.toml"
MAP_2021 = ROOT / "examples" / "lammps" / "map_2021.toml"  # thermo columns f_means[j] (no colname)
Z = 2.0
MU_TOLERANCE = 0.005
PHI_TOLERANCE = 0.001


def lammps_executable():
    """The `lmp` of this Python's environment (the lammps wheel) or of PATH; None when there is none, or
    when it lacks the GRANULAR package."""
    beside = Path(sys.executable).parent / "lmp"
    lmp = str(beside) if beside.exists() else shutil.which("lmp")
    if lmp is None:
        return None
    try:
        help_text = subprocess.run([lmp, "-h"], capture_output=True, text=True, timeout=60).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return lmp if "GRANULAR" in help_text else None


def lammps_version(lmp) -> str:
    """The version line of `lmp -h` (e.g. "29 Sep 2021 - Update 2")."""
    try:
        text = subprocess.run([lmp, "-h"], capture_output=True, text=True, timeout=60).stdout
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    for line in text.splitlines():
        if "Massively Parallel Simulator" in line and " - " in line:
            return line.split(" - ", 1)[1].strip()
    return "unknown"


TSUJI = (1.2728, -4.2783, 11.087, -22.348, 27.467, -18.022, 4.8218)  # LAMMPS pair granular, damping tsuji


def tsuji_input(e: float) -> float:
    """The input of LAMMPS's `damping tsuji` that gives the dashpot of `damping coeff_restitution` at
    restitution e: tsuji's eta_n = a(e_in) (m_ij k)^(1/2) with a(x) = sum_j TSUJI[j] x^j (LAMMPS pair
    granular, after Tsuji et al., Powder Technol. 71, 239 (1992)) equal to 2 alpha(e) (m_ij k)^(1/2), alpha(e)
    = -ln e/(pi^2 + ln^2 e)^(1/2) (rheology.numbers.dissipation_coefficient); the root in (0, 1)."""
    from scipy.optimize import brentq

    from rheology.numbers import dissipation_coefficient

    target = 2.0 * dissipation_coefficient(e)
    return float(brentq(lambda x: sum(c * x**j for j, c in enumerate(TSUJI)) - target, 1e-6, 1.0, xtol=1e-12))


PROBE = ("units lj\ndimension 2\natom_style sphere\nboundary f f p\nregion box block 0 10 0 10 -0.5 0.5\n"
         "create_box 1 box\npair_style granular\n")


def accepts(lmp, lines: str) -> bool:
    """Whether `lmp` runs `lines` after a minimal 2D granular set-up (a probe of a version's commands)."""
    import tempfile

    with tempfile.TemporaryDirectory() as scratch:
        Path(scratch, "in.probe").write_text(PROBE + lines + "\n")
        try:
            probe = subprocess.run([lmp, "-in", "in.probe", "-log", "none", "-screen", "none"], cwd=scratch,
                                   capture_output=True, timeout=60)
        except (OSError, subprocess.SubprocessError):
            return False
    return probe.returncode == 0


def damping_variables(lmp, e=0.5):
    """The -var options that give the deck a damping this `lmp` accepts: none for coeff_restitution (LAMMPS
    2022 and later), `damping tsuji` with tsuji_input(e) before; None when it takes neither."""
    coeff = "pair_coeff * * hooke 1000 0.5 damping {} tangential linear_history 500 0.0 0.5"
    if accepts(lmp, coeff.format("coeff_restitution")):
        return []
    if accepts(lmp, coeff.format("tsuji")):
        return ["-var", "damping", "tsuji", "-var", "e_in", repr(tsuji_input(e))]
    return None


def deck_variables(lmp, e=0.5):
    """All the -var options the example deck needs on this `lmp` (damping_variables, and `colnames no`
    where thermo_modify has no colname), and the map that reads its log; None when it cannot run there."""
    damping = damping_variables(lmp, e)
    if damping is None:
        return None, None
    if accepts(lmp, "thermo_modify colname step Step"):
        return damping, MAP
    return damping + ["-var", "colnames", "no"], MAP_2021


def run_lammps(out, *, I, K, N, strain, seed=0, lmp=None):
    """Run the example deck at (I, C = 0, K) for N grains; returns (row, production throughput, wall s)."""
    sys.path.insert(0, str(ROOT / "examples" / "lammps"))
    from write_grains import data_file, grains

    from cohesive.reduce.reduce import reduce_file
    from cohesive.reduce.reduce_spec import load_spec

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "grains.data").write_text(data_file(*grains(N, seed), f"N = {N}, seed = {seed}"))
    lmp = lmp or lammps_executable()
    damping, deck_map = deck_variables(lmp)
    if damping is None:
        raise RuntimeError(f"LAMMPS {lammps_version(lmp)} ({lmp}) takes neither damping coeff_restitution nor tsuji")
    clock = time.perf_counter()
    subprocess.run([lmp, "-in", str(DECK), "-var", "data", "grains.data", "-var", "I", repr(I), "-var", "K", repr(K),
                    "-var", "strain", repr(strain), *damping, "-log", "log.plane_shear", "-screen", "none"],
                   cwd=out, check=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
    wall = time.perf_counter() - clock
    reduction, record = reduce_file(out / "log.plane_shear", load_spec(deck_map, settings=[f"N={N}"]))
    production = record["file"]["loops"][-1]
    return reduction.row, production["particle_steps_per_s"], wall


def run_dem(out, *, I, K, N, strain, seed=0):
    """Run our DEM at (I, C = 0, K) on one thread; returns (row, throughput, wall s)."""
    import numba

    from dem.inputs import RunInputs
    from dem.run import run_shear

    numba.set_num_threads(1)
    clock = time.perf_counter()
    result = run_shear(RunInputs(I=I, C=0.0, K=K, N=N, strain=strain, seed=seed), out=out)
    wall = time.perf_counter() - clock
    return result.table_row().iloc[0].to_dict(), result.run["steps"] * N / result.run["wall_time_s"], wall


def agreement(ours, theirs, key, tolerance):
    """(difference, allowed, passed) for column `key` of two rows."""
    difference = abs(theirs[key] - ours[key])
    allowed = Z * math.hypot(ours[f"{key}_err"], theirs[f"{key}_err"]) + tolerance
    return difference, allowed, difference <= allowed


def cross_code(out, *, I=0.07, K=1e-3, N=2500, strain=15.0, dem_strain=20.0, seed=0):
    """Both codes at one point; returns a dict of rows, throughputs, wall times and the agreement."""
    out = Path(out)
    lammps_row, lammps_rate, lammps_wall = run_lammps(out / "lammps", I=I, K=K, N=N, strain=strain, seed=seed)
    dem_row, dem_rate, dem_wall = run_dem(out / "dem", I=I, K=K, N=N, strain=dem_strain, seed=seed)
    return {"dem": dem_row, "lammps": lammps_row, "dem_rate": dem_rate, "lammps_rate": lammps_rate,
            "dem_wall": dem_wall, "lammps_wall": lammps_wall,
            "mu": agreement(dem_row, lammps_row, "mu", MU_TOLERANCE),
            "phi": agreement(dem_row, lammps_row, "phi", PHI_TOLERANCE)}


def report(figures) -> str:
    d, l = figures["dem"], figures["lammps"]
    lines = [f"{'':8s} {'mu':>18s} {'phi':>18s} {'I':>8s} {'steady':>7s} {'particle-steps/s':>17s} {'wall s':>7s}"]
    for name, row, rate, wall in (("DEM", d, figures["dem_rate"], figures["dem_wall"]),
                                  ("LAMMPS", l, figures["lammps_rate"], figures["lammps_wall"])):
        lines.append(f"{name:8s} {row['mu']:9.4f} +- {row['mu_err']:.4f} {row['phi']:9.4f} +- {row['phi_err']:.4f} "
                     f"{row['I']:8.4f} {str(bool(row['steady'])):>7s} {rate:17.3g} {wall:7.0f}")
    for key in ("mu", "phi"):
        difference, allowed, passed = figures[key]
        lines.append(f"{key}: |difference| = {difference:.4f}, allowed {allowed:.4f} "
                     f"({Z:g} combined sigma + {MU_TOLERANCE if key == 'mu' else PHI_TOLERANCE:g}): "
                     + ("agree" if passed else "DISAGREE"))
    lines.append("throughput: DEM over its whole run (one thread); LAMMPS over its production loop (one process)")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--I", type=float, default=0.07)
    parser.add_argument("--K", type=float, default=1e-3)
    parser.add_argument("--N", type=int, default=2500)
    parser.add_argument("--strain", type=float, default=15.0, help="LAMMPS production strain (default 15)")
    parser.add_argument("--dem-strain", type=float, default=20.0, help="our DEM's total strain (default 20)")
    parser.add_argument("--out", default="out/cross_code")
    args = parser.parse_args(argv)
    if lammps_executable() is None:
        sys.exit("LAMMPS with the GRANULAR package not found: pip install -e '.[lammps]'")
    figures = cross_code(args.out, I=args.I, K=args.K, N=args.N, strain=args.strain, dem_strain=args.dem_strain)
    print(f"I = {args.I:g}, C = 0, K = {args.K:g}, N = {args.N}")
    print(report(figures))


if __name__ == "__main__":
    main()
