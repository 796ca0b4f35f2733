"""`cohesive predict`: steady plane-shear profile of a Lees-Edwards cell from a friction law (continuum).

The law is taken at fixed C and K (imposed pressure) and regularised with the dynamic fluidity model of
the continuum package; the cell period is L = H, the DEM cell height (about 100 d by default).
Prints the linear stability of homogeneous flow, the equal-area prediction, the solved steady state and its
viscosity (`continuum.prediction.Prediction.summary`); --out DIR writes prediction.json (inputs,
provenance, outputs, profile), profile.csv and profile.png (--format adds pdf or svg).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from cohesive.commands._common import add_extrapolate_argument, add_format_argument, check_fit_domain, parse_assignments
from cohesive.commands.limits import check_fit_record, check_law_values, check_mesh, check_numbers
from cohesive.commands.preflight import check_output_folder
from cohesive.commands.preflight import output_folder as _output_folder
from cohesive.errors import UsageError
from continuum import ConvergenceError
from continuum.flow_curve import DEFAULT_I_FLOOR
from continuum.plots import plot_profile, plot_transient
from continuum.prediction import predict
from continuum.steady import DEFAULT_LENGTH, MAX_ELEMENTS, STARTS
from rheology.domain import DataError
from rheology.laws import LAWS
from rheology.provenance import atomic_write_json, atomic_write_text, provenance, save_figure


def add_law_arguments(parser):
    """--law, --params, --set and --extrapolate, shared by `predict` and `map`.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser, the options added to it.
    """
    parser.add_argument("--law", choices=sorted(LAWS), help="friction law (default: the law of --params)")
    parser.add_argument("--params", metavar="FIT.json",
                        help="fit result of `cohesive fit --json`: its law and parameters")
    parser.add_argument("--set", action="append", metavar="NAME=VALUE", default=None,
                        help="override a law parameter or give an extra input (phi, alpha); repeatable")
    add_extrapolate_argument(parser)


def fitted_domain(args, law, values, I, C, K, what) -> None:
    """With --params, refuse points outside the fit's data range or where the law is singular
    (`_common.check_fit_domain`; --extrapolate overrides with a warning).  Without --params, nothing is checked.

    Parameters
    ----------
    args : argparse.Namespace
        The command's options (``params``, ``extrapolate``).
    law : rheology.law_registry.Law
        The law evaluated.
    values : dict
        Its parameters and extra inputs (:func:`law_and_values`).
    I, C, K : float or array_like
        The points where the law is evaluated.
    what : str
        What the points are, for the message.

    Raises
    ------
    UsageError
        A point outside the fit and no --extrapolate.
    """
    if not args.params:
        return
    import pandas as pd

    from rheology.fit import FitResult

    fit = FitResult.from_dict(json.loads(Path(args.params).read_text()))
    fit.params = {k: float(values[k]) for k in law.parameters}
    points = pd.DataFrame({"I": np.ravel(I), "C": np.ravel(C), "K": np.ravel(K)})
    for name in law.extra_inputs:
        points[name] = values[name]
    check_fit_domain(fit, points, extrapolate=args.extrapolate, what=what)


def output_folder(out):
    """The --out folder (cohesive.commands.preflight.output_folder): created, and removed again if the command
    fails.

    Parameters
    ----------
    out : path-like or None
        The ``--out`` folder; None gives None.

    Returns
    -------
    contextlib.AbstractContextManager
        Entered, the folder as a pathlib.Path (or None).
    """
    return _output_folder(out)


def law_and_values(args):
    """(law, values) from --law/--params/--set; a disagreement between --law and the fit is an error.

    Parameters
    ----------
    args : argparse.Namespace
        The command's options (``law``, ``params``, ``set``).

    Returns
    -------
    law : rheology.law_registry.Law
    values : dict
        ``name -> float``: the fit's parameters, then those of --set, resolved by the law.

    Raises
    ------
    UsageError
        A --params file that is not a fit, of an unknown law or of a law other than --law; neither --law
        nor --params; a value out of range.
    """
    values = {}
    law_name = args.law
    if args.params:
        try:
            fit = json.loads(Path(args.params).read_text())
        except json.JSONDecodeError as exc:
            raise DataError(f"--params {args.params}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
        if not isinstance(fit, dict) or "law" not in fit or not isinstance(fit.get("params"), dict):
            raise DataError(f"--params {args.params}: expected a fit result with keys 'law' and 'params'")
        if fit["law"] not in LAWS:
            raise DataError(f"--params {args.params}: unknown law {fit['law']!r}; allowed: {', '.join(sorted(LAWS))}")
        if law_name is not None and law_name != fit["law"]:
            raise UsageError(f"--law {law_name} disagrees with --params {args.params}, a fit of law {fit['law']!r}")
        law_name = fit["law"]
        values.update(check_fit_record(LAWS[law_name], fit["params"], f"--params {args.params}:"))
    if law_name is None:
        raise UsageError("give --law NAME or --params FIT.json")
    given = parse_assignments(args.set, "--set")
    law = LAWS[law_name]
    check_law_values(law, given)
    values.update(given)
    law.resolve(values)  # unknown names and missing extra inputs raise here, with the allowed names
    return law, values


def register(subparsers):
    p = subparsers.add_parser("predict", help="continuum steady state and shear banding in plane shear",
                              description=__doc__)
    add_law_arguments(p)
    p.add_argument("--I", type=float, required=True, help="imposed mean inertial number (> 0)")
    p.add_argument("--C", type=float, required=True, help="cohesion number (>= 0)")
    p.add_argument("--K", type=float, required=True, help="softness (> 0)")
    p.add_argument("--L", type=float, default=100.0, help="cell period L = H in grain diameters (default 100)")
    p.add_argument("--l", type=float, default=DEFAULT_LENGTH,
                   help=f"regularisation length l = A d (default {DEFAULT_LENGTH:g})")
    p.add_argument("--elements", type=int, default=None,
                   help=f"P1 elements over the period (default: h <= mesh_spacing_bound, at least 400, "
                        f"at most {MAX_ELEMENTS})")
    p.add_argument("--I-floor", type=float, default=DEFAULT_I_FLOOR,
                   help=f"the law is evaluated at max(I, I_floor) in jammed regions (default {DEFAULT_I_FLOOR:g})")
    p.add_argument("--start", choices=STARTS, default="auto", help="steady-solve starting point (default auto)")
    p.add_argument("--transient", type=float, metavar="T_END", default=None,
                   help="also integrate the start-up from noise (model A, with inertia) to T_END t_i")
    p.add_argument("--t0", type=float, default=1.0, help="fluidity relaxation time in t_i (default 1)")
    p.add_argument("--rho-b", type=float, default=0.8, help="bulk density phi rho for --transient (default 0.8)")
    p.add_argument("--out", metavar="DIR",
                   help="write prediction.json, profile.csv and profile.png (and transient.png) to DIR")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_format_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    law, values = law_and_values(args)
    for name in ("I", "L", "l", "I_floor", "t0", "rho_b") + (("transient",) if args.transient is not None else ()):
        if not (math.isfinite(getattr(args, name)) and getattr(args, name) > 0):
            option = "--" + name.replace("_", "-")
            raise UsageError(f"{option} = {getattr(args, name)} is out of range; allowed: {option} > 0")
    check_numbers(args.C, args.K)
    check_mesh(args.L, args.l, args.elements)
    fitted_domain(args, law, values, args.I, args.C, args.K, f"I = {args.I:g}, C = {args.C:g}, K = {args.K:g}")
    if args.out:
        check_output_folder(args.out)
    with output_folder(args.out) as out:
        return _predict(args, law, values, out)


def _predict(args, law, values, out) -> int:
    try:
        prediction = predict(law, args.I, args.C, args.K, values=values, L=args.L, l=args.l,
                             elements=args.elements, I_floor=args.I_floor, start=args.start, t0=args.t0,
                             transient=args.transient, rho_b=args.rho_b)
    except ConvergenceError as exc:
        raise UsageError(f"{exc} (law {law.name}, I = {args.I:g}, L = {args.L:g}, l = {args.l:g})") from None
    summary = prediction.to_dict()
    if out is not None:
        _write(prediction, summary, out, args.format)
    if args.json:
        print(json.dumps(summary, indent=2, default=_plain))
        return 0
    print(prediction.summary())
    return 0


def _write(prediction, summary, out, formats):
    """prediction.json (inputs, provenance, outputs, profile), profile.csv and the figures."""
    p, run = prediction.profile, prediction.transient
    title = (f"{prediction.law.name}: " + r"$C$" + f" = {prediction.C:g}, " + r"$K$" + f" = {prediction.K:g}, "
             + r"$I$" + f" = {prediction.I:g}")
    record = dict(summary, profile={"y": p.y.tolist(), "v": p.v.tolist(), "I": p.I.tolist()},
                  provenance=provenance(wall_time_s=prediction.wall_time_s))
    if run is not None:
        record["transient"] = dict(summary["transient"], times=run.times.tolist(),
                                   delta_v_history=run.delta_v.tolist(), mu_history=run.mu.tolist(),
                                   band_count_history=run.band_count.tolist())
        save_figure(plot_transient(run, prediction.I, title=title), out / "transient.png", formats)
    atomic_write_json(out / "prediction.json", record)
    rows = "\n".join(f"{y:.10g},{v:.10g},{i:.10g}" for y, v, i in zip(p.y, p.v, p.I))
    atomic_write_text(out / "profile.csv", "y,v,I\n" + rows + "\n")
    save_figure(plot_profile(p, title=title), out / "profile.png", formats)


def _plain(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")
