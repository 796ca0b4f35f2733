"""Checkpoints: the whole State of a run, its accumulators and its progress, in one file, written atomically.

Layout: one uncompressed ``.npz`` (a zip of ``.npy`` members, each with its CRC-32) holding

- ``header``: a JSON string with the format name and version, the package version that wrote it, the
  run's parameters, its progress (steps done, strain, wall time, ...) and the dtype and shape of every
  other member;
- ``state/<field>``: every field of :class:`dem.state.State` (``State.to_dict``), scalars as 0-d arrays;
- ``acc/<name>``: the run's accumulators (time-series columns, per-sample profile sums), as arrays.

Nothing is pickled (``np.load(..., allow_pickle=False)``).  The file is written to a temporary file in the
same folder, fsync'ed and renamed over the old one (:func:`rheology.provenance.atomic_write_bytes`), so a
run killed mid-write keeps its previous checkpoint.  Reading a file that is truncated, corrupted, of
another format or version, inconsistent with its own header, or holding a State that fails
:func:`dem.state_check.check_state` (shapes, pair indices, non-finite values) raises :class:`CheckpointError`
naming the file and what is wrong.
"""
from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import rheology
from rheology.provenance import atomic_write_bytes, json_safe

from .state import State
from .state_check import check_state

FORMAT = "cohesive-rheology/dem-checkpoint"
FORMAT_VERSION = 1


class CheckpointError(ValueError):
    """A checkpoint that cannot be used: unreadable, corrupted, or incompatible with the run."""


@dataclass
class Checkpoint:
    """What a checkpoint restores.

    Attributes
    ----------
    state : State
        The engine state, bit for bit.
    params : dict
        The run's parameters as saved (JSON types).
    accumulators : dict
        Name -> numpy array: the run's time-series columns and profile sums.
    progress : dict
        The run's own progress (steps done, strain, wall time, ...; JSON types).
    version : str
        The package version that wrote the file.
    """

    state: State  # the engine state, bit for bit
    params: dict  # the run's parameters as saved (JSON types)
    accumulators: dict  # name -> numpy array
    progress: dict  # the run's own progress (JSON types)
    version: str  # package version that wrote the file


def _members(state, accumulators):
    members = {}
    for name, value in state.to_dict().items():
        members[f"state/{name}"] = np.asarray(value)
    for name, value in accumulators.items():
        array = np.asarray(value)
        if array.dtype == object:
            raise ValueError(f"accumulator {name!r} is not a numeric array (dtype object)")
        members[f"acc/{name}"] = array
    return members


def save_checkpoint(path, state, *, params, accumulators, progress):
    """Write `state`, `accumulators` (name -> array) and `progress` (JSON-able dict) to `path` atomically.

    Parameters
    ----------
    path : str or pathlib.Path
        The checkpoint file; its folder must exist.
    state : State
        The engine state.
    params : dict
        The run's parameters (JSON-able); :func:`check_compatible` compares them on resume.
    accumulators : dict
        Name -> numeric array (an object array raises ValueError).
    progress : dict
        The run's progress (JSON-able).

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ValueError
        An accumulator that is not a numeric array.
    """
    members = _members(state, accumulators)
    header = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "version": rheology.__version__,
        "params": json_safe(params),
        "progress": json_safe(progress),
        "members": {name: [a.dtype.str, list(a.shape)] for name, a in members.items()},
    }
    buffer = io.BytesIO()
    np.savez(buffer, header=np.array(json.dumps(header)), **members)
    return atomic_write_bytes(path, buffer.getvalue())


def load_checkpoint(path) -> "Checkpoint":
    """Read a checkpoint written by :func:`save_checkpoint`; every failure is a CheckpointError.

    Parameters
    ----------
    path : str or pathlib.Path
        The checkpoint file.

    Returns
    -------
    Checkpoint
        The state, parameters, accumulators, progress and writing version.

    Raises
    ------
    CheckpointError
        A missing, truncated, corrupted or inconsistent file, another format or version, or a State that
        fails :func:`dem.state_check.check_state`.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as exc:
        raise CheckpointError(f"checkpoint {path} is unreadable or corrupted ({exc}); "
                              f"delete it to start the run again") from exc
    if "header" not in arrays:
        raise CheckpointError(f"checkpoint {path} has no header: not a cohesive-rheology DEM checkpoint")
    try:
        header = json.loads(str(arrays.pop("header")))
    except json.JSONDecodeError as exc:
        raise CheckpointError(f"checkpoint {path} has a corrupted header ({exc})") from exc
    if header.get("format") != FORMAT:
        raise CheckpointError(f"checkpoint {path} is of format {header.get('format')!r}, expected {FORMAT!r}")
    if header.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(f"checkpoint {path} has format version {header.get('format_version')!r}; this "
                              f"version of cohesive-rheology reads version {FORMAT_VERSION} only")
    expected = header.get("members", {})
    if set(expected) != set(arrays):
        missing, extra = sorted(set(expected) - set(arrays)), sorted(set(arrays) - set(expected))
        raise CheckpointError(f"checkpoint {path} is inconsistent with its header: missing {missing}, "
                              f"unexpected {extra}")
    for name, (dtype, shape) in expected.items():
        if arrays[name].dtype.str != dtype or list(arrays[name].shape) != shape:
            raise CheckpointError(f"checkpoint {path}: member {name} is {arrays[name].dtype.str} "
                                  f"{list(arrays[name].shape)}, header says {dtype} {shape}")
    state_fields = {name[len("state/"):]: a for name, a in arrays.items() if name.startswith("state/")}
    try:
        state = State.from_dict(state_fields)
    except (ValueError, TypeError) as exc:
        raise CheckpointError(f"checkpoint {path} does not hold a State of this version ({exc})") from exc
    reference = state.to_dict()
    for name, value in reference.items():  # every field round-trips with its dtype
        if np.asarray(value).dtype != state_fields[name].dtype:
            raise CheckpointError(f"checkpoint {path}: state field {name} has dtype {state_fields[name].dtype}, "
                                  f"the engine expects {np.asarray(value).dtype}")
    try:
        check_state(state)
    except ValueError as exc:
        raise CheckpointError(f"checkpoint {path} holds an invalid state: {exc}; the file is damaged or was not "
                              f"written by this program; delete it to start the run again") from None
    accumulators = {name[len("acc/"):]: a for name, a in arrays.items() if name.startswith("acc/")}
    if not isinstance(header.get("params"), dict) or not isinstance(header.get("progress"), dict):
        raise CheckpointError(f"checkpoint {path} has a header without params or progress")
    return Checkpoint(state, header["params"], accumulators, header["progress"], header.get("version", "?"))


def check_compatible(path, saved_params, params):
    """Raise CheckpointError when the parameters a checkpoint was written with differ from `params`,
    naming each differing one.

    Parameters
    ----------
    path : str or pathlib.Path
        The checkpoint file, named in the message.
    saved_params : dict
        The parameters stored in the checkpoint (``Checkpoint.params``).
    params : dict
        The run's parameters, compared after :func:`rheology.provenance.json_safe`.

    Raises
    ------
    CheckpointError
        Any key whose value differs (or is present in one dict only).
    """
    params = json_safe(params)
    keys = sorted(set(saved_params) | set(params))
    differing = [f"{key}: checkpoint {saved_params.get(key)!r}, requested {params.get(key)!r}"
                 for key in keys if saved_params.get(key) != params.get(key)]
    if differing:
        raise CheckpointError(f"checkpoint {path} belongs to another run; " + "; ".join(differing))
