"""One continuum prediction of plane shear from a friction law: what `cohesive predict` computes and prints.

    from rheology.laws import LAWS
    from continuum.prediction import predict

    p = predict(LAWS["macaulay"], I=0.01, C=20, K=1e-3, L=100)
    print(p.summary())              # stability, the equal-area rule, the steady state, the viscosity
    p.to_dict()                     # plain data (what `cohesive predict --json` prints)

The law is taken at fixed C and K (:func:`continuum.flow_curve_from_law`); the linear stability of the
homogeneous flow (:mod:`continuum.stability`), the equal-area stress and its lever rule
(:mod:`continuum.selection`), and the steady profile of the Lees-Edwards cell of period L
(:func:`continuum.solve_steady`, optionally the start-up transient :func:`continuum.solve_transient`) are
gathered in a :class:`Prediction`, with the cell's effective viscosity eta/(d (rho P)^(1/2)) = mu/I
(:func:`rheology.numbers.reduced_viscosity`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Mapping

from rheology.law_registry import Law
from rheology.numbers import reduced_viscosity

from .flow_curve import DEFAULT_I_FLOOR, FlowCurve, flow_curve_from_law
from .profile import ShearProfile
from .selection import Binodal, equal_area_stress, lever_rule_delta_v
from .stability import instability_drive
from .steady import DEFAULT_LENGTH, SteadyState, element_count, solve_steady
from .transient import TransientRun, solve_transient

if TYPE_CHECKING:  # pragma: no cover
    from rheology.fit import FitResult

__all__ = ["Prediction", "predict"]


@dataclass
class Prediction:
    """A steady continuum prediction at one (I, C, K) and what led to it.

    Attributes
    ----------
    law : Law
        The friction law.
    values : dict
        Its parameters and extra inputs, defaults filled in (:meth:`Law.resolve`).
    I, C, K : float
        Imposed mean inertial number, cohesion number and softness.
    L, l : float
        Cell period (= the DEM cell height H) and regularisation length, in d.
    elements : int
        P1 elements over the period.
    flow : FlowCurve
        mu_loc(I) at (C, K).
    state : SteadyState
        The converged steady state (its ``profile`` holds v(y), I(y), mu, Delta v and the bands).
    binodal : Binodal or None
        The equal-area prediction; None where the rule does not apply (`no_binodal` says why).
    no_binodal : str
        Why there is no binodal ("" when there is one).
    transient : TransientRun or None
        The start-up from noise, when asked for.
    wall_time_s : float
        Time the solves took.
    """

    law: Law
    values: dict
    I: float
    C: float
    K: float
    L: float
    l: float
    elements: int
    flow: FlowCurve
    state: SteadyState
    binodal: Binodal | None
    no_binodal: str = ""
    transient: TransientRun | None = None
    wall_time_s: float = 0.0
    options: dict = field(default_factory=dict)

    @property
    def profile(self) -> ShearProfile:
        """The steady :class:`~continuum.profile.ShearProfile`."""
        return self.state.profile

    @property
    def mu_loc(self) -> float:
        """mu_loc(I) of homogeneous flow at the imposed I."""
        return float(self.flow.mu(self.I))

    @property
    def eta_reduced(self) -> float:
        """The cell's effective reduced viscosity mu/I_mean = eta/(d (rho P)^(1/2)), mu the selected stress."""
        return float(reduced_viscosity(self.profile.mu, self.I))

    @property
    def eta_reduced_homogeneous(self) -> float:
        """The reduced viscosity of homogeneous flow, mu_loc(I)/I, the law's own."""
        return float(reduced_viscosity(self.mu_loc, self.I))

    @property
    def lever_rule_delta_v(self) -> float | None:
        """Delta v of sharp bands by the lever rule, where I lies between the plateaus; else None."""
        b = self.binodal
        if b is None or not b.I_lo < self.I < b.I_hi:
            return None
        return float(lever_rule_delta_v(self.I, b.I_lo, b.I_hi))

    def to_dict(self) -> dict:
        """Plain data: inputs, stability, the equal-area rule, the steady state and its viscosity (and the
        transient's end state); what `cohesive predict --json` prints."""
        p, s, b = self.profile, self.state, self.binodal
        out = {
            "law": self.law.name, "params": dict(self.values), "I": self.I, "C": self.C, "K": self.K,
            "X": self.C * math.sqrt(self.K), "L": self.L, "l": self.l, "elements": self.elements,
            "mu_loc": self.mu_loc, "instability_drive": float(instability_drive(self.flow, self.I)),
            "critical_period": s.critical_period, "unstable": s.unstable,
            "equal_area": None if b is None else {"mu": b.mu, "I_lo": b.I_lo, "I_hi": b.I_hi},
            "lever_rule_delta_v": self.lever_rule_delta_v, "no_binodal": None if b is not None else self.no_binodal,
            "mu": p.mu, "delta_v2": p.delta_v2, "delta_v": p.delta_v, "banded": p.banded,
            "band_count": p.band_count, "band_width": p.band_width,
            "eta_reduced": self.eta_reduced, "eta_reduced_homogeneous": self.eta_reduced_homogeneous,
            "start": s.start, "iterations": s.iterations, "pseudo_steps": s.pseudo_steps,
            "final_residual": float(s.residuals[-1]) if s.residuals.size else None,
        }
        if self.transient is not None:
            run = self.transient
            out["transient"] = {
                "t_end": float(run.times[-1]), "strain": float(self.I * run.times[-1]),
                "reached_steady": run.reached_steady, "mu": run.profile.mu, "delta_v": run.profile.delta_v,
                "band_count": run.profile.band_count, "steps": run.steps, "iterations": run.iterations}
        return out

    def summary(self) -> str:
        """A few lines for a person: stability, the equal-area rule, the steady state, the viscosity."""
        s = self.to_dict()
        L_c = s["critical_period"]
        lines = [f"{self.flow.label}: X = C K^1/2 = {s['X']:.4g}, cell period L = H = {s['L']:g} d, "
                 f"l = {s['l']:g} d, {s['elements']} elements",
                 f"homogeneous flow at I = {s['I']:g}: mu_loc = {s['mu_loc']:.6g}, -I mu' = "
                 f"{s['instability_drive']:.4g}, L_c = {'inf' if math.isinf(L_c) else format(L_c, '.4g')} -> "
                 f"{'unstable' if s['unstable'] else 'linearly stable'}"]
        ea = s["equal_area"]
        if ea is None:
            lines.append(f"equal-area rule: {s['no_binodal']}")
        else:
            lever = "" if s["lever_rule_delta_v"] is None else f", lever-rule Delta v = {s['lever_rule_delta_v']:.4g}"
            lines.append(f"equal-area rule: mu* = {ea['mu']:.6g}, plateaus I_lo = {ea['I_lo']:.4g}, "
                         f"I_hi = {ea['I_hi']:.4g}{lever}")
        state = (f"BANDED: {s['band_count']} band(s) of width {s['band_width']:.3g} d" if s["banded"]
                 else "homogeneous")
        lines.append(f"steady state ({s['start']} start, {s['iterations']} Newton iterations): mu = {s['mu']:.6g}, "
                     f"Delta v = {s['delta_v']:.4g} -> {state}")
        lines.append(f"viscosity: eta/(d (rho P)^1/2) = mu/I = {s['eta_reduced']:.5g} (homogeneous flow: "
                     f"{s['eta_reduced_homogeneous']:.5g})")
        if "transient" in s:
            tr = s["transient"]
            lines.append(f"transient from noise to t = {tr['t_end']:.4g} t_i (strain {tr['strain']:.3g}, "
                         f"{'steady' if tr['reached_steady'] else 'not yet steady'}): mu = {tr['mu']:.6g}, "
                         f"Delta v = {tr['delta_v']:.4g}, {tr['band_count']} band(s)")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.summary()

    def _repr_pretty_(self, printer, cycle):  # IPython / Jupyter show the summary
        printer.text("Prediction(...)" if cycle else self.summary())


