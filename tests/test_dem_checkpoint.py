"""Checkpoint files (dem.checkpoint): exact round trip, and clear errors for broken or foreign files."""
import json
import zipfile

import numpy as np
import pytest

from dem import checkpoint
from dem.state import new_state


def a_state(seed=0, n=30):
    rng = np.random.default_rng(seed)
    state = new_state(rng.uniform(0.8, 1.2, n), rng.uniform(0, 10, (n, 2)), rng.normal(size=(n, 2)), 10.0, 10.0,
                      angular_velocity=rng.normal(size=n), dt=0.01)
    state.gear_pos[:, 2:, :] = rng.normal(size=(n, 3, 2)) * 1e-7  # higher Gear derivatives, all digits
    state.step, state.time, state.height, state.shift = 1234, 12.34 + 1e-13, 10.000000001, np.pi
    state.pair_i = np.array([0, 1, 2], dtype=np.int32)
    state.pair_j = np.array([3, 4, 5], dtype=np.int32)
    state.pair_history = rng.normal(size=3) * 1e-3
    state.pair_touching = np.array([1, 0, 1], dtype=np.uint8)
    state.pair_first = np.searchsorted(state.pair_i, np.arange(n + 1)).astype(np.int64)
    state.partner_first = np.searchsorted(state.pair_j, np.arange(n + 1)).astype(np.int64)
    state.partner_pairs = np.arange(3, dtype=np.int64)
    state.needs_rebuild = False
    return state


PARAMS = {"I": 0.1, "C": 0.0, "K": 0.001, "N": 30, "seed": 0}


def save(path, state, **overrides):
    kwargs = dict(params=PARAMS, accumulators={"mu": np.array([0.3, 0.31]), "profile_mass": np.ones((2, 8))},
                  progress={"samples": 2, "wall_time_s": 1.5})
    kwargs.update(overrides)
    return checkpoint.save_checkpoint(path, state, **kwargs)


def test_round_trip_is_exact(tmp_path):
    state = a_state()
    save(tmp_path / "c.npz", state)
    back = checkpoint.load_checkpoint(tmp_path / "c.npz")
    for name, value in state.to_dict().items():
        restored = getattr(back.state, name)
        assert type(restored) is type(value) or isinstance(value, np.ndarray), name
        assert np.array_equal(restored, value), name
        assert np.asarray(restored).dtype == np.asarray(value).dtype, name
    assert np.array_equal(back.accumulators["mu"], [0.3, 0.31])
    assert back.accumulators["profile_mass"].shape == (2, 8)
    assert back.progress == {"samples": 2, "wall_time_s": 1.5}
    assert back.params == PARAMS


def test_a_failed_save_keeps_the_previous_checkpoint(tmp_path):
    path = tmp_path / "c.npz"
    save(path, a_state(seed=1))
    before = path.read_bytes()
    with pytest.raises(ValueError, match="not a numeric array"):
        save(path, a_state(seed=2), accumulators={"bad": np.array([object()], dtype=object)})
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.npz"]


def test_truncated_file_is_named(tmp_path):
    path = tmp_path / "c.npz"
    save(path, a_state())
    path.write_bytes(path.read_bytes()[:500])
    with pytest.raises(checkpoint.CheckpointError, match=r"c\.npz is unreadable or corrupted"):
        checkpoint.load_checkpoint(path)


def test_flipped_bytes_are_caught_by_the_crc(tmp_path):
    path = tmp_path / "c.npz"
    save(path, a_state())
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as archive:
        info = archive.getinfo("state/gear_pos.npy")
    middle = info.header_offset + 30 + len(info.filename) + 200  # inside the member's data
    data[middle] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(checkpoint.CheckpointError, match="corrupted"):
        checkpoint.load_checkpoint(path)


