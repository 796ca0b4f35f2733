"""The errors the library raises for the command line to report, and the environment's write errors.

A UsageError is a mistake in what the user asked for (an option, its value, an output path);
`cohesive.cli` maps it to exit status 2.  An OSError whose errno is in WRITE_ERRNOS (read-only file
system, full disk, quota, I/O) is the environment refusing a write: exit status 1, one line from
:func:`write_failure`.
"""
import errno


class UsageError(ValueError):
    """A mistake in the command line (an option, its value, an output path): one line, exit status 2."""


# OSErrors of the environment while writing (read-only file system, full disk, quota, I/O): exit status 1,
# one line naming the file, and what to do.
WRITE_ERRNOS = (errno.EROFS, errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO)
DEFAULT_WRITE_HINT = ("nothing already written was replaced; free space or choose another output, "
                      "then run the same command again")


def write_failure(exc: OSError, hint: str | None = None) -> str:
    """'cannot write PATH: reason; HINT' for an OSError of the environment.

    Parameters
    ----------
    exc : OSError
        The write error (its ``filename`` and ``strerror`` name the file and the reason).
    hint : str, optional
        What is kept and what to run; default `DEFAULT_WRITE_HINT`.

    Returns
    -------
    str
        One line, without a final newline.
    """
    where = exc.filename or "the output"
    reason = exc.strerror or " ".join(str(exc).split()) or type(exc).__name__
    return f"cannot write {where}: {reason}; {hint or DEFAULT_WRITE_HINT}"


__all__ = ["UsageError", "WRITE_ERRNOS", "DEFAULT_WRITE_HINT", "write_failure"]
