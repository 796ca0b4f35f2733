"""`cohesive`: the command line.  Each sub-command lives in `cohesive.commands.<name>`.

A mistake gives a one-line error on stderr, never a traceback, and one exit status per kind (EXIT_STATUS):
1 for bad data (a table, a time series or a fit file whose content cannot be used: DataError), 2 for bad
usage (an unknown option, a malformed or out-of-range option value, a folder that cannot be written:
UsageError, any other ValueError, and argparse's own errors).  `-v` may stand anywhere on the line, before or after the
command; `--version` prints the toolkit's version.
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
            "bandmap", "verify", "adhesion")


class UsageError(ValueError):
    """A mistake in the command line (an option, its value, an output path): one line, exit status 2."""


# Data that cannot be used (a table, a log, a fit file): rheology.domain.DataError, a ValueError that the
# library raises where the content of a file is wrong.  Any other ValueError is a bad argument value.
from rheology.domain import DataError  # noqa: E402

# exception type -> exit status, the first match wins (one mapping for every command)
EXIT_STATUS = ((UsageError, 2), (DataError, 1), (ValueError, 2), (KeyError, 2))


def exit_status(exc) -> int:
    """The exit status of an exception that reached the command line (EXIT_STATUS; 2 for path errors)."""
    for kind, status in EXIT_STATUS:
        if isinstance(exc, kind):
            return status
    return 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: one line, status 2
        self.exit(2, f"{self.prog}: error: {message}\n")


VERBOSE_HELP = "log what the library does: -v fallbacks and failed solves (INFO), -vv details (DEBUG)"


def version() -> str:
    """The installed toolkit's version (pyproject.toml's, through the package metadata)."""
    from importlib.metadata import PackageNotFoundError, version as _version

    try:
        return _version("cohesive-rheology")
    except PackageNotFoundError:  # run from a source tree that is not installed
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="cohesive", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"cohesive-rheology {version()}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help=VERBOSE_HELP)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"cohesive.commands.{name}").register(sub)
    # -v after the command too: every sub-command takes it, counted with the one before (SUPPRESS keeps
    # a sub-command's default from overwriting the top-level count)
    for command in sub.choices.values():
        command.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS, dest="verbose_after",
                             help=VERBOSE_HELP)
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
    args.verbose += getattr(args, "verbose_after", 0)
    configure(args.verbose)
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # output piped into `head` and cut: not an error of ours
        sys.stderr.close()
        return 0
    except (UsageError, ValueError, KeyError, *PATH_ERRORS) as exc:
        print(f"cohesive {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return exit_status(exc)
    except KeyboardInterrupt:
        print(f"cohesive {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # python -m cohesive.cli: run the imported module, whose UsageError the commands raise
    from cohesive.cli import main as _main

    sys.exit(_main())