def predict(law: "Law | FitResult", I: float, C: float, K: float, *, values: Mapping[str, float] | None = None,
            L: float = 100.0, l: float = DEFAULT_LENGTH, elements: int | None = None, I_floor: float = DEFAULT_I_FLOOR,
            start: str = "auto", t0: float = 1.0, transient: float | None = None, rho_b: float = 0.8) -> Prediction:
    """The steady plane-shear prediction of `law` at imposed I, C and K in a cell of period L.

    Parameters
    ----------
    law : Law or FitResult
        A law of :data:`rheology.laws.LAWS` (or any :class:`~rheology.law_registry.Law`), or a fit, whose
        law and fitted parameters are taken (`values` then overrides them).
    I, C, K : float
        Imposed mean inertial number (> 0), cohesion number (>= 0) and softness (> 0).
    values : mapping, optional
        Parameter values and extra inputs (phi, alpha) overriding the law's defaults, e.g. a fit's
        ``FitResult.params``.
    L : float
        Cell period L = H in d (default 100).
    l : float
        Regularisation length in d (default :data:`continuum.steady.DEFAULT_LENGTH`).
    elements : int, optional
        P1 elements over the period (default :func:`continuum.steady.element_count`).
    I_floor : float
        The law is evaluated at max(I, I_floor) in jammed regions.
    start : {"auto", "band", "noise"}
        Starting point of the steady solve.
    t0 : float
        Fluidity relaxation time in t_i.
    transient : float, optional
        Also integrate the start-up from noise to this time (in t_i).
    rho_b : float
        Bulk density phi rho of the transient.

    Returns
    -------
    Prediction
        The prediction; ``summary()`` prints it, ``to_dict()`` gives plain data.

    Raises
    ------
    ValueError
        Out-of-domain inputs or unknown parameter names.
    continuum.ConvergenceError
        When a solve does not converge.
    """
    import time

    from rheology.fit import FitResult

    if isinstance(law, FitResult):
        law, values = law._law(), {**law.params, **dict(values or {})}
    values = law.resolve(dict(values or {}))
    flow = flow_curve_from_law(law, C, K, values, I_floor=I_floor)
    try:
        binodal, no_band = equal_area_stress(flow), "the flow curve is monotonic, no band can coexist"
    except ValueError as exc:  # e.g. the search for the flowing branch left the law's domain
        binodal, no_band = None, f"not available ({exc})"
    n = elements if elements is not None else element_count(flow, L, l, binodal)
    started = time.perf_counter()
    state = solve_steady(flow, I, L, l, n_elements=n, start=start, t0=t0)
    run = None if transient is None else solve_transient(flow, I, L, l, n_elements=n, t_end=transient, t0=t0,
                                                        rho_b=rho_b)
    return Prediction(law, values, float(I), float(C), float(K), float(L), float(l), int(n), flow, state, binodal,
                      "" if binodal is not None else no_band, run, time.perf_counter() - started,
                      {"I_floor": I_floor, "start": start, "t0": t0, "rho_b": rho_b})

