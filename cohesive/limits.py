"""The limits the command line documents for the continuum and fitting commands, checked before any work,
with the one-line message of rheology.domain (option, value, allowed range)."""
from __future__ import annotations

import math

from continuum.steady import MAX_ELEMENTS
from rheology.law_registry import Law

from .cli import UsageError

MIN_CELL_ELEMENTS = 8  # continuum.cell.PeriodicCell needs at least this many
ELEMENTS_PER_LENGTH = 5  # continuum.steady.mesh_spacing_bound: h <= l/5 at the very least
EXTRA_INPUT_RANGES = {"phi": (0.0, 1.0, "(0, 1)"), "alpha": (0.0, 1.0, "(0, 1]")}


def _range(lo, hi) -> str:
    return f"[{lo:g}, {hi:g}]"


def check_law_values(law: Law, values: dict, option="--set") -> None:
    """Each given parameter within its registry bounds (rheology.law_registry.Parameter.bounds), each extra
    input (phi, alpha) within its physical range; unknown names are left to Law.resolve."""
    bounds = law.bounds
    for name, value in values.items():
        if not math.isfinite(value):
            raise UsageError(f"{option} {name} = {value} is not finite")
        if name in bounds:
            lo, hi = bounds[name]
            if not lo <= value <= hi:
                raise UsageError(f"{option} {name} = {value:g} is out of range; allowed: {name} in "
                                 f"{_range(lo, hi)} (the bounds of law '{law.name}')")
        elif name in EXTRA_INPUT_RANGES:
            lo, hi, shown = EXTRA_INPUT_RANGES[name]
            if not (lo < value < hi or (name == "alpha" and value == hi)):
                raise UsageError(f"{option} {name} = {value:g} is out of range; allowed: {name} in {shown}")


def check_numbers(C, K) -> None:
    """C >= 0 and K > 0, finite."""
    if not (math.isfinite(C) and C >= 0):
        raise UsageError(f"--C = {C} is out of range; allowed: --C >= 0")
    if not (math.isfinite(K) and K > 0):
        raise UsageError(f"--K = {K} is out of range; allowed: --K > 0")


def check_mesh(L, l, elements=None) -> None:
    """A period and regularisation length the mesh can resolve (L <= MAX_ELEMENTS l/5: five elements per
    l at most MAX_ELEMENTS elements), and a given element count within [8, MAX_ELEMENTS]."""
    for option, value in (("--L", L), ("--l", l)):
        if not (math.isfinite(value) and value > 0):
            raise UsageError(f"{option} = {value} is out of range; allowed: {option} > 0")
    longest = MAX_ELEMENTS * l / ELEMENTS_PER_LENGTH
    if L > longest:
        raise UsageError(f"--L = {L:g} is out of range for --l = {l:g}; allowed: L <= {longest:g} "
                         f"({MAX_ELEMENTS} elements of l/{ELEMENTS_PER_LENGTH} at most)")
    if elements is not None and not MIN_CELL_ELEMENTS <= elements <= MAX_ELEMENTS:
        raise UsageError(f"--elements = {elements} is out of range; allowed: {MIN_CELL_ELEMENTS} to {MAX_ELEMENTS}")
