"""A run's output folder: claimed by one run at a time, refused when it holds something else, and its result
files replaced as one set.

- **The lock.**  A run holds ``run.lock`` (JSON: host, pid, start time; it appears whole, linked into place
  once written and locked) with an exclusive ``flock`` for as long as it runs.  The kernel drops the flock
  when the process ends, however it ends (SIGKILL included), so a lock file nobody holds is stale: the next
  run takes it over and says so (a logger warning).  Where
  the file system has no locks (some NFS mounts) the pid is checked instead on the same host; a lock of
  another host is then refused with the command that clears it.
- **What a folder may hold.**  A new run starts in a folder that is new, empty, or holds a run of the
  same inputs (a restart of an aborted or finished run); a folder with a checkpoint must be resumed; any
  other content is refused (:func:`check_new_run_folder`).
- **One set of results.**  :func:`write_output_set` writes every file to a temporary file first, retires
  the old ``result.json``, renames the others into place and ``result.json`` last: ``result.json`` is the
  commit mark, and a reader that finds it finds the files of the same set beside it.
"""
from __future__ import annotations

import contextlib
import datetime
import errno
import json
import logging
import os
import socket
import tempfile
from pathlib import Path

from rheology.provenance import file_mode, json_safe

logger = logging.getLogger(__name__)

LOCK = "run.lock"
CHECKPOINT = "checkpoint.npz"
RESULT = "result.json"
OUTPUTS = (RESULT, "timeseries.parquet", "profile.parquet", "banding.parquet", "bins.npz", "table_row.csv")
FINISHED_STATUSES = ("finished", "steady", "not steady")  # what dem.result.ShearResult.to_dict writes; "aborted" is not


class RunFolderError(ValueError):
    """The folder cannot take this run: in use, holding something else, or not writable (one line)."""


def _is_run_file(name: str) -> bool:
    return (name in OUTPUTS or name in (CHECKPOINT, LOCK) or (name.startswith("session-") and name.endswith(".diff"))
            or (name.startswith(".") and name.endswith(".tmp")))


def read_result(folder):
    """The parsed result.json of `folder` (None when there is none); RunFolderError when unreadable.

    Parameters
    ----------
    folder : str or pathlib.Path
        The run folder.

    Returns
    -------
    dict or None
        The record (with an ``inputs`` dict), or None when the folder holds no result.json.

    Raises
    ------
    RunFolderError
        A result.json that cannot be read or parsed, or holds no ``inputs``.
    """
    path = Path(folder) / RESULT
    if not path.exists():
        return None
    try:
        record = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RunFolderError(f"{path} cannot be read ({exc})") from None
    if not isinstance(record, dict) or not isinstance(record.get("inputs"), dict):
        raise RunFolderError(f"{path} is not the result of a run (no 'inputs')")
    return record


def differing_inputs(saved: dict, identity: dict) -> dict:
    """{name: (saved, requested)} of the inputs that differ (the target strain is not compared).

    Parameters
    ----------
    saved : dict
        The inputs of a saved result.
    identity : dict
        The requested run's identity (RunInputs.identity()), compared after json_safe.

    Returns
    -------
    dict
        Name -> (saved value, requested value) for each key of `identity` whose value differs.
    """
    identity = json_safe(identity)
    return {k: (saved.get(k), v) for k, v in identity.items() if saved.get(k) != v}


def check_not_in_use(folder, name=LOCK) -> None:
    """Raise RunFolderError when a live process holds the lock of `folder` (nothing is created).

    Parameters
    ----------
    folder : str or pathlib.Path
        The run folder.
    name : str
        The lock file's name in it.

    Raises
    ------
    RunFolderError
        Another process holds the lock (one held by this process is not refused).
    """
    import fcntl

    try:
        fd = os.open(Path(folder) / name, os.O_RDWR)
    except OSError:
        return  # no lock file (or none we could open): nobody holds it
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = FolderLock._read(fd)
        if holder.get("pid") != os.getpid() or holder.get("host") != socket.gethostname():  # not our own
            raise RunFolderError(f"{folder} is in use by another run ({_describe(holder)}); wait for it to end "
                                 f"or choose another folder") from None
    except OSError:
        pass  # no locks on this file system: FolderLock.acquire judges by the pid
    finally:
        os.close(fd)


