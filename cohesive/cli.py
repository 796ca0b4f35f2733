"""`cohesive`: the command line.  Each sub-command lives in `cohesive.commands.<name>`.

A mistake gives a one-line error on stderr, never a traceback, and one exit status per kind (EXIT_STATUS):
1 for bad data (a table, a time series or a fit file whose content cannot be used: DataError), 2 for bad
usage (an unknown option, a malformed or out-of-range option value, a path that cannot be used:
UsageError, any other ValueError, PATH_ERRORS and argparse's own errors); 1 also when the environment
refuses a write (WRITE_ERRNOS: read-only file system, full disk) or memory runs out; 130 for Ctrl-C.
`-v` may stand anywhere on the line, before or after the command; `--version` prints the toolkit's
version.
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


# Data that cannot be used (a table, a log, a fit file): rheology.domain.DataError, a ValueError that the
# library raises where the content of a file is wrong.  Any other ValueError is a bad argument value.
# A UsageError (cohesive.errors) is a mistake of the command line's own.
from cohesive.errors import WRITE_ERRNOS, UsageError, write_failure  # noqa: E402
from rheology.domain import DataError  # noqa: E402

# exception type -> exit status, the first match wins (one mapping for every command)
EXIT_STATUS = ((UsageError, 2), (DataError, 1), (ValueError, 2), (KeyError, 2))


def exit_status(exc) -> int:
    """The exit status of an exception that reached the command line (EXIT_STATUS; 2 for path errors).

    Parameters
    ----------
    exc : BaseException
        The exception caught by :func:`main`.

    Returns
    -------
    int
        The status of the first matching type of `EXIT_STATUS`, else 2.
    """
    for kind, status in EXIT_STATUS:
        if isinstance(exc, kind):
            return status
    return 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: one line, status 2
        self.exit(2, f"{self.prog}: error: {message}\n")


VERBOSE_HELP = "log what the library does: -v fallbacks and failed solves (INFO), -vv details (DEBUG)"


def version() -> str:
    """The installed toolkit's version (pyproject.toml's, through the package metadata).

    Returns
    -------
    str
        The version, or ``"unknown (not installed)"`` when the package metadata is absent (a source tree).
    """
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as _version

    try:
        return _version("cohesive-rheology")
    except PackageNotFoundError:  # run from a source tree that is not installed
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    """The ``cohesive`` parser: ``--version``, ``-v``, ``--law-module`` and every command of `COMMANDS`.

    Returns
    -------
    argparse.ArgumentParser
        Each sub-command registered by its module's ``register``; ``-v`` is accepted after the command too
        (counted in ``verbose_after``).
    """
    parser = _Parser(prog="cohesive", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"cohesive-rheology {version()}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help=VERBOSE_HELP)
    _add_law_module_argument(parser)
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
    MPLBACKEND, and the library's log records (WARNING; INFO with -v, DEBUG with -vv) on stderr.

    Parameters
    ----------
    verbose : int
        How many ``-v`` were given: 0 (or less) WARNING, 1 INFO, 2 or more DEBUG.
    """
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
        for old in [h for h in log.handlers if getattr(h, "_cohesive", False)]:
            log.removeHandler(old)  # main() called again in one process (tests, a notebook): the current stderr
        handler._cohesive = True
        log.addHandler(handler)


def _add_law_module_argument(parser):
    parser.add_argument("--law-module", action="append", metavar="FILE.py", default=[],
                        help="a Python file that registers friction laws of its own with "
                             "rheology.law_registry.register_law (repeatable; before the command)")


def load_law_modules(paths) -> list[str]:
    """Run each Python file of `paths` once (it registers its laws with `register_law`).

    Parameters
    ----------
    paths : iterable of path-like
        The ``--law-module`` files; a file already run in this process is not run again.

    Returns
    -------
    list of str
        The names of the laws the files added, file by file.

    Raises
    ------
    UsageError
        A file that is missing, fails or registers nothing.
    """
    import importlib.util
    from pathlib import Path

    from rheology.laws import LAWS

    added = []
    for path in paths:
        file = Path(path)
        if not file.is_file():
            raise UsageError(f"--law-module {path}: no such file")
        key = str(file.resolve())
        if key in _LAW_MODULES and all(name in LAWS for name in _LAW_MODULES[key]):  # main() called again
            added.extend(_LAW_MODULES[key])
            continue
        before = set(LAWS)
        name = f"cohesive_law_module_{len(sys.modules)}_{file.stem}"
        spec = importlib.util.spec_from_file_location(name, file)
        module = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(module)
        except Exception as exc:  # the user's file: any failure is theirs, reported in one line
            raise UsageError(f"--law-module {path}: {type(exc).__name__}: {_one_line(exc)}") from None
        sys.modules[name] = module
        new = sorted(set(LAWS) - before)
        if not new:
            raise UsageError(f"--law-module {path}: registers no law (call rheology.law_registry.register_law)")
        _LAW_MODULES[key] = new
        added.extend(new)
    return added


_LAW_MODULES: dict[str, list[str]] = {}  # law files loaded in this process -> the laws each registered


def main(argv=None) -> int:
    """Run one command; every failure ends in one line on stderr and an exit status.

    Parameters
    ----------
    argv : list of str, optional
        The command line without the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The command's status: 0 on success, else that of `EXIT_STATUS` (1 also for a refused write or
        memory running out; 130 for Ctrl-C at any moment, the imports included).
    """
    command, args = "cohesive", None
    try:
        argv = list(sys.argv[1:] if argv is None else argv)
        # the law modules first: the commands' --law choices see them
        early = argparse.ArgumentParser(add_help=False, allow_abbrev=False)
        _add_law_module_argument(early)
        load_law_modules(early.parse_known_args(argv)[0].law_module)
        parser = build_parser()
        args = parser.parse_args(argv)
        args.argv = argv
        args.verbose += getattr(args, "verbose_after", 0)
        command = f"cohesive {args.command}"
        configure(args.verbose)
        return int(args.func(args) or 0)
    except BrokenPipeError:  # output piped into `head` and cut: not an error of ours
        sys.stderr.close()
        return 0
    except (UsageError, ValueError, KeyError, *PATH_ERRORS) as exc:
        print(f"{command}: error: {_one_line(exc)}", file=sys.stderr)
        return exit_status(exc)
    except OSError as exc:
        if exc.errno not in WRITE_ERRNOS:
            raise
        hint = getattr(args, "write_hint", None)
        print(f"{command}: error: {write_failure(exc, hint)}", file=sys.stderr)
        return 1
    except MemoryError:
        print(f"{command}: error: out of memory; the input asks for more than this machine has", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # python -m cohesive.cli
    sys.exit(main())
