"""Options shared by the commands: the row selection, the error model and the bootstrap of `cohesive fit`,
`compare` and `verify`; NAME=VALUE assignments (`--fix`, `--initial`, `--set`); figure formats
(`--format`); and tqdm bars for the library's progress callbacks."""
from __future__ import annotations

import argparse
import math
import sys

from rheology.error_model import KINDS, ErrorModel
from rheology.selection import describe_dropped, select_rows


def parse_assignments(items, option: str) -> dict[str, float]:
    """{NAME: VALUE} from repeated NAME=VALUE options (`--fix`, `--initial`, `--set`); a malformed item
    raises UsageError naming the option (one line, exit status 2)."""
    from cohesive.errors import UsageError

    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise UsageError(f"{option} {item!r}: expected NAME=VALUE")
        try:
            out[name] = float(value)
        except ValueError:
            raise UsageError(f"{option} {item!r}: {value!r} is not a number") from None
    return out


def deprecated(value, old: str, new: str, why: str = ""):
    """`value` of an option given under its old name `old`: a deprecation message on stderr (the old
    spelling keeps working, with the same meaning); None passes through."""
    if value is not None and value is not False:
        print(f"cohesive: warning: {old} is deprecated here, use {new}" + (f" ({why})" if why else ""),
              file=sys.stderr)
    return value


def integer(minimum: int, maximum: int | None = None):
    """An argparse type: an integer in [minimum, maximum], refused while the options are parsed (before
    any work), with the value and the allowed range."""
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < minimum or (maximum is not None and value > maximum):
            allowed = f">= {minimum}" if maximum is None else f"{minimum} to {maximum}"
            raise argparse.ArgumentTypeError(f"{value} is out of range; allowed: {allowed}")
        return value
    return parse


def positive_number(text):
    """An argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{value:g} is out of range; allowed: a finite number > 0")
    return value


SEED_MAX = 2**32 - 1  # numpy's seeds


FORMATS = ("png", "pdf", "svg")


def add_format_argument(parser):
    """--format: the figure formats to write (PNG always, PDF and SVG on request)."""
    parser.add_argument("--format", nargs="+", choices=FORMATS, default=["png"], metavar="FMT",
                        help="figure formats to write: png (default), pdf, svg; several may be given")


def add_model_arguments(parser, *, bootstrap: int, min_bootstrap: int = 0):
    """--all-rows, --error-model, --floor, --bootstrap B (at least `min_bootstrap`) and --seed."""
    parser.add_argument("--all-rows", action="store_true",
                        help="fit every row; by default rows with steady = False or homogeneous = False are dropped")
    parser.add_argument("--error-model", choices=KINDS, default="relative",
                        help="sigma^2 = mu_err^2 + (f mu)^2 (relative, default), + s^2 (absolute), "
                             "or mu_err only (none)")
    parser.add_argument("--floor", default="fit", metavar="fit|VALUE",
                        help="the error floor f (or s): 'fit' (maximum likelihood, default) "
                             "or a fixed value, e.g. 0.02")
    least = "0: none" if min_bootstrap == 0 else f"at least {min_bootstrap}: the claims are decided by bootstrap"
    parser.add_argument("--bootstrap", type=integer(min_bootstrap), default=bootstrap, metavar="B",
                        help=f"bootstrap resamples of the runs for parameter intervals (default {bootstrap}; {least})")
    parser.add_argument("--seed", type=integer(0, SEED_MAX), default=0,
                        help=f"seed of the bootstrap and of the folds, 0 to {SEED_MAX} (default 0)")


def error_model(args) -> ErrorModel:
    """The ErrorModel of --error-model and --floor (a bad floor raises UsageError: one line, status 2)."""
    from cohesive.errors import UsageError

    if args.floor == "fit":
        return ErrorModel(args.error_model, None)
    try:
        floor = float(args.floor)
    except ValueError:
        raise UsageError(f"--floor {args.floor!r}: expected 'fit' or a number") from None
    try:
        return ErrorModel(args.error_model, floor)
    except ValueError as exc:
        raise UsageError(f"--floor: {exc}") from None


def selected_rows(table, args, *, stream=None):
    """The rows to fit (all with --all-rows), saying how many were dropped and why (on `stream`, default
    stdout)."""
    stream = sys.stdout if stream is None else stream
    if args.all_rows:
        print(f"all {len(table)} rows kept (--all-rows)", file=stream)
        return table
    kept, dropped = select_rows(table)
    print(describe_dropped(dropped, len(table)) + ("; --all-rows keeps them" if len(dropped) else ""), file=stream)
    if kept.empty:
        from rheology.domain import DataError

        raise DataError("no steady homogeneous row is left to fit; --all-rows fits every row")
    return kept


def progress_wanted(args) -> bool:
    """Progress bars on stderr: --progress/--no-progress, else only when stderr is a terminal (a log file or
    a pipe gets no carriage returns)."""
    wanted = getattr(args, "progress", None)
    return sys.stderr.isatty() if wanted is None else bool(wanted)


def add_progress_argument(parser):
    """--progress / --no-progress (default: bars only when stderr is a terminal)."""
    parser.add_argument("--progress", dest="progress", action="store_true", default=None,
                        help="progress bars on stderr even when it is not a terminal")
    parser.add_argument("--no-progress", dest="progress", action="store_false",
                        help="no progress bars (the default when stderr is not a terminal)")


class Bars:
    """progress(stage, done, total) -> one tqdm bar per stage, on stderr."""

    def __init__(self, enabled=True):
        self.enabled = enabled
        self.bars = {}

    def __call__(self, stage, done, total):
        if not self.enabled:
            return
        from tqdm import tqdm

        bar = self.bars.get(stage)
        if bar is None:
            units = {"bootstrap": "resample", "runs": "run", "continuum": "solve", "particle-steps": "%"}
            unit = units.get(stage, "fit")
            bar = self.bars[stage] = tqdm(total=total, desc=stage, unit=unit, file=sys.stderr, leave=False)
        bar.update(done - bar.n)
        if done >= total:
            bar.close()

    def stage(self, stage):
        """A progress(done, total) callback for one stage."""
        return lambda done, total: self(stage, done, total)


def add_extrapolate_argument(parser):
    """--extrapolate: use a fitted law outside the range of I, C and K it was fitted to (with a warning)."""
    parser.add_argument("--extrapolate", action="store_true",
                        help="use the fitted law outside its data range (I, C, K of the rows fitted) or where "
                             "the law is singular; without it such points are refused")


def check_fit_domain(fit, points, *, extrapolate: bool, what: str) -> None:
    """Refuse (UsageError) the points (a DataFrame of I, C, K and the law's extra inputs) where the fitted
    law is undefined or outside its data range (`FitResult.domain_problems`); with `extrapolate`, print a
    warning instead.  A fit without a recorded range is used with a warning that the range is unknown."""
    from cohesive.errors import UsageError
    from rheology.fit_result import RANGE_UNKNOWN

    if not fit.data_range:
        print(f"cohesive: {RANGE_UNKNOWN}", file=sys.stderr)
    reasons = [part for r in fit.domain_problems(points) if r for part in r.split("; ")]
    if not reasons:
        return
    unique = list(dict.fromkeys(reasons))
    text = "; ".join(unique[:3]) + (f"; and {len(unique) - 3} more" if len(unique) > 3 else "")
    if not extrapolate:
        raise UsageError(f"{what} lies outside the fit of {fit.law}: {text} (pass --extrapolate to use the law there)")
    print(f"cohesive: WARNING: {what} extrapolates the fit of {fit.law}: {text}", file=sys.stderr)
