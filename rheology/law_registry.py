"""`Law` and `Parameter`: what the registry `rheology.laws.LAWS` knows about each friction law.

A Law wraps a plain law function ``f(I, C, K, *, <extra inputs>, <parameters>)`` with its parameter
defaults (and where each comes from), fitting bounds, its analytic derivative dmu/dI at fixed C and K,
and the reduced viscosity eta/(d sqrt(rho P)) = mu/I.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class Parameter:
    """One constant of a law."""

    name: str
    default: float  # the value used when none is given
    bounds: tuple[float, float]  # allowed range when fitting
    source: str  # where the default comes from: published, recalled, starting value, or a fit


@dataclass(frozen=True)
class Law:
    """A cohesive friction law mu(I, C, K) with its constants."""

    name: str
    function: Callable  # f(I, C, K, *, extra inputs, parameters) -> mu
    derivative: Callable  # same signature -> dmu/dI at fixed C, K (and phi)
    parameter_specs: tuple[Parameter, ...]
    extra_inputs: tuple[str, ...]  # inputs that are neither (I, C, K) nor fitted: "phi", "alpha"
    equation: str
    citation: str

    @property
    def parameters(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameter_specs)

    @property
    def defaults(self) -> dict[str, float]:
        return {p.name: p.default for p in self.parameter_specs}

    @property
    def bounds(self) -> dict[str, tuple[float, float]]:
        return {p.name: p.bounds for p in self.parameter_specs}

    @property
    def sources(self) -> dict[str, str]:
        return {p.name: p.source for p in self.parameter_specs}

    def with_defaults(self, values: dict[str, float], source: str) -> "Law":
        """A copy of this law whose defaults are `values` (e.g. a fit), each labelled with `source`."""
        unknown = sorted(set(values) - set(self.parameters))
        if unknown:
            raise ValueError(f"unknown parameter(s) {unknown} for law '{self.name}'; allowed: {list(self.parameters)}")
        specs = tuple(
            Parameter(p.name, float(values[p.name]), p.bounds, source) if p.name in values else p
            for p in self.parameter_specs
        )
        return Law(self.name, self.function, self.derivative, specs, self.extra_inputs, self.equation,
                   self.citation)

    def resolve(self, values: dict) -> dict:
        """Merge `values` (parameters and extra inputs) with the defaults; unknown names raise."""
        allowed = set(self.parameters) | set(self.extra_inputs)
        unknown = sorted(set(values) - allowed)
        if unknown:
            raise ValueError(
                f"unknown parameter(s) {unknown} for law '{self.name}'; allowed: {sorted(allowed)}"
            )
        merged = self.defaults
        merged.update(values)
        for name in self.extra_inputs:
            if name not in merged or merged[name] is None:
                raise ValueError(
                    f"law '{self.name}' needs the input '{name}'"
                    + (" (solid fraction, in (0, 1))" if name == "phi" else "")
                    + (" (dissipation coefficient alpha(e), in (0, 1])" if name == "alpha" else "")
                )
        return merged

    def mu(self, I, C, K, **values):
        """Friction coefficient mu = tau/P."""
        return self.function(I, C, K, **self.resolve(values))

    def dmu_dI(self, I, C, K, **values):
        """dmu/dI at fixed C and K (and fixed phi for Gu's law): the slope that decides shear banding."""
        return self.derivative(I, C, K, **self.resolve(values))

    def viscosity(self, I, C, K, **values):
        """Reduced effective viscosity eta/(d sqrt(rho P)) = mu/I, since eta = tau/gdot."""
        return self.mu(I, C, K, **values) / np.asarray(I, dtype=float)