def test_foreign_and_incompatible_files(tmp_path):
    other = tmp_path / "other.npz"
    np.savez(other, x=np.zeros(3))
    with pytest.raises(checkpoint.CheckpointError, match="has no header"):
        checkpoint.load_checkpoint(other)
    np.savez(other, header=np.array(json.dumps({"format": "something-else"})))
    with pytest.raises(checkpoint.CheckpointError, match="of format 'something-else'"):
        checkpoint.load_checkpoint(other)
    path = tmp_path / "c.npz"
    save(path, a_state())
    with np.load(path) as archive:
        members = {name: archive[name] for name in archive.files}
    header = json.loads(str(members["header"]))
    header["format_version"] = 99
    np.savez(path, **{**members, "header": np.array(json.dumps(header))})
    with pytest.raises(checkpoint.CheckpointError, match="format version 99"):
        checkpoint.load_checkpoint(path)
    header["format_version"] = checkpoint.FORMAT_VERSION
    del members["state/shift"]
    np.savez(path, **{**members, "header": np.array(json.dumps(header))})
    with pytest.raises(checkpoint.CheckpointError, match=r"missing \['state/shift'\]"):
        checkpoint.load_checkpoint(path)
    with pytest.raises(checkpoint.CheckpointError, match="does not exist"):
        checkpoint.load_checkpoint(tmp_path / "none.npz")


def test_resuming_with_other_parameters_is_refused(tmp_path):
    with pytest.raises(checkpoint.CheckpointError, match=r"another run; I: checkpoint 0.1, requested 0.2"):
        checkpoint.check_compatible(tmp_path / "c.npz", PARAMS, {**PARAMS, "I": 0.2})
    checkpoint.check_compatible(tmp_path / "c.npz", PARAMS, dict(PARAMS))


def _rewrite(path, **members):
    """The checkpoint at `path` with some members replaced, and a header that agrees with them: a file that
    passes the CRC and header checks but holds a state no kernel may see."""
    with np.load(path) as archive:
        arrays = {name: archive[name] for name in archive.files}
    header = json.loads(str(arrays.pop("header")))
    arrays.update(members)
    header["members"] = {name: [a.dtype.str, list(a.shape)] for name, a in arrays.items()}
    np.savez(path, header=np.array(json.dumps(header)), **arrays)


@pytest.mark.parametrize("members, match", [
    ({"state/pair_j": np.array([3, 4, 30], dtype=np.int32)}, r"pair_j holds grain 30; allowed: 0 to N - 1 = 29"),
    ({"state/pair_i": np.array([0, 1, -2], dtype=np.int32)}, r"pair_i holds grain -2"),
    ({"state/pair_i": np.array([0, 4, 2], dtype=np.int32)}, r"pair_i is not below pair_j|not sorted"),
    ({"state/gear_pos": np.full((30, 5, 2), np.nan)}, r"gear_pos holds a non-finite value"),
    ({"state/gear_rot": np.zeros((29, 5))}, r"gear_rot has shape \[29, 5\]; expected \[30, 5\]"),
    ({"state/pair_first": np.zeros(31, dtype=np.int64)}, r"pair_first\[1\] = 0 is inconsistent"),
    ({"state/partner_pairs": np.array([0, 1, 7], dtype=np.int64)}, r"partner_pairs holds a pair outside"),
    ({"state/height": np.array(-1.0)}, r"height = -1 is out of range"),
    ({"state/pair_touching": np.array([1, 0, 7], dtype=np.uint8)}, r"pair_touching holds values other than"),
])
def test_a_crafted_checkpoint_is_refused_naming_the_field(tmp_path, members, match):
    path = tmp_path / "c.npz"
    save(path, a_state())
    checkpoint.load_checkpoint(path)  # the original is fine
    _rewrite(path, **members)
    with pytest.raises(checkpoint.CheckpointError, match=r"holds an invalid state: .*" + match):
        checkpoint.load_checkpoint(path)


def test_accumulators_that_disagree_with_the_progress_are_refused(tmp_path):
    from dem import run

    inputs = run.RunInputs(I=0.1, C=0.5, K=1e-3, N=120, strain=0.1, seed=3, sample_strain=0.02)
    run.ShearRun.start(inputs, out=tmp_path).run(max_samples=3)
    _rewrite(tmp_path / "checkpoint.npz", **{"acc/P": np.zeros(2)})
    expected = r"inconsistent: accumulator P has shape \[2\], expected \[3\]"
    with pytest.raises(checkpoint.CheckpointError, match=expected):
        run.ShearRun.resume(tmp_path)
