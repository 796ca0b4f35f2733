"""`Law` and `Parameter`: what the registry `rheology.laws.LAWS` knows about each friction law.

A Law wraps a plain law function ``f(I, C, K, *, <extra inputs>, <parameters>)`` with its parameter
defaults (and where each comes from), fitting bounds, its starting guess on a table (lmfit's
``Model.guess()`` habit: the fitter has no branch on a law's name), its analytic derivative dmu/dI at
fixed C and K, the reduced viscosity eta/(d sqrt(rho P)) = mu/I, and where the law is defined
(:attr:`Law.domain`).

:data:`LAWS` is the registry itself: :mod:`rheology.laws` registers the seed's six laws and this project's
extensions in it, and a user adds a law of their own with :func:`register_law`; every command and the
verification iterate over it (``cohesive --law-module FILE.py`` loads such a file first).
"""
from __future__ import annotations

import dataclasses
import inspect
import math
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from .numbers import reduced_viscosity

#: The fewest distinct inertial numbers among the rows with C = 0 for a law's guess to use them.
MIN_GUESS_POINTS = 3


@dataclass(frozen=True)
class Parameter:
    """One constant of a law."""

    name: str
    default: float  # the value used when none is given
    bounds: tuple[float, float]  # allowed range when fitting
    source: str  # where the default comes from: published, recalled, starting value, or a fit


@dataclass(frozen=True)
class Law:
    """A cohesive friction law mu(I, C, K) with its constants.

    Attributes
    ----------
    name : str
        The registry key, e.g. ``"macaulay"``.
    function : callable
        ``f(I, C, K, *, extra inputs, parameters) -> mu``.
    derivative : callable or None
        Same signature, returns dmu/dI at fixed C, K (and phi).
    parameter_specs : tuple of Parameter
        The constants, in the order of the signature.
    extra_inputs : tuple of str
        Inputs that are neither (I, C, K) nor fitted: ``"phi"``, ``"alpha"``.
    equation : str
        The law's equation in plain text.
    citation : str
        Where it comes from (with the seed's ESI equation number).
    dry_guess : callable or None
        ``dry_guess(I, mu, law) -> dict``: starting values of some parameters from the non-cohesive rows
        (C = 0) of a table, used by :meth:`guess`; None keeps the defaults.
    domain : callable or None
        ``domain(I, C, K, *, extra inputs, parameters) -> array of str``: per point, why the law is not
        defined there ('' where it is), e.g. Mandal's I_c >= 1; it must not raise where the law would.
        None: the law is defined wherever it returns a finite mu (:meth:`problems` adds mu <= 0 for all).
    """

    name: str
    function: Callable
    derivative: Callable | None
    parameter_specs: tuple[Parameter, ...]
    extra_inputs: tuple[str, ...] = ()
    equation: str = ""
    citation: str = ""
    dry_guess: Callable | None = dataclasses.field(default=None, compare=False)
    domain: Callable | None = dataclasses.field(default=None, compare=False)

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
        return dataclasses.replace(self, parameter_specs=specs)

    def guess(self, table: pd.DataFrame) -> dict[str, float]:
        """Starting values for a fit to `table`: the defaults, refined by the law's own :attr:`dry_guess`
        on the rows with C = 0 when they hold at least MIN_GUESS_POINTS distinct I.

        Parameters
        ----------
        table : pandas.DataFrame
            Rows with at least the columns ``I``, ``C`` and ``mu``.

        Returns
        -------
        dict
            Parameter name -> starting value, one per parameter of the law.
        """
        start = self.defaults
        if self.dry_guess is None:
            return start
        dry = table[table["C"] == 0]
        if dry["I"].nunique() < MIN_GUESS_POINTS:
            return start
        start.update(self.dry_guess(dry["I"].to_numpy(float), dry["mu"].to_numpy(float), self))
        return start

    def resolve(self, values: Mapping[str, float]) -> dict[str, float]:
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

    def mu(self, I: ArrayLike, C: ArrayLike, K: ArrayLike, **values: float) -> np.ndarray:
        """Friction coefficient mu = tau/P.

        Parameters
        ----------
        I, C, K : array_like
            Inertial number, cohesion number, softness.
        **values : float
            Parameter values and extra inputs overriding the defaults; unknown names raise ValueError.

        Returns
        -------
        numpy.ndarray
            mu(I, C, K).

        Examples
        --------
        >>> from rheology.laws import LAWS
        >>> law = LAWS["rognon"]
        >>> round(float(law.mu(0.1, 10.0, 1e-3, mu_min0=0.26, mu_minC=0.02, b0=1.0, bC=0.0)), 6)
        0.56
        """
        return self.function(I, C, K, **self.resolve(values))

    def dmu_dI(self, I: ArrayLike, C: ArrayLike, K: ArrayLike, **values: float) -> np.ndarray:
        """dmu/dI at fixed C and K (and fixed phi for Gu's law): the slope that decides shear banding."""
        return self.derivative(I, C, K, **self.resolve(values))

    def problems(self, I: ArrayLike, C: ArrayLike, K: ArrayLike, **values: float) -> np.ndarray:
        """Per point, why the law with these values is not a friction law there ('' where it is): its
        own :attr:`domain` (a singularity), else a mu that is not finite or not > 0.

        Parameters
        ----------
        I, C, K : array_like
            Inertial number, cohesion number, softness (broadcast together).
        **values : float
            Parameter values and extra inputs (arrays allowed), as for :meth:`mu`.

        Returns
        -------
        numpy.ndarray
            One str per point.

        Examples
        --------
        >>> from rheology.laws import LAWS
        >>> list(LAWS["roy"].problems([0.1, 0.1], 0.0, [1e-3, 2.0], K_0=1.0))
        ['', 'Roy: K = 2 >= K_0 = 1 (1 - (K/K_0)^(1/2) <= 0)']
        """
        merged = self.resolve(values)
        I, C, K = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (I, C, K)))
        merged = {k: (np.broadcast_to(v, I.shape) if np.ndim(v) else v) for k, v in merged.items()}
        reasons = np.full(I.shape, "", dtype=object)
        if self.domain is not None:
            reasons[...] = np.broadcast_to(np.asarray(self.domain(I, C, K, **merged), dtype=object), I.shape)
        ok = reasons == ""
        if ok.any():
            sub = {k: (v[ok] if np.ndim(v) else v) for k, v in merged.items()}
            with np.errstate(all="ignore"):
                mu = np.asarray(self.function(I[ok], C[ok], K[ok], **sub), dtype=float)
            bad = ~(np.isfinite(mu) & (mu > 0))
            reasons[np.flatnonzero(ok.ravel())[bad]] = [f"{self.name}: mu = {m:.3g} <= 0" if np.isfinite(m)
                                                        else f"{self.name}: mu is not finite" for m in mu[bad]]
        return reasons

    def viscosity(self, I: ArrayLike, C: ArrayLike, K: ArrayLike, **values: float) -> np.ndarray:
        """Reduced effective viscosity eta/(d sqrt(rho P)) = mu/I, since eta = tau/gdot
        (:func:`rheology.numbers.reduced_viscosity`)."""
        return reduced_viscosity(self.mu(I, C, K, **values), I)