def check_output_paths(folder) -> None:
    """Nobody else runs in `folder`, and every result file of a run can be replaced there: none of their
    names is taken by a folder.

    Parameters
    ----------
    folder : str or pathlib.Path
        The run folder.

    Raises
    ------
    RunFolderError
        The folder is in use, or a result file's or the checkpoint's name is taken by a folder.
    """
    check_not_in_use(folder)
    for name in OUTPUTS + (CHECKPOINT,):
        path = Path(folder) / name
        if path.is_dir():
            raise RunFolderError(f"cannot replace {path}: it is a folder; move it away")


def remove_stale_temporaries(folder) -> list:
    """Delete the ``.NAME.xxxx.tmp`` files an atomic write killed midway (SIGKILL, power loss) left in
    `folder`; call it while holding the folder's lock (nobody else writes there).

    The temporary files of a lock being created (``.run.lock.*``, ``.sweep.lock.*``) are kept.

    Parameters
    ----------
    folder : str or pathlib.Path
        The run folder.

    Returns
    -------
    list of str
        The names of the files removed.
    """
    removed = []
    for path in Path(folder).glob(".*.tmp"):
        if path.is_file() and not path.name.startswith((f".{LOCK}.", ".sweep.lock.")):  # a starter's lock
            with contextlib.suppress(OSError):
                path.unlink()
                removed.append(path.name)
    if removed:
        logger.info("%s: removed %d temporary file(s) of an interrupted write: %s", folder, len(removed),
                    ", ".join(sorted(removed)))
    return removed


def check_new_run_folder(folder, identity: dict, *, strain=None, force=False) -> None:
    """Raise RunFolderError unless a new run of inputs `identity` (RunInputs.identity()) may start in `folder`.

    A folder holding a result of the same inputs run to a larger strain than `strain` is refused unless
    `force`: a rerun never replaces a longer result with a shorter one unasked.

    Parameters
    ----------
    folder : str or pathlib.Path
        The run folder (it may not exist yet).
    identity : dict
        The new run's identity, RunInputs.identity().
    strain : float, optional
        The new run's target strain (None: not compared).
    force : bool
        Allow replacing a result run to a larger strain.

    Raises
    ------
    RunFolderError
        A folder in use, not a folder, holding a checkpoint, foreign files, a result of other inputs or one
        run further (without `force`), or result files without result.json.
    """
    folder = Path(folder)
    if not folder.exists():
        parent = next((p for p in folder.parents if p.exists()), Path("."))
        if not parent.is_dir():
            raise RunFolderError(f"cannot create {folder}: {parent} is a file, not a folder")
        return
    if not folder.is_dir():
        raise RunFolderError(f"{folder} exists and is not a folder; choose a new or empty folder")
    check_not_in_use(folder)
    if (folder / CHECKPOINT).exists():
        raise RunFolderError(f"{folder} already holds a run ({CHECKPOINT}); resume it with --resume {folder} "
                             f"or choose another folder")
    names = sorted(p.name for p in folder.iterdir())
    foreign = [n for n in names if not _is_run_file(n)]
    if foreign:
        shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
        raise RunFolderError(f"{folder} is not empty and holds no run ({shown}); choose a new or empty folder")
    try:
        record = read_result(folder)
    except RunFolderError as exc:
        raise RunFolderError(f"{exc}; delete it or choose another folder") from None
    if record is None:
        leftovers = [n for n in names if n in OUTPUTS]
        if leftovers:
            raise RunFolderError(f"{folder} holds files of a run of unknown inputs ({', '.join(leftovers)}) "
                                 f"without its result.json; delete them or choose another folder")
        return
    differ = differing_inputs(record["inputs"], identity)
    if differ:
        shown = ", ".join(f"{k} = {a!r} there, {b!r} here" for k, (a, b) in differ.items())
        raise RunFolderError(f"{folder} holds the result of another run ({shown}); choose another folder")
    saved = record["inputs"].get("strain")
    if (strain is not None and not force and isinstance(saved, (int, float)) and saved > strain
            and record.get("status") != "aborted"):
        raise RunFolderError(f"{folder} holds a result run to strain {saved:g}; a new run to strain {strain:g} "
                             f"would replace it with a shorter one; choose another folder, or pass --force to "
                             f"replace it")
    check_output_paths(folder)


