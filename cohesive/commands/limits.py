"""The limits the command line documents for the continuum and fitting commands, checked before any work,
with the one-line message of rheology.domain (option, value, allowed range)."""
from __future__ import annotations

import math

from cohesive.errors import UsageError
from continuum.steady import MAX_ELEMENTS
from rheology.domain import DataError
from rheology.law_registry import Law

MIN_CELL_ELEMENTS = 8  # continuum.cell.PeriodicCell needs at least this many
ELEMENTS_PER_LENGTH = 5  # continuum.steady.mesh_spacing_bound: h <= l/5 at the very least
EXTRA_INPUT_RANGES = {"phi": (0.0, 1.0, "(0, 1)"), "alpha": (0.0, 1.0, "(0, 1]")}


def _range(lo, hi) -> str:
    return f"[{lo:g}, {hi:g}]"


def check_law_values(law: Law, values: dict, option="--set") -> None:
    """Each given parameter within its registry bounds (rheology.law_registry.Parameter.bounds), each extra
    input (phi, alpha) within its physical range; unknown names are left to Law.resolve.

    Parameters
    ----------
    law : rheology.law_registry.Law
        The law whose bounds apply.
    values : dict
        ``name -> float``: law parameters and extra inputs (phi in (0, 1), alpha in (0, 1]).
    option : str
        The option (or file) named in the message.

    Raises
    ------
    UsageError
        A value that is not finite or out of its range.
    """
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


def check_fit_record(law: Law, params: dict, source: str) -> dict:
    """The parameters of a fit file: every parameter of `law` given, each a finite number within the law's
    bounds, none unknown.  A missing one is never filled with the law's default (a fitted I_1 = 0.030 must
    not become the default 0.1008).

    Parameters
    ----------
    law : rheology.law_registry.Law
        The fit's law.
    params : dict
        The fit file's ``params``.
    source : str
        The file, as the message starts, e.g. ``"--params fit.json:"``.

    Returns
    -------
    dict
        ``name -> float``, every parameter of `law`.

    Raises
    ------
    rheology.domain.DataError
        A missing or unknown parameter, a value that is not a number, not finite or out of the law's bounds
        (bad data: the command line exits 1).
    """
    missing = [name for name in law.parameters if name not in params]
    if missing:
        raise DataError(f"{source} the fit of law '{law.name}' has no value of {', '.join(missing)}; a fit file "
                         f"must hold every parameter of its law: {', '.join(law.parameters)}")
    unknown = [name for name in params if name not in law.parameters]
    if unknown:
        raise DataError(f"{source} {', '.join(unknown)} is not a parameter of law '{law.name}'; allowed: "
                         f"{', '.join(law.parameters)}")
    values = {}
    for name, value in params.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise DataError(f"{source} {name} = {value!r} is not a number")
        values[name] = float(value)
    try:
        check_law_values(law, values, option=source)
    except UsageError as exc:  # a value out of the law's bounds: the file's content, not an option
        raise DataError(str(exc)) from None
    return values


def check_numbers(C, K) -> None:
    """C >= 0 and K > 0, finite.

    Parameters
    ----------
    C : float
        The cohesion number (``--C``).
    K : float
        The softness (``--K``).

    Raises
    ------
    UsageError
        Either is out of its range.
    """
    if not (math.isfinite(C) and C >= 0):
        raise UsageError(f"--C = {C} is out of range; allowed: --C >= 0")
    if not (math.isfinite(K) and K > 0):
        raise UsageError(f"--K = {K} is out of range; allowed: --K > 0")


def check_mesh(L, l, elements=None) -> None:
    """A period and regularisation length the mesh can resolve (L <= MAX_ELEMENTS l/5: five elements per
    l at most MAX_ELEMENTS elements), and a given element count within [8, MAX_ELEMENTS].

    Parameters
    ----------
    L : float
        The cell period ``--L``, in grain diameters (> 0).
    l : float
        The regularisation length ``--l``, in grain diameters (> 0).
    elements : int, optional
        The ``--elements`` count, if given.

    Raises
    ------
    UsageError
        A value out of its range.
    """
    for option, value in (("--L", L), ("--l", l)):
        if not (math.isfinite(value) and value > 0):
            raise UsageError(f"{option} = {value} is out of range; allowed: {option} > 0")
    longest = MAX_ELEMENTS * l / ELEMENTS_PER_LENGTH
    if L > longest:
        raise UsageError(f"--L = {L:g} is out of range for --l = {l:g}; allowed: L <= {longest:g} "
                         f"({MAX_ELEMENTS} elements of l/{ELEMENTS_PER_LENGTH} at most)")
    if elements is not None and not MIN_CELL_ELEMENTS <= elements <= MAX_ELEMENTS:
        raise UsageError(f"--elements = {elements} is out of range; allowed: {MIN_CELL_ELEMENTS} to {MAX_ELEMENTS}")
