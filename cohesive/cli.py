"""`cohesive`: the command line.  Each sub-command lives in `cohesive.commands.<name>`.

A bad argument or file gives a one-line error on stderr and exit status 2, never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import logging
import sys

DESCRIPTION = ("cohesive-rheology: simulate plane shear of cohesive grains (DEM), fit and compare cohesive "
               "friction laws, and predict velocity profiles and shear banding (continuum).")

# Sub-command modules, in the order `cohesive --help` lists them.
COMMANDS = ("laws", "fit", "compare", "export", "shear", "sweep", "reanalyse", "reduce", "dataset", "predict",
            "bandmap", "verify", "adhesion", "profiles")


class UsageError(Exception):
    """A user mistake: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: one line, status 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="cohesive", description=DESCRIPTION)
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="log what the library does: -v fallbacks and failed solves (INFO), -vv details (DEBUG)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"cohesive.commands.{name}").register(sub)
    return parser


# Errors about files and folders the user named: one line, like a UsageError.
PATH_ERRORS = (FileNotFoundError, FileExistsError, IsADirectoryError, NotADirectoryError, PermissionError)


def _one_line(exc) -> str:
    if isinstance(exc, KeyError) and exc.args:
        return str(exc.args[0])
    if isinstance(exc, OSError) and exc.strerror and exc.filename and str(exc.filename) not in str(exc.strerror):
        return f"{exc.filename}: {exc.strerror}"
    return " ".join(str(exc).split())


def configure(verbose: int = 0) -> None:
    """The edge of the toolkit: a non-interactive matplotlib backend (Agg) unless the user chose one with
    MPLBACKEND, and the library's log records (WARNING; INFO with -v, DEBUG with -vv) on stderr."""
    import os

    if not os.environ.get("MPLBACKEND"):
        import matplotlib

        matplotlib.use("Agg")
    level = logging.WARNING if verbose <= 0 else logging.INFO if verbose == 1 else logging.DEBUG
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("cohesive: %(levelname)s: %(name)s: %(message)s"))
    for name in ("rheology", "dem", "continuum", "cohesive"):
        log = logging.getLogger(name)
        log.setLevel(level)
        if not any(getattr(h, "_cohesive", False) for h in log.handlers):
            handler._cohesive = True
            log.addHandler(handler)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = argv
    configure(args.verbose)
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # output piped into `head` and cut: not an error of ours
        sys.stderr.close()
        return 0
    except (UsageError, ValueError, KeyError, *PATH_ERRORS) as exc:
        print(f"cohesive {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"cohesive {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # python -m cohesive.cli: run the imported module, whose UsageError the commands raise
    from cohesive.cli import main as _main

    sys.exit(_main())