def _pid_alive(pid) -> bool:
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except (PermissionError, ValueError, TypeError, OverflowError):
        return True  # exists but is not ours, or unreadable: assume alive
    return True


def _describe(holder: dict) -> str:
    return (f"pid {holder.get('pid', '?')} on host {holder.get('host', '?')}, started "
            f"{holder.get('started', '?')}")


class FolderLock:
    """The exclusive claim of one process on a folder (``run.lock``); see the module docstring.

    A context manager: ``with FolderLock(folder):`` acquires on entry and releases on exit.

    Parameters
    ----------
    folder : str or pathlib.Path
        The folder to claim; it must exist.
    name : str
        The lock file's name in it.
    """

    def __init__(self, folder, name=LOCK):
        self.folder = Path(folder)
        self.path = self.folder / name
        self.fd = None
        self.record = {"host": socket.gethostname(), "pid": os.getpid(),
                       "started": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}

    def _flock(self, fd) -> bool:
        """Take the kernel lock on `fd`: True, or False where the file system has none; busy: RunFolderError."""
        import fcntl

        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = self._read(fd)
            os.close(fd)
            raise RunFolderError(f"{self.folder} is in use by another run ({_describe(holder)}); wait for it "
                                 f"to end or choose another folder") from None
        except OSError as exc:
            if exc.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
                os.close(fd)
                raise
            return False  # no locks on this file system: the holder is judged by its pid
        return True

    def _create(self):
        """Make the lock file appear whole: written and locked under a temporary name, then linked into
        place (which fails if another process made one meanwhile: None)."""
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=self.folder)
        except OSError as exc:
            raise RunFolderError(f"cannot write into {self.folder} ({exc.strerror}); choose a writable folder") \
                from None
        try:
            os.fchmod(fd, file_mode())
            self._flock(fd)
            self.fd = fd
            self._write()
            try:
                os.link(tmp, self.path)
            except FileExistsError:
                self.fd = None
                os.close(fd)
                return None
            except OSError:  # no hard links here: create it in place (a moment without content)
                self.fd = None
                os.close(fd)
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
                self._flock(fd)
                self.fd = fd
                self._write()
            return self
        except FileExistsError:
            return None
        finally:
            with contextlib.suppress(OSError):
                os.unlink(tmp)

    def acquire(self):
        """Take the lock: create the lock file, or take over a stale one (logged as a warning).

        Returns
        -------
        FolderLock
            This lock, held.

        Raises
        ------
        RunFolderError
            The folder is in use by a live run, cannot be written, or its lock keeps being replaced; or,
            on a file system without locks, a lock of another host (the message gives the command that
            clears it).
        """
        for _attempt in range(10):
            try:
                fd = os.open(self.path, os.O_RDWR)
            except FileNotFoundError:
                if self._create() is not None:
                    return self
                continue
            except OSError as exc:
                raise RunFolderError(f"cannot open {self.path} ({exc.strerror})") from None
            kernel_lock = self._flock(fd)
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # released and removed by its holder between our open and our flock: again
                os.close(fd)
                continue
            self.fd = fd
            holder = self._read(fd)
            if holder:
                self._take_over(holder, kernel_lock)
            self._write()
            return self
        raise RunFolderError(f"cannot lock {self.path}: it keeps being replaced; is another run starting there?")

    def _take_over(self, holder, kernel_lock):
        mine = holder.get("host") == self.record["host"]
        if not kernel_lock and not (mine and not _pid_alive(holder.get("pid"))):
            os.close(self.fd)
            self.fd = None
            if mine:
                raise RunFolderError(f"{self.folder} is in use by another run ({_describe(holder)})")
            raise RunFolderError(f"{self.path} is held by {_describe(holder)}, and this file system cannot tell "
                                 f"whether that run is alive; if it has ended, clear the lock with: rm {self.path}")
        logger.warning("%s: took over the stale lock of %s (that run ended without releasing it)",
                       self.folder, _describe(holder))

    @staticmethod
    def _read(fd) -> dict:
        try:
            os.lseek(fd, 0, os.SEEK_SET)
            data = os.read(fd, 4096)
            holder = json.loads(data.decode()) if data.strip() else {}
            return holder if isinstance(holder, dict) else {"pid": "?"}
        except (OSError, ValueError):
            return {"pid": "?", "host": "?", "started": "? (unreadable lock file)"}

    def _write(self):
        os.ftruncate(self.fd, 0)
        os.lseek(self.fd, 0, os.SEEK_SET)
        os.write(self.fd, (json.dumps(self.record) + "\n").encode())
        os.fsync(self.fd)

    def release(self):
        """Remove the lock file (if it still holds this lock's record) and drop the flock; nothing if not held."""
        if self.fd is None:
            return
        try:
            if self._read(self.fd) == self.record:
                os.unlink(self.path)
        except OSError:
            pass
        finally:
            os.close(self.fd)  # drops the flock
            self.fd = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()


