"""Input checks shared by the whole toolkit: a bad value raises ValueError naming the parameter,
the value and the allowed domain.  Nothing here returns NaN or falls back silently."""
from __future__ import annotations

import numpy as np


class DataError(ValueError):
    """Data that cannot be used: a table, a time series or a fit file whose content is wrong (as opposed to
    a bad argument).  A ValueError, so callers that catch ValueError keep working; the command line exits
    with status 1 for it and 2 for bad usage (cohesive.cli.EXIT_STATUS)."""


def _as_array(name, value):
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}") from exc
    if np.isnan(arr).any():
        raise ValueError(f"{name} contains NaN; allowed: finite numbers")
    return arr


def _first_bad(arr, bad):
    return arr[bad].flat[0] if arr.ndim else float(arr)


def check_finite(name: str, value) -> np.ndarray:
    """The value as a float array; raise ValueError naming `name` unless every value is finite."""
    arr = _as_array(name, value)
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} = {_first_bad(arr, ~np.isfinite(arr))} is not finite")
    return arr


def check_positive(name: str, value) -> np.ndarray:
    """Raise unless every value is finite and > 0."""
    arr = check_finite(name, value)
    bad = arr <= 0
    if bad.any():
        raise ValueError(f"{name} = {_first_bad(arr, bad)} is out of range; allowed: {name} > 0")
    return arr


def check_nonnegative(name: str, value) -> np.ndarray:
    """Raise unless every value is finite and >= 0."""
    arr = check_finite(name, value)
    bad = arr < 0
    if bad.any():
        raise ValueError(f"{name} = {_first_bad(arr, bad)} is out of range; allowed: {name} >= 0")
    return arr


def check_in_interval(name: str, value, low: float, high: float, *, low_open: bool = False,
                      high_open: bool = False) -> np.ndarray:
    """Raise unless every value lies in the interval (low, high) with the given open/closed ends."""
    arr = check_finite(name, value)
    below = arr <= low if low_open else arr < low
    above = arr >= high if high_open else arr > high
    bad = below | above
    if bad.any():
        lb = "(" if low_open else "["
        hb = ")" if high_open else "]"
        raise ValueError(
            f"{name} = {_first_bad(arr, bad)} is out of range; allowed: {name} in {lb}{low}, {high}{hb}"
        )
    return arr
