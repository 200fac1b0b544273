"""The dataset format: Experience arrays, validation, save and load (subsymbolic.experience)."""

from __future__ import annotations

import dataclasses
import io
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from experience_helpers import assert_same, make_experience
from subsymbolic.actions import ACTION_NAMES, Action
from subsymbolic.errors import InputError
from subsymbolic.experience import ARRAY_NAMES, Experience
from subsymbolic.io import atomic_save_npz, save_npz_with_metadata

FIXTURE_CHECK = HealthCheck.function_scoped_fixture


# --------------------------------------------------------------------------------------------
# Experience basics
# --------------------------------------------------------------------------------------------


def test_experience_converts_dtypes_and_is_read_only() -> None:
    exp = make_experience(n=7, s=3)
    assert exp.before.dtype == np.float64 and exp.action.dtype == np.int8
    assert exp.reset.dtype == bool
    assert len(exp) == exp.n_samples == 7 and exp.n_sensors == 3
    with pytest.raises(ValueError, match="read-only"):
        exp.before[0, 0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        exp.before = exp.after  # type: ignore[misc]


def test_constructor_copies_inputs() -> None:
    before = np.ones((2, 2))
    exp = Experience(before, np.array([0, 1]), np.ones((2, 2)), np.zeros((2, 3)),
                     np.zeros((2, 3)), np.zeros(2, bool), np.ones(2))
    before[0, 0] = 9.0
    assert exp.before[0, 0] == 1.0
    assert before.flags.writeable


def test_subset_and_counts() -> None:
    exp = make_experience(n=40, seed=3)
    counts = exp.action_counts()
    assert counts.sum() == 40
    for a in Action:
        sub = exp.subset(a)
        assert len(sub) == counts[a]
        assert (sub.action == a).all()
        np.testing.assert_array_equal(sub.before, exp.before[exp.action == a])
        np.testing.assert_array_equal(sub.pose_after, exp.pose_after[exp.action == a])
        assert sub.metadata["subset_action"] == ACTION_NAMES[a]
    with pytest.raises(ValueError, match="unknown action id 4"):
        exp.subset(4)


def test_empty_subset_cannot_be_saved(tmp_path: Path) -> None:
    exp = make_experience(n=3)
    missing = next(a for a in range(4) if a not in exp.action.tolist())
    empty = exp.subset(missing)
    assert len(empty) == 0
    with pytest.raises(ValueError, match="empty"):
        empty.save(tmp_path / "x.npz")
    assert not (tmp_path / "x.npz").exists()


# --------------------------------------------------------------------------------------------
# Saving and loading
# --------------------------------------------------------------------------------------------


def test_round_trip(tmp_path: Path) -> None:
    exp = make_experience(n=30, seed=1, arena="box", seed_value=4)
    path = exp.save(tmp_path / "sub" / "data.npz")
    back = Experience.load(path)
    assert_same(exp, back)
    assert back.metadata["arena"] == "box" and back.metadata["seed_value"] == 4
    assert back.metadata["format"] == "subsymbolic.experience"
    assert back.metadata["format_version"] == 1


@settings(max_examples=25, deadline=None, suppress_health_check=[FIXTURE_CHECK])
@given(n=st.integers(1, 20), s=st.integers(1, 20), seed=st.integers(0, 2**32 - 1))
def test_round_trip_property(tmp_path: Path, n: int, s: int, seed: int) -> None:
    exp = make_experience(n=n, s=s, seed=seed)
    back = Experience.load(exp.save(tmp_path / "p.npz"))
    assert_same(exp, back)
    assert back.metadata == {**exp.metadata, "format": "subsymbolic.experience",
                             "format_version": 1}


def test_save_is_byte_identical_with_fixed_zip_dates(tmp_path: Path) -> None:
    a, b = make_experience(60, seed=11), make_experience(60, seed=11)
    pa, pb = a.save(tmp_path / "a.npz"), b.save(tmp_path / "b.npz")
    assert pa.read_bytes() == pb.read_bytes()
    with zipfile.ZipFile(pa) as zf:
        assert {i.date_time for i in zf.infolist()} == {(1980, 1, 1, 0, 0, 0)}
        assert sorted(zf.namelist()) == sorted([f"{n}.npy" for n in ARRAY_NAMES]
                                               + ["metadata_json.npy"])
    c = make_experience(60, seed=12)
    assert c.save(tmp_path / "c.npz").read_bytes() != pa.read_bytes()


def test_save_replaces_existing_file_atomically(tmp_path: Path) -> None:
    out = tmp_path / "d.npz"
    make_experience(n=3).save(out)
    make_experience(n=9).save(out)
    assert len(Experience.load(out)) == 9
    assert [p.name for p in tmp_path.iterdir()] == ["d.npz"]


def _valid_arrays(n: int = 4, s: int = 3) -> dict[str, np.ndarray]:
    exp = make_experience(n=n, s=s, seed=5)
    return {name: np.array(arr) for name, arr in exp.arrays().items()}


def _write_raw(path: Path, arrays: dict[str, Any], metadata: dict[str, Any] | None = None) -> Path:
    save_npz_with_metadata(path, arrays, metadata if metadata is not None else
                           {"source": "simulation", "format": "subsymbolic.experience",
                            "format_version": 1})
    return path


def _load_error(path: Path) -> str:
    with pytest.raises(InputError) as info:
        Experience.load(path)
    message = str(info.value)
    assert message.startswith(str(path)), message
    return message


@pytest.mark.parametrize(
    ("name", "value", "expected"),
    [
        ("before", np.ones(4), "array 'before' must be 2-D"),
        ("after", np.ones((4, 2)), "array 'after' has shape (4, 2), expected (4, 3)"),
        ("after", np.ones((3, 3)), "array 'after' has shape (3, 3)"),
        ("action", np.zeros(5, np.int8), "array 'action' has shape (5,)"),
        ("reset", np.zeros((4, 1), bool), "array 'reset' has shape (4, 1)"),
        ("pose_before", np.zeros((4, 2)), "array 'pose_before' has shape (4, 2)"),
        ("pose_after", np.zeros(4), "array 'pose_after' has shape (4,)"),
        ("duration_s", np.ones(3), "array 'duration_s' has shape (3,)"),
        ("before", np.ones((0, 3)), "array 'before' holds no samples"),
        ("before", np.ones((4, 0)), "array 'before' has no sensors"),
    ],
)
def test_load_rejects_wrong_shapes(tmp_path: Path, name: str, value: np.ndarray,
                                   expected: str) -> None:
    arrays = _valid_arrays()
    arrays[name] = value
    if name == "before" and value.ndim == 2 and value.shape[0] == 0:
        arrays = {k: (v[:0] if k != "before" else value) for k, v in arrays.items()}
    if name == "before" and value.ndim == 2 and value.shape[1] == 0:
        arrays["after"] = np.ones((4, 0))
    assert expected in _load_error(_write_raw(tmp_path / "bad.npz", arrays))


@pytest.mark.parametrize("name", ["before", "after"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_load_rejects_non_finite_ranges(tmp_path: Path, name: str, bad: float) -> None:
    arrays = _valid_arrays()
    arrays[name][2, 1] = bad
    message = _load_error(_write_raw(tmp_path / "nan.npz", arrays))
    assert f"array {name!r} has a NaN or infinite range (sample 2)" in message


def test_load_rejects_negative_range(tmp_path: Path) -> None:
    arrays = _valid_arrays()
    arrays["after"][1, 0] = -0.1
    assert "array 'after' has a negative range (sample 1)" in _load_error(
        _write_raw(tmp_path / "neg.npz", arrays))


@pytest.mark.parametrize("bad", [4, -1, 100])
def test_load_rejects_unknown_action_ids(tmp_path: Path, bad: int) -> None:
    arrays = _valid_arrays()
    arrays["action"] = arrays["action"].astype(np.int64)
    arrays["action"][3] = bad
    message = _load_error(_write_raw(tmp_path / "act.npz", arrays))
    assert f"array 'action' has unknown action id {bad} (sample 3)" in message


@pytest.mark.parametrize(
    ("name", "value", "expected"),
    [
        ("action", np.zeros(4, np.float64), "array 'action' has dtype float64"),
        ("before", np.full((4, 3), "1.0"), "array 'before' has dtype <U3"),
        ("after", np.ones((4, 3), np.complex128), "array 'after' has dtype complex128"),
        ("reset", np.array([0.0, 1.0, 0.0, 0.0]), "array 'reset' has dtype float64"),
        ("reset", np.array([0, 2, 0, 0]), "array 'reset' has dtype int64"),
    ],
)
def test_load_rejects_wrong_dtypes(tmp_path: Path, name: str, value: np.ndarray,
                                   expected: str) -> None:
    arrays = _valid_arrays()
    arrays[name] = value
    assert expected in _load_error(_write_raw(tmp_path / "dtype.npz", arrays))


def test_load_accepts_castable_dtypes(tmp_path: Path) -> None:
    arrays = _valid_arrays()
    arrays["before"] = (arrays["before"] * 100).astype(np.int32)
    arrays["action"] = arrays["action"].astype(np.uint8)
    arrays["reset"] = arrays["reset"].astype(np.int64)
    arrays["duration_s"] = arrays["duration_s"].astype(np.float32)
    exp = Experience.load(_write_raw(tmp_path / "cast.npz", arrays))
    assert exp.before.dtype == np.float64 and exp.action.dtype == np.int8
    assert exp.reset.dtype == bool and exp.duration_s.dtype == np.float64


def test_load_rejects_missing_arrays(tmp_path: Path) -> None:
    arrays = _valid_arrays()
    del arrays["after"], arrays["reset"]
    assert "missing arrays 'after', 'reset'" in _load_error(
        _write_raw(tmp_path / "miss.npz", arrays))


def test_load_rejects_missing_metadata(tmp_path: Path) -> None:
    path = tmp_path / "nometa.npz"
    atomic_save_npz(path, _valid_arrays())
    assert "missing metadata" in _load_error(path)


@pytest.mark.parametrize(
    ("meta", "expected"),
    [
        ({"source": "simulation", "format": "subsymbolic.model"}, "not an experience dataset"),
        ({"source": "simulation", "format_version": 99}, "format version 99 is not supported"),
        ({"source": "simulation", "format_version": True}, "format version True is not supported"),
        ({"source": "dream"}, "metadata 'source' must be one of simulation, csv"),
        ({}, "metadata 'source' must be one of"),
    ],
)
def test_load_rejects_bad_metadata(tmp_path: Path, meta: dict[str, Any], expected: str) -> None:
    assert expected in _load_error(_write_raw(tmp_path / "meta.npz", _valid_arrays(), meta))


def test_load_rejects_truncated_file(tmp_path: Path) -> None:
    good = make_experience(n=50).save(tmp_path / "good.npz")
    data = good.read_bytes()
    for cut in (len(data) // 2, len(data) - 10, 30):
        bad = tmp_path / f"cut{cut}.npz"
        bad.write_bytes(data[:cut])
        assert "corrupt" in _load_error(bad) or "not an .npz" in _load_error(bad)


def test_load_rejects_a_non_npz_file(tmp_path: Path) -> None:
    path = tmp_path / "text.npz"
    path.write_text("hello")
    assert "corrupt or truncated" in _load_error(path)


UNPICKLED: list[str] = []


def _mark(text: str) -> str:
    UNPICKLED.append(text)
    return text


class _Trap:
    def __reduce__(self) -> tuple[Any, tuple[str]]:
        return (_mark, ("unpickled!",))


def test_load_refuses_pickles_without_unpickling(tmp_path: Path) -> None:
    # the trap really does run when unpickled: the test would notice an unpickling loader
    pickle.loads(pickle.dumps(_Trap()))
    assert UNPICKLED == ["unpickled!"]
    UNPICKLED.clear()

    arrays: dict[str, Any] = _valid_arrays()
    obj = np.empty(4, dtype=object)
    obj[:] = [_Trap() for _ in range(4)]
    arrays["action"] = obj
    buf = io.BytesIO()
    np.savez(buf, **arrays, metadata_json=np.frombuffer(b'{"source": "simulation"}', np.uint8))
    path = tmp_path / "pickle.npz"
    path.write_bytes(buf.getvalue())
    message = _load_error(path)
    assert "'action' holds Python objects (a pickle); refused" in message
    assert UNPICKLED == []


def test_load_missing_file(tmp_path: Path) -> None:
    assert _load_error(tmp_path / "nope.npz").endswith("file not found")


def test_nan_poses_only_for_csv(tmp_path: Path) -> None:
    arrays = _valid_arrays()
    arrays["pose_before"][0] = np.nan
    arrays["duration_s"][1] = np.nan
    assert "array 'pose_before' has a NaN or infinite value" in _load_error(
        _write_raw(tmp_path / "p.npz", arrays))
    exp = Experience.load(_write_raw(tmp_path / "q.npz", arrays, {"source": "csv"}))
    assert np.isnan(exp.pose_before[0]).all() and np.isnan(exp.duration_s[1])
    arrays["pose_after"][2, 0] = np.inf
    assert "array 'pose_after' has a NaN or infinite value" in _load_error(
        _write_raw(tmp_path / "r.npz", arrays, {"source": "csv"}))


def test_constructor_raises_on_bad_input() -> None:
    arrays = _valid_arrays()
    arrays["action"][0] = 7
    with pytest.raises(InputError, match="unknown action id 7"):
        Experience(**arrays, metadata={"source": "simulation"})


# --------------------------------------------------------------------------------------------
# The number of actions is the data's
# --------------------------------------------------------------------------------------------


def test_a_dataset_without_an_action_count_has_the_sonar_robots_four(tmp_path: Path) -> None:
    # written as every dataset was before datasets said how many actions they have
    path = _write_raw(tmp_path / "old.npz", _valid_arrays())
    exp = Experience.load(path)
    assert "n_actions" not in exp.metadata
    assert exp.n_actions == 4 and exp.action_names == ACTION_NAMES
    assert exp.action_counts().shape == (4,)


@pytest.mark.parametrize("n_actions", [3, 6])
def test_a_dataset_with_its_own_action_count_round_trips(tmp_path: Path, n_actions: int) -> None:
    arrays = _valid_arrays(n=12)
    arrays["action"] = np.arange(12) % n_actions
    names = [f"move {i}" for i in range(n_actions)]
    meta = {"source": "simulation", "n_actions": n_actions, "action_names": names}
    exp = Experience(**arrays, metadata=meta)
    back = Experience.load(exp.save(tmp_path / "data.npz"))
    assert back.n_actions == n_actions and back.action_names == tuple(names)
    assert back.action_counts().tolist() == np.bincount(arrays["action"]).tolist()
    assert back.subset(n_actions - 1).metadata["subset_action"] == names[-1]
    with pytest.raises(ValueError, match=f"ids are 0..{n_actions - 1}"):
        back.subset(n_actions)
    unnamed = Experience(**arrays, metadata={"source": "simulation", "n_actions": n_actions})
    assert unnamed.action_names == tuple(f"action {i}" for i in range(n_actions))


@pytest.mark.parametrize(
    ("meta", "action", "expected"),
    [
        ({"n_actions": 3}, 3, "unknown action id 3 (sample 0); ids are 0..2"),
        ({"n_actions": 0}, 0, "metadata 'n_actions' must be an integer 1..127, got 0"),
        ({"n_actions": True}, 0, "metadata 'n_actions' must be an integer"),
        ({"n_actions": "6"}, 0, "metadata 'n_actions' must be an integer"),
        ({"n_actions": 3, "action_names": ["a", "b"]}, 0, "must be a list of 3 names"),
        ({"action_names": ["a", "b", "c", ""]}, 0, "must be a list of 4 names"),
    ],
)
def test_load_rejects_a_bad_action_count(
    tmp_path: Path, meta: dict[str, Any], action: int, expected: str
) -> None:
    arrays = _valid_arrays()
    arrays["action"] = np.full(4, action)
    full = {"source": "simulation", "format": "subsymbolic.experience", "format_version": 1,
            **meta}
    assert expected in _load_error(_write_raw(tmp_path / "n.npz", arrays, full))