@contextlib.contextmanager
def claimed(folder, *, create=True, lock_name=LOCK):
    """Create `folder` (with `create`) and hold its lock inside the block.  If the block fails and the
    folder holds no run afterwards (no checkpoint, no result.json), the session diffs written meanwhile and
    the folder itself, if this call created it, are removed: a run that saved nothing leaves nothing.

    Stale temporary files are removed once the lock is held (:func:`remove_stale_temporaries`).

    Parameters
    ----------
    folder : str or pathlib.Path
        The run folder.
    create : bool
        Create the folder (and its missing parents) if it does not exist.
    lock_name : str
        The lock file's name.

    Yields
    ------
    pathlib.Path
        The folder, locked.

    Raises
    ------
    RunFolderError
        The folder cannot be created, is not a folder, or is in use.
    """
    folder = Path(folder)
    created = []
    if create and not folder.exists():
        missing = [p for p in (folder, *folder.parents) if not p.exists()]
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise RunFolderError(f"cannot create {folder} ({exc.strerror})") from None
        created = missing
    elif not folder.is_dir():
        raise RunFolderError(f"{folder} is not a folder")
    try:
        lock = FolderLock(folder, lock_name).acquire()
    except BaseException:
        _remove_empty(created)
        raise
    remove_stale_temporaries(folder)
    try:
        yield folder
    except BaseException:
        lock.release()
        if not (folder / CHECKPOINT).exists() and not (folder / RESULT).exists():
            for diff in folder.glob("session-*.diff"):
                diff.unlink(missing_ok=True)
            _remove_empty(created)
        raise
    lock.release()


def _remove_empty(folders):
    for folder in folders:  # innermost first
        try:
            folder.rmdir()
        except OSError:
            return


def _temporary(folder: Path, name: str, data: bytes) -> str:
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=folder)
    try:
        os.fchmod(fd, file_mode())  # mkstemp's 0600 ignores the umask: a group may read the results
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
    except BaseException:
        os.unlink(tmp)
        raise
    return tmp


def write_output_set(folder, files: dict, *, remove=(), commit=RESULT) -> None:
    """Replace the files of a run as one set: `files` maps names to bytes (or text); `commit` is written last.

    Every file is first written to a temporary file in `folder`; then the old `commit` file and the names in
    `remove` are deleted, the others renamed into place, and `commit` last.  A failure before the renames
    changes nothing; one during them leaves no `commit` file, which readers take as "no result".

    Parameters
    ----------
    folder : str or pathlib.Path
        The run folder.
    files : dict
        File name -> bytes or str (encoded as UTF-8).
    remove : sequence of str
        Names deleted with the old `commit` file.
    commit : str
        The file written last, the mark of a complete set (default result.json).

    Raises
    ------
    RunFolderError
        A name of `files` or `remove` taken by a folder.
    OSError
        A failed write or rename, named by the result file meant.
    """
    folder = Path(folder)
    order = sorted(files, key=lambda name: name == commit)
    for name in (*order, *remove):
        if (folder / name).is_dir():
            raise RunFolderError(f"cannot replace {folder / name}: it is a folder; move it away")
    temporary, name = {}, commit
    try:
        for name in order:
            data = files[name]
            temporary[name] = _temporary(folder, name, data.encode() if isinstance(data, str) else data)
        for name in (commit, *remove):
            (folder / name).unlink(missing_ok=True)
        for name in order:
            os.replace(temporary[name], folder / name)
            del temporary[name]
    except OSError as exc:  # read-only, full, over quota: named by the result file meant
        if exc.errno is None:
            raise
        raise OSError(exc.errno, exc.strerror, str(folder / name)) from None
    finally:
        for tmp in temporary.values():
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