#: The registry of friction laws, name -> Law: filled by :mod:`rheology.laws` and :func:`register_law`.
LAWS: dict[str, Law] = {}


def register_law(law: Law, *, replace: bool = False) -> Law:
    """Add `law` to :data:`LAWS`, so that every fit, comparison and command knows it by its name.

    Parameters
    ----------
    law : Law
        A friction law: ``Law(name, function, derivative, parameter_specs, ...)``, whose function takes
        ``(I, C, K, *, <extra inputs>, <parameters>)`` and whose parameters have defaults inside their
        bounds.  ``derivative`` may be None (the continuum then differentiates numerically).
    replace : bool
        Replace a law of the same name instead of refusing.

    Returns
    -------
    Law
        The law, as registered.

    Raises
    ------
    ValueError
        A name already taken (without `replace`) or not an identifier, a default outside its bounds, or a
        function whose signature lacks a parameter or extra input.

    Examples
    --------
    >>> import numpy as np
    >>> def linear(I, C, K, *, mu_0, slope):
    ...     return mu_0 + slope * np.asarray(I)
    >>> law = register_law(Law("linear_doc", linear, None, (Parameter("mu_0", 0.3, (0.0, 2.0), "a guess"),
    ...                                                      Parameter("slope", 1.0, (0.0, 10.0), "a guess"))))
    >>> "linear_doc" in LAWS
    True
    >>> del LAWS["linear_doc"]
    """
    if not isinstance(law, Law):
        raise ValueError(f"register_law: expected a rheology.law_registry.Law, got {type(law).__name__}")
    if not law.name.isidentifier():
        raise ValueError(f"register_law: law name {law.name!r} is not allowed; allowed: a Python identifier")
    if law.name in LAWS and not replace:
        raise ValueError(f"register_law: a law named {law.name!r} is registered already; pass replace=True "
                         f"to replace it")
    if not callable(law.function):
        raise ValueError(f"register_law: the function of law {law.name!r} is not callable")
    if not law.parameter_specs:
        raise ValueError(f"register_law: law {law.name!r} has no parameters")
    for p in law.parameter_specs:
        low, high = p.bounds
        if not (low < high and low <= p.default <= high and math.isfinite(p.default)):
            raise ValueError(f"register_law: {law.name}.{p.name}: default {p.default!r} and bounds {p.bounds} "
                             f"are out of range; allowed: low < high and low <= default <= high")
    try:
        signature = inspect.signature(law.function).parameters
    except (TypeError, ValueError):
        signature = None
    if signature is not None and not any(v.kind is v.VAR_KEYWORD for v in signature.values()):
        missing = [n for n in (*law.extra_inputs, *law.parameters) if n not in signature]
        if missing:
            raise ValueError(f"register_law: the function of law {law.name!r} has no argument(s) {missing}; "
                             f"its signature must be f(I, C, K, *, extra inputs, parameters)")
    LAWS[law.name] = law
    return law
