"""Writes the synthetic LAMMPS outputs of tests/test_reduce_decks.py (run from anywhere; deterministic).

Each series is a steady plane shear: P = 1 + noise, tau = mu P + noise, H = 100 + noise, AR(1) noise of
the stated correlation, so mu and the shear rate are known exactly.  The logs copy the layout of LAMMPS
29 Sep 2021 (Debian's `lammps`): a command echoed as read, then again after variable substitution; no
command line; thermo sections ended by "Loop time".

- log.comments: variables with trailing comments, `index` and `equal` styles, two runs (0 settling,
  1 production), fix deform erate ${gd} from an index variable; thermo every 2000 steps is sparse (50
  samples) and the run also writes the dense shear.avetime (fix ave/time), the same production stage;
- log.cmdvar: gd and kn given on the command line (-var gd 0.04 -var kn 2000): gd is never defined in
  the deck, kn's `index` line (1000) is overridden; both are found where LAMMPS substituted them;
- rate_a/b/c.avetime + manifest.csv: three fix ave/time files at different shear rates (no variables),
  their conditions in the manifest.
"""
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
MU = 0.35


def ar1(rng, n, phi, sigma):
    x = np.empty(n)
    x[0] = rng.normal(0, sigma)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + rng.normal(0, sigma * np.sqrt(1 - phi**2))
    return x


def series(seed, n, phi, phi_H=None):
    rng = np.random.default_rng(seed)
    P = 1.0 + ar1(rng, n, phi, 0.03)
    tau = MU * P + ar1(rng, n, phi, 0.01)
    H = 100.0 + ar1(rng, n, phi if phi_H is None else phi_H, 0.5)
    return P, tau, H


def loop(steps, atoms=10000):
    return f"Loop time of 12.5 on 1 procs for {steps} steps with {atoms} atoms\n\nPerformance: 1 tau/day\n"


def thermo(steps, dt, gd, P, tau, H, start=0):
    lines = ["Per MPI rank memory allocation (min/avg/max) = 7.1 | 7.1 | 7.1 Mbytes\n", "Step Time Pxx Pyy Pxy Ly \n"]
    for i, (p, t, h) in enumerate(zip(P, tau, H)):
        step = start + i * steps
        lines.append(f"{step:>10d} {step * dt:12.6g} {p:12.8g} {p:12.8g} {-t:12.8g} {h:12.8g} \n")
    return "".join(lines)


def deck_log(header, runs, name):
    text = "LAMMPS (29 Sep 2021 - Update 2)\nOMP_NUM_THREADS environment is not set. Defaulting to 1 thread.\n"
    text += header
    for block in runs:
        text += block
    (HERE / name).write_text(text)


def ave_time(name, dt, every, P, tau, start=0):
    lines = ["# Time-averaged data for fix means\n", "# TimeStep v_Pyy v_Pxy\n"]
    for i, (p, t) in enumerate(zip(P, tau)):
        lines.append(f"{start + i * every} {p:.8g} {-t:.8g}\n")
    (HERE / name).write_text("".join(lines))


def main():
    dt, gd = 0.002, 0.05
    # log.comments: thermo every 2000 steps = 0.2 strain: 50 samples over 10 strain of production
    P, tau, H = series(1, 50, 0.5, phi_H=0.95)  # H slower than tau, as in a pressure-controlled cell
    settle = series(2, 10, 0.8)
    header = ("variable    kn equal 1000.0 # normal stiffness, K = 1e-3\n"
              "variable    gd index 0.05   # shear rate = I at P0 = 1\n"
              "variable    P0 equal 1.0\n"
              "units       lj\ndimension   2\natom_style  sphere\n"
              "pair_coeff  * * hooke ${kn} 0.41139535 tangential linear_history 500 0.0 0.5 damping tsuji\n"
              "pair_coeff  * * hooke 1000 0.41139535 tangential linear_history 500 0.0 0.5 damping tsuji\n"
              "fix         3 all deform 1 xy erate ${gd} remap v flip yes\n"
              "fix         3 all deform 1 xy erate 0.05 remap v flip yes\n"
              "fix         means all ave/time 10 20 200 v_Pyy v_Pxy file shear.avetime # dense series\n"
              "thermo      2000\n")
    run0 = "run 20000\n" + thermo(2000, dt, gd, *settle) + loop(20000)
    run1 = "run 100000\n" + thermo(2000, dt, gd, P, tau, H, start=20000) + loop(100000)
    deck_log(header, [run0, run1], "log.comments")
    # its dense fix ave/time file: every 200 steps = 0.02 strain over the same 10 strain
    Pd, taud, _ = series(3, 500, 0.8)
    ave_time("shear.avetime", dt, 200, Pd, taud, start=20200)
    # log.cmdvar: -var gd 0.04 -var kn 2000
    P, tau, H = series(4, 600, 0.5)
    header = ("variable    kn index 1000   # overridden on the command line\n"
              "units       lj\ndimension   2\natom_style  sphere\n"
              "pair_coeff  * * hooke ${kn} 0.41139535 tangential linear_history $(0.5*v_kn) 0.0 0.5 damping tsuji\n"
              "pair_coeff  * * hooke 2000 0.41139535 tangential linear_history $(0.5*v_kn) 0.0 0.5 damping tsuji\n"
              "pair_coeff  * * hooke 2000 0.41139535 tangential linear_history 1000 0.0 0.5 damping tsuji\n"
              "fix         3 all deform 1 xy erate ${gd} remap v flip yes\n"
              "fix         3 all deform 1 xy erate 0.04 remap v flip yes\n"
              "thermo      250\n")
    deck_log(header, ["run 150000\n" + thermo(250, dt, 0.04, P, tau, H) + loop(150000)], "log.cmdvar")
    # three fix ave/time files at different shear rates, one manifest
    rows = ["file,shear_rate,pressure,k\n"]
    for name, rate, seed in (("rate_a", 0.02, 5), ("rate_b", 0.05, 6), ("rate_c", 0.1, 8)):
        every = 100  # steps between samples: strain per sample = rate * 100 dt
        n = int(round(12.0 / (rate * every * dt)))
        P, tau, _ = series(seed, n, 0.5)
        ave_time(f"{name}.avetime", dt, every, P, tau)
        rows.append(f"{name}.avetime,{rate},1.0,1000\n")
    (HERE / "manifest.csv").write_text("".join(rows))


if __name__ == "__main__":
    main()
