"""Do the stat errors describe the seed-to-seed scatter?  The replica check behind every model-free test.

Points run with more than one seed give, for a quantity x with block errors e, the differences

    z = (x_1 - x_2)/(e_1^2 + e_2^2)^(1/2)

of the first two seeds; if the block errors are right, z ~ N(0, 1), so n rms(z)^2 ~ chi-square(n).  The
errors are *validated* unless that chi-square is above its 95 % quantile (the replicas scatter more than
the errors say); then the errors are scaled by rms(z) (Birge's ratio) before a model-free quantity (a
slope, figure 1, the softness exponent) is weighted with them.  With no replica, nothing validates the
errors: they are used as they are, and the check says so.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.stats import chi2

from .selection import imposed

LEVEL = 0.95


@dataclass(frozen=True)
class ReplicaCheck:
    """The seed-to-seed scatter of one quantity against its block errors."""

    quantity: str
    n: int  # replicated points
    rms_z: float  # NaN without replicas
    validated: bool  # the errors explain the scatter (chi-square below its 95 % quantile)
    scale: float  # the factor the stat errors are multiplied by: 1 when validated (or no replica), else rms_z

    def describe(self) -> str:
        if self.n == 0:
            return f"no replicated point: the {self.quantity} block errors are used as they are (not validated)"
        verdict = ("validated: the block errors are used as they are" if self.validated else
                   f"not validated: the block errors are scaled by {self.scale:.2g}")
        return f"rms z of {self.quantity} between seeds {self.rms_z:.2f} over {self.n} replicated points ({verdict})"


def replica_differences(table: pd.DataFrame, quantity: str = "mu") -> np.ndarray:
    """z of the first two seeds at every imposed (I, C, K) run more than once (rows as given)."""
    if "seed" not in table.columns or f"{quantity}_err" not in table.columns:
        return np.array([])
    keys = pd.DataFrame({"I": imposed(table, "I"), "C": imposed(table, "C"), "K": imposed(table, "K"),
                         "seed": table["seed"].to_numpy(), "x": table[quantity].to_numpy(float),
                         "e": table[f"{quantity}_err"].to_numpy(float)})
    out = []
    for _, group in keys.groupby(["I", "C", "K"]):
        group = group.drop_duplicates("seed").sort_values("seed")
        if len(group) < 2:
            continue
        a, b = group.iloc[0], group.iloc[1]
        e = float(np.hypot(a.e, b.e))
        if e > 0:
            out.append((a.x - b.x) / e)
    return np.asarray(out, dtype=float)


def replica_check(table: pd.DataFrame, quantity: str = "mu", *, level: float = LEVEL) -> ReplicaCheck:
    """The :class:`ReplicaCheck` of `quantity` (its column and `<quantity>_err`) on the rows of `table`."""
    z = replica_differences(table, quantity)
    if z.size == 0:
        return ReplicaCheck(quantity, 0, float("nan"), False, 1.0)
    rms = float(np.sqrt(np.mean(z**2)))
    validated = bool(z.size * rms**2 <= chi2.ppf(level, z.size))
    return ReplicaCheck(quantity, int(z.size), rms, validated, 1.0 if validated else rms)


__all__ = ["ReplicaCheck", "replica_check", "replica_differences"]
