"""The gate a State passes before a kernel sees it when it comes from outside (a checkpoint on disk).

:func:`check_state` checks what the kernels take for granted and never test: the shapes of all arrays
against N grains and P listed pairs, the pair indices (in [0, N), pair_i < pair_j, sorted and unique by
pair_i N + pair_j, the CSR offsets pair_first and partner_first consistent with them), 0/1 flags, and
finite values with positive sizes, masses and time step, and a cell whose solid fraction lies in
[MIN_SOLID_FRACTION, 1] with sides of at least the largest grain (a width or height of 1e9 would make the cell
list ask for more memory than any machine has).  A failure raises ValueError naming the field.
"""
from __future__ import annotations

import numpy as np

from .state import GEAR_ORDER, State

_POSITIVE = ("dt", "width", "height", "build_height")
MIN_SOLID_FRACTION = 0.01  # far below any packing a run makes (placement: about 0.6; sheared: 0.7-0.85)
_FINITE = ("time", "strain", "height_rate", "shift", "pressure", "build_shift", "seam_momentum")


def _shape(name, array, shape):
    if array.shape != shape:
        raise ValueError(f"state field {name} has shape {list(array.shape)}; expected {list(shape)}")


def _offsets(name, offsets, keys, n):
    """offsets (n+1,) must be the CSR start of each value 0..n-1 in the sorted `keys`."""
    expected = np.searchsorted(keys, np.arange(n + 1), side="left")
    if not np.array_equal(offsets, expected):
        bad = int(np.flatnonzero(offsets != expected)[0])
        raise ValueError(f"state field {name}[{bad}] = {offsets[bad]} is inconsistent with the pair list "
                         f"(expected {expected[bad]})")


def check_state(state: State) -> None:
    """Raise ValueError unless `state` is a consistent plane-shear state (see the module docstring).

    Parameters
    ----------
    state : State
        The state to check (a checkpoint's, or a user's).

    Raises
    ------
    ValueError
        The first inconsistency found, naming the field.
    """
    n, p = state.diameter.size, state.pair_i.size
    if n < 1 or state.diameter.ndim != 1:
        raise ValueError(f"state field diameter has shape {list(state.diameter.shape)}; expected [N] with N >= 1")
    for name, shape in (("mass", (n,)), ("inertia", (n,)), ("gear_pos", (n, GEAR_ORDER, 2)),
                        ("gear_rot", (n, GEAR_ORDER)), ("build_position", (n, 2)), ("stress", (2, 2)),
                        ("pair_j", (p,)), ("pair_history", (p,)), ("pair_touching", (p,)),
                        ("partner_pairs", (p,)), ("pair_first", (n + 1,)), ("partner_first", (n + 1,)),
                        ("pair_i", (p,))):
        _shape(name, getattr(state, name), shape)
    for name in ("diameter", "mass", "inertia", "gear_pos", "gear_rot", "build_position", "stress",
                 "pair_history", *_FINITE, *_POSITIVE):
        value = np.asarray(getattr(state, name))
        if not np.isfinite(value).all():
            raise ValueError(f"state field {name} holds a non-finite value (NaN or inf)")
    for name in ("diameter", "mass", "inertia", *_POSITIVE):
        value = np.asarray(getattr(state, name))
        if (value <= 0).any():
            raise ValueError(f"state field {name} = {value.min():g} is out of range; allowed: {name} > 0")
    for name in ("step", "rebuilds", "lost_contacts", "crossings"):
        if getattr(state, name) < 0:
            raise ValueError(f"state field {name} = {getattr(state, name)} is out of range; allowed: >= 0")
    _check_cell(state)
    pi, pj = state.pair_i.astype(np.int64), state.pair_j.astype(np.int64)
    if p:
        for name, index in (("pair_i", pi), ("pair_j", pj)):
            if index.min() < 0 or index.max() >= n:
                bad = index[(index < 0) | (index >= n)][0]
                raise ValueError(f"state field {name} holds grain {bad}; allowed: 0 to N - 1 = {n - 1}")
        if (pi >= pj).any():
            raise ValueError("state field pair_i is not below pair_j in every pair")
        if (np.diff(pi * n + pj) <= 0).any():
            raise ValueError("state fields pair_i, pair_j are not sorted and unique by pair_i N + pair_j")
        if not np.isin(state.pair_touching, (0, 1, 2)).all():
            raise ValueError("state field pair_touching holds values other than 0, 1 and 2 (apart, touching, "
                             "bridged)")
        partners = state.partner_pairs
        if partners.min() < 0 or partners.max() >= p:
            raise ValueError(f"state field partner_pairs holds a pair outside 0 to P - 1 = {p - 1}")
        if not np.array_equal(pj[partners], np.sort(pj)):
            raise ValueError("state field partner_pairs does not list the pairs of each pair_j in order")
    _offsets("pair_first", state.pair_first, pi, n)
    _offsets("partner_first", state.partner_first, np.sort(pj), n)


def _check_cell(state: State) -> None:
    """The cell holds its grains: solid fraction sum(pi d_i^2/4)/(W H) in [MIN_SOLID_FRACTION, 1], sides
    at least the largest diameter."""
    largest = float(state.diameter.max())
    for name in ("width", "height", "build_height"):
        side = float(getattr(state, name))
        if side < largest:
            raise ValueError(f"state field {name} = {side:g} is out of range; allowed: at least the largest "
                             f"diameter {largest:g}")
    fraction = float(np.sum(np.pi * state.diameter**2 / 4) / (state.width * state.height))
    if not MIN_SOLID_FRACTION <= fraction <= 1.0:
        raise ValueError(f"state fields width = {state.width:g}, height = {state.height:g} give a solid fraction "
                         f"of {fraction:.3g} for its {state.diameter.size} grains; allowed: {MIN_SOLID_FRACTION:g} "
                         f"to 1")
