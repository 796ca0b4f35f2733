"""Synthetic tables made from one law plus Gaussian noise: for tests, examples and the placeholder dataset.

Nothing made here is DEM data, and the tables say so in their `source` column.
"""
from __future__ import annotations

import itertools

import numpy as np
import pandas as pd

from .domain import check_nonnegative
from .fit import get_law
from .numbers import dissipation_coefficient


def synthetic_solid_fraction(I, C) -> np.ndarray:
    """A made-up, smooth solid fraction phi = 0.81 - 0.3 I - 0.002 C, clipped to [0.5, 0.85].

    Shaped like 2D DEM dilatancy (da Cruz et al. 2005, recalled), only so that Gu's law has a phi input.
    """
    return np.clip(0.81 - 0.3 * np.asarray(I) - 0.002 * np.asarray(C), 0.5, 0.85)


def synthetic_table(name: str, params: dict | None = None, *, I, C, K, noise: float = 0.01, floor: float = 0.0,
                    e: float = 0.5, seed: int = 0) -> pd.DataFrame:
    """A table on the grid I x C x K with mu = law(I, C, K) (1 + (noise^2 + floor^2)^(1/2) N(0, 1)) and
    mu_err = noise abs(mu): `floor` is a relative scatter the error bars do not report (a systematic floor).

    `params` overrides the law's defaults; `noise` is relative.  The table carries phi (from
    :func:`synthetic_solid_fraction`), e, and a column source = 'synthetic:<law>'.
    """
    law = get_law(name)
    check_nonnegative("noise", noise)
    check_nonnegative("floor", floor)
    rows = np.array(list(itertools.product(np.atleast_1d(I), np.atleast_1d(C), np.atleast_1d(K))), float)
    table = pd.DataFrame(rows, columns=["I", "C", "K"])
    table["phi"] = synthetic_solid_fraction(table["I"], table["C"])
    table["e"] = e

    table["alpha"] = dissipation_coefficient(e)
    values = dict(params or {})
    extra = {k: table[k].to_numpy() for k in law.extra_inputs}
    exact = law.mu(table["I"].to_numpy(), table["C"].to_numpy(), table["K"].to_numpy(), **extra, **values)
    rng = np.random.default_rng(seed)
    table["mu"] = exact * (1.0 + np.hypot(noise, floor) * rng.standard_normal(len(table)))
    if noise > 0:
        table["mu_err"] = noise * np.abs(exact)
    table["source"] = f"synthetic:{name}"
    return table
