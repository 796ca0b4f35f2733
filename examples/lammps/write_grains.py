"""The initial grains of a `cohesive shear` run as a LAMMPS data file, so that LAMMPS starts where our DEM does.

    python examples/lammps/write_grains.py --N 2500 --seed 0 --out grains.data

The diameters and positions are those of :func:`dem.plane_shear.prepare` for the same N, seed and
polydispersity (dem.placement: a jittered triangular lattice at solid fraction ~0.5, no contact), in a
triclinic cell sqrt(N) d wide (atom_style sphere; 2D, z = 0).  Masses are set by the deck
(`set ... density/disc 1`: m = rho pi d^2/4 per unit height, this project's cylinders of height d).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from dem.params import ShearParams
from dem.placement import lattice_placement, random_diameters


def grains(N, seed=0, polydispersity=0.2):
    """(diameter, position, width, height) of our DEM's initial state for N grains and `seed`."""
    params = ShearParams.from_numbers(0.07, 0.0, 1e-3, N=N, seed=seed, polydispersity=polydispersity)
    rng = np.random.default_rng(params.seed)  # the same draws, in the same order, as dem.plane_shear.prepare
    diameter = random_diameters(rng, params.n_grains, params.polydispersity)
    position, height = lattice_placement(rng, diameter, params.width)
    return diameter, position, params.width, height


def data_file(diameter, position, width, height, note="") -> str:
    """LAMMPS data file text (atom_style sphere: id type diameter density x y z)."""
    lines = [f"2D disks for plane shear{': ' + note if note else ''}", "", f"{diameter.size} atoms", "1 atom types", "",
             f"0 {width:.12g} xlo xhi", f"0 {height:.12g} ylo yhi", "-0.5 0.5 zlo zhi", "0 0 0 xy xz yz", "",
             "Atoms # sphere", ""]
    lines += [f"{i + 1} 1 {d:.12g} 1 {x:.12g} {y:.12g} 0" for i, (d, (x, y)) in enumerate(zip(diameter, position))]
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--N", type=int, default=2500, help="number of grains (default 2500)")
    parser.add_argument("--seed", type=int, default=0, help="placement seed, as `cohesive shear --seed` (default 0)")
    parser.add_argument("--polydispersity", type=float, default=0.2,
                        help="diameters uniform in [1-p, 1+p] (default 0.2)")
    parser.add_argument("--out", default="grains.data", help="data file to write (default grains.data)")
    args = parser.parse_args(argv)
    diameter, position, width, height = grains(args.N, args.seed, args.polydispersity)
    Path(args.out).write_text(data_file(diameter, position, width, height,
                                        f"N = {args.N}, seed = {args.seed}, polydispersity = {args.polydispersity}"))
    print(f"wrote {args.out}: {args.N} grains in a {width:.4g} x {height:.4g} cell")


if __name__ == "__main__":
    main()
