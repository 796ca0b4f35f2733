"""Checks the commands make before any work starts, each failing with a one-line UsageError.

- :func:`output_folder`: an ``--out`` folder that can be created and written, removed again if the
  command created it and then fails;
- :func:`output_file`: an ``--out`` file whose folder exists and which is not itself a folder;
- :func:`require_clean_tree`: the code runs from a committed git tree, unless ``--allow-dirty``;
- :func:`check_scheduler`: a Dask scheduler address that answers, as a Dask scheduler, within the timeout.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import socket
import tempfile
from pathlib import Path

from cohesive.errors import UsageError
from rheology.provenance import source_tree

CONNECT_TIMEOUT_S = 5.0


def _first_existing(path: Path) -> Path:
    return next((p for p in (path, *path.parents) if p.exists()), Path("."))


def check_output_folder(path, option="--out") -> Path:
    """Raise UsageError unless `path` is a writable folder or can be created as one (nothing is created).

    Parameters
    ----------
    path : path-like
        The folder.
    option : str
        The option named in the message.

    Returns
    -------
    pathlib.Path
        `path`.

    Raises
    ------
    UsageError
        `path` is a file, lies under a file, or its nearest existing folder is not writable.
    """
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"{option} {folder}: exists and is not a folder")
    ancestor = _first_existing(folder)
    if not ancestor.is_dir():
        raise UsageError(f"{option} {folder}: cannot be created, {ancestor} is a file")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise UsageError(f"{option} {folder}: cannot write into {ancestor} (permission denied)")
    return folder


@contextlib.contextmanager
def output_folder(path, option="--out", *, keep_partial=False):
    """The folder `path`, created and checked writable by writing a probe file; None stays None.

    If the block fails, a folder this call created is removed again: with everything written into it
    meanwhile, or, with `keep_partial` (a campaign's runs), only where it is still empty.

    Parameters
    ----------
    path : path-like or None
        The folder; None (or empty) yields None and creates nothing.
    option : str
        The option named in the message.
    keep_partial : bool
        Keep what the block wrote if it fails (remove only created folders that are still empty).

    Yields
    ------
    pathlib.Path or None
        The folder, created.

    Raises
    ------
    UsageError
        The folder cannot be used (:func:`check_output_folder`) or written into.
    """
    if not path:
        yield None
        return
    folder = check_output_folder(path, option)
    created = [p for p in (folder, *folder.parents) if not p.exists()]
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-test.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        _remove(created, keep_partial=True)
        raise UsageError(f"{option} {folder}: cannot write there ({exc.strerror})") from None
    try:
        yield folder
    except BaseException:
        _remove(created, keep_partial=keep_partial)
        raise


def _remove(created, *, keep_partial):
    """Remove the folders in `created` (innermost first), all of them this command's own."""
    if created and not keep_partial:
        shutil.rmtree(created[-1], ignore_errors=True)
        return
    for folder in created:
        try:
            folder.rmdir()
        except OSError:
            return


def output_file(path, option="--out") -> Path:
    """Raise UsageError unless `path` can be written as a file (its folder exists; it is no folder).

    Parameters
    ----------
    path : path-like
        The file.
    option : str
        The option named in the message.

    Returns
    -------
    pathlib.Path
        `path`.

    Raises
    ------
    UsageError
        `path` is a folder, or its folder does not exist.
    """
    path = Path(path)
    if path.is_dir():
        raise UsageError(f"{option} {path}: is a folder; give a file name, e.g. {path / 'fit.json'}")
    folder = path.parent
    if not folder.is_dir():
        what = "is a file" if folder.exists() else "does not exist"
        raise UsageError(f"{option} {path}: its folder {folder} {what}")
    return path


def require_clean_tree(allow_dirty: bool, *, exclude=()) -> None:
    """Refuse to run from a git tree with uncommitted changes (outside `exclude`) unless `allow_dirty`.

    Parameters
    ----------
    allow_dirty : bool
        ``--allow-dirty``: run anyway.
    exclude : tuple of path-like
        Paths whose changes do not count (rheology.provenance.source_tree).

    Raises
    ------
    UsageError
        The tree has uncommitted changes and `allow_dirty` is false.
    """
    if allow_dirty:
        return
    tree = source_tree(exclude=exclude, with_diff=False)
    if tree.dirty:
        raise UsageError(f"the source tree has uncommitted changes ({tree.summary()}); commit them for a "
                         f"run you can rebuild, or pass --allow-dirty (the diff is then stored in the run "
                         f"folder)")


def check_scheduler(address: str, timeout=CONNECT_TIMEOUT_S) -> None:
    """A tcp:// (or tls://) Dask scheduler address must accept a connection within `timeout` seconds; over
    tcp:// the server must greet as a Dask scheduler.  Other schemes (inproc://, ucx://) are left to Dask.

    Parameters
    ----------
    address : str
        ``--scheduler``: ``[tcp://|tls://]HOST:PORT``.
    timeout : float
        Seconds to wait for the connection and the greeting.

    Raises
    ------
    UsageError
        A malformed address, no connection, or a server that is not a Dask scheduler.
    """
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    if scheme not in ("tcp", "tls"):
        return  # inproc://, ucx://: left to Dask
    host, _, port = rest.rpartition(":")
    try:
        port = int(port)
    except ValueError:
        port = -1
    if not host or not 0 < port < 65536:
        raise UsageError(f"--scheduler {address}: expected tcp://HOST:PORT")
    try:
        connection = socket.create_connection((host.strip("[]"), port), timeout=timeout)
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise UsageError(f"--scheduler {address}: cannot connect ({reason}); is a Dask scheduler running "
                         f"there?") from None
    if scheme == "tcp":
        with connection:
            greeting = _greeting(connection, timeout)
        if not any(mark in greeting for mark in DASK_HANDSHAKE):
            heard = "no answer" if not greeting else f"an answer that is not Dask's ({greeting[:24]!r})"
            raise UsageError(f"--scheduler {address}: {heard} within {timeout:g} s; this is not a Dask "
                             f"scheduler (its default port is 8786; 8787 is its dashboard)")
    else:
        connection.close()


# A Dask comm opens with a handshake frame (msgpack) naming these keys, sent by the server on connect.
DASK_HANDSHAKE = (b"compression", b"pickle-protocol")


def _greeting(connection, timeout) -> bytes:
    """What the server sends unasked within `timeout` seconds (at most 512 bytes)."""
    import time

    connection.settimeout(timeout)
    data, deadline = b"", time.monotonic() + timeout
    try:
        while len(data) < 512 and not any(mark in data for mark in DASK_HANDSHAKE):
            connection.settimeout(max(0.01, deadline - time.monotonic()))
            chunk = connection.recv(512 - len(data))
            if not chunk:
                break
            data += chunk
    except OSError:  # the timeout included: what came so far
        pass
    return data
