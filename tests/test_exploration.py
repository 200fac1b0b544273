"""Tests of subsymbolic.exploration: Experience files, CSV logs and the exploration phase."""

from __future__ import annotations

import dataclasses
import io
import math
import pickle
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from subsymbolic import __version__
from subsymbolic.actions import ACTION_NAMES, Action
from subsymbolic.config import ExplorationConfig, RobotConfig
from subsymbolic.errors import InputError
from subsymbolic.exploration import ARRAY_NAMES, Experience, explore
from subsymbolic.io import atomic_save_npz, save_npz_with_metadata

FIXTURES = Path(__file__).parent / "fixtures" / "exploration"
FIXTURE_CHECK = HealthCheck.function_scoped_fixture


def exploration_config(**values: Any) -> ExplorationConfig:
    return ExplorationConfig.model_validate(values)


DEFAULT_ROBOT = RobotConfig.model_validate({})

# --------------------------------------------------------------------------------------------
# A small stand-in world: a square room with 16 ideal sonars (independent of subsymbolic.world)
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class FakeArena:
    name: str = "box"


@dataclasses.dataclass(frozen=True)
class FakeOutcome:
    pose: np.ndarray
    duration_s: float
    reflex: bool


class FakeWorld:
    """A ``side_m`` square walled room; the exploration region leaves out a strip on the right."""

    def __init__(self, side_m: float = 6.0, region_max_x_m: float = 5.0) -> None:
        self.side_m = side_m
        self.region_max_x_m = region_max_x_m
        self.arena = FakeArena()
        self.robot = DEFAULT_ROBOT
        self._pose = np.array([1.0, 1.0, 0.0])
        self.sense_calls = 0

    @property
    def pose(self) -> np.ndarray:
        return self._pose.copy()

    def set_pose(self, pose: Sequence[float]) -> None:
        self._pose = np.asarray(pose, dtype=float).copy()

    def wall_distance(self, x: float, y: float) -> float:
        return float(min(x, self.side_m - x, y, self.side_m - y))

    def distance_to_nearest_wall(self, x: float, y: float) -> float:
        return self.wall_distance(x, y)

    def in_exploration_region(self, x: float, y: float) -> bool:
        return 0.0 <= x <= self.region_max_x_m and 0.0 <= y <= self.side_m

    def sense(self, rng: np.random.Generator) -> np.ndarray:
        self.sense_calls += 1
        x, y, h = self._pose
        angles = h + np.arange(16) * 2 * np.pi / 16
        c, s = np.cos(angles), np.sin(angles)
        with np.errstate(divide="ignore"):
            tx = np.where(c > 0, (self.side_m - x) / c, np.where(c < 0, -x / c, np.inf))
            ty = np.where(s > 0, (self.side_m - y) / s, np.where(s < 0, -y / s, np.inf))
        ranges = np.minimum(tx, ty) + rng.normal(0.0, 0.01, 16)
        return np.clip(ranges, 0.15, 5.0)

    def step(self, action: int, rng: np.random.Generator) -> FakeOutcome:
        x, y, h = self._pose
        reflex = False
        if action in (Action.FORWARD, Action.BACKWARD):
            d = 0.5 * (1 if action == Action.FORWARD else -1) * (1 + rng.normal(0, 0.05))
            nx, ny = x + d * math.cos(h), y + d * math.sin(h)
            if self.wall_distance(nx, ny) < 0.2:
                nx, ny, reflex = x, y, True
            x, y, duration = nx, ny, abs(d) / 0.2 + 1.0
        else:
            turn = math.radians(40.0) * (1 if action == Action.LEFT else -1)
            h = (h + turn * (1 + rng.normal(0, 0.05))) % (2 * math.pi)
            duration = 40.0 / 30.0 + 1.0
        self._pose = np.array([x, y, h])
        return FakeOutcome(self.pose, duration, reflex)

    def random_pose_near_wall(
        self, rng: np.random.Generator, min_m: float, max_m: float
    ) -> np.ndarray:
        d = rng.uniform(min_m, max_m)
        wall = rng.integers(3)  # left, bottom, top: never the strip outside the region
        if wall == 0:
            x, y = d, rng.uniform(d, self.side_m - d)
        else:
            x, y = rng.uniform(d, self.region_max_x_m), d if wall == 1 else self.side_m - d
        return np.array([x, y, rng.uniform(0, 2 * math.pi)])


def fake_explore(steps: int, seed: int, **kwargs: Any) -> tuple[Experience, FakeWorld]:
    world = FakeWorld()
    exp = explore(world, steps, np.random.default_rng(seed), **kwargs)
    return exp, world


def make_experience(n: int = 5, s: int = 16, seed: int = 0, **meta: Any) -> Experience:
    rng = np.random.default_rng(seed)
    return Experience(
        before=rng.uniform(0.15, 5.0, (n, s)),
        action=rng.integers(0, 4, n),
        after=rng.uniform(0.15, 5.0, (n, s)),
        pose_before=rng.uniform(0, 3, (n, 3)),
        pose_after=rng.uniform(0, 3, (n, 3)),
        reset=rng.random(n) < 0.2,
        duration_s=rng.uniform(1, 4, n),
        metadata={"source": "simulation", **meta},
    )


def assert_same(a: Experience, b: Experience) -> None:
    for name in ARRAY_NAMES:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype, name
        np.testing.assert_array_equal(x, y, err_msg=name)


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
    a, _ = fake_explore(60, seed=11)
    b, _ = fake_explore(60, seed=11)
    pa, pb = a.save(tmp_path / "a.npz"), b.save(tmp_path / "b.npz")
    assert pa.read_bytes() == pb.read_bytes()
    with zipfile.ZipFile(pa) as zf:
        assert {i.date_time for i in zf.infolist()} == {(1980, 1, 1, 0, 0, 0)}
        assert sorted(zf.namelist()) == sorted([f"{n}.npy" for n in ARRAY_NAMES]
                                               + ["metadata_json.npy"])
    c, _ = fake_explore(60, seed=12)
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
# CSV logs
# --------------------------------------------------------------------------------------------


def _csv_error(path: Path, **kwargs: Any) -> str:
    with pytest.raises(InputError) as info:
        Experience.from_csv(path, **kwargs)
    message = str(info.value)
    assert message.startswith(str(path)), message
    return message


def test_csv_fixture_log() -> None:
    path = FIXTURES / "magellan_log.csv"
    exp = Experience.from_csv(path)
    rows = np.loadtxt(path, delimiter=",", comments="#", skiprows=3, usecols=range(16))
    # episodes a (rows 0-3) and b (rows 4-6): triples (0,1), (1,2), (2,3), (4,5), (5,6)
    first, second = [0, 1, 2, 4, 5], [1, 2, 3, 5, 6]
    np.testing.assert_array_equal(exp.before, rows[first])
    np.testing.assert_array_equal(exp.after, rows[second])
    assert exp.action.tolist() == [Action.FORWARD, Action.LEFT, Action.RIGHT,
                                   Action.FORWARD, Action.LEFT]
    assert exp.reset.tolist() == [False, False, False, True, False]
    np.testing.assert_allclose(exp.pose_before[1], [1.5, 0.8, math.radians(40)])
    np.testing.assert_allclose(exp.pose_after[2], [2.5, 0.8, math.radians(120)])
    np.testing.assert_allclose(exp.duration_s, [3.5, 2.33, 2.33, 3.5, 2.33])
    meta = exp.metadata
    assert meta["source"] == "csv" and meta["resets"] == 1 and meta["episodes"] == 2
    assert meta["rows"] == 7 and meta["steps"] == 5 and meta["log"] == "magellan_log.csv"
    assert meta["version"] == __version__ and meta["poses_known"] is True


def test_csv_round_trip_through_npz(tmp_path: Path) -> None:
    exp = Experience.from_csv(FIXTURES / "magellan_log.csv")
    back = Experience.load(exp.save(tmp_path / "log.npz"))
    assert_same(exp, back)
    assert back.metadata["source"] == "csv"


def test_csv_minimal_without_poses(tmp_path: Path) -> None:
    path = tmp_path / "min.csv"
    path.write_text("r0,r1,action\n1,2,0\n 1.5 , 2.5 , Backward \n3,4,\n", encoding="utf-8")
    exp = Experience.from_csv(path)
    assert exp.action.tolist() == [0, 1]
    np.testing.assert_array_equal(exp.after, [[1.5, 2.5], [3.0, 4.0]])
    assert np.isnan(exp.pose_before).all() and np.isnan(exp.duration_s).all()
    assert not exp.reset.any() and exp.metadata["poses_known"] is False


def test_csv_accepts_bom_and_column_order(tmp_path: Path) -> None:
    path = tmp_path / "bom.csv"
    path.write_bytes("\ufeffaction,r1,r0\nleft,2,1\nright,4,3\n".encode())
    exp = Experience.from_csv(path)
    np.testing.assert_array_equal(exp.before, [[1.0, 2.0]])
    np.testing.assert_array_equal(exp.after, [[3.0, 4.0]])
    assert exp.action.tolist() == [Action.LEFT]


def test_csv_max_range_clips(tmp_path: Path) -> None:
    path = tmp_path / "clip.csv"
    path.write_text("r0,r1,action\n1,9.5,forward\n7,2,left\n3,4,\n")
    exp = Experience.from_csv(path, max_range_m=5.0)
    np.testing.assert_array_equal(exp.before, [[1.0, 5.0], [5.0, 2.0]])
    assert exp.metadata["clipped_readings"] == 2 and exp.metadata["max_range_m"] == 5.0
    assert "positive" in _csv_error(path, max_range_m=-1.0)


@pytest.mark.parametrize(
    ("row", "expected"),
    [
        ("1,abc,forward", "line 4: range r1 'abc' is not a number"),
        ("1,2", "line 4: expected 3 columns, found 2"),
        ("1,2,forward,9", "line 4: expected 3 columns, found 4"),
        ("nan,2,forward", "line 4: range r0 is 'nan', not a finite number"),
        ("1,inf,forward", "line 4: range r1 is 'inf', not a finite number"),
        ("1,-0.5,forward", "line 4: range r1 is negative (-0.5)"),
        ("1,2,jump", "line 4: unknown action 'jump'"),
        ("1,2,4", "line 4: unknown action '4'"),
        ("1,2,1.0", "line 4: unknown action '1.0'"),
        ('1,2,"forward', "line 4: malformed CSV"),
        ("1,2,", "line 4: the action is empty but the next row continues the episode"),
    ],
)
def test_csv_bad_row_names_the_line(tmp_path: Path, row: str, expected: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(f"# header next\nr0,r1,action\n1,2,left\n{row}\n3,3,right\n")
    assert expected in _csv_error(path)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "no header row"),
        ("# only a comment\n\n", "no header row"),
        ("r0,r1,action\n", "no triples"),
        ("r0,r1,action\n1,2,left\n", "no triples"),
        ("r0,r2,action\n1,2,left\n", "line 1: range columns must be r0..r1 without gaps"),
        ("r0,r1\n1,2\n", "line 1: the header has no 'action' column"),
        ("action\nleft\n", "line 1: the header names no range columns"),
        ("r0,r0,action\n", "line 1: column 'r0' appears twice"),
        ("r0,r01,action\n", "line 1: unknown column 'r01'"),
        ("r0,action,speed\n", "line 1: unknown column 'speed'"),
        ("r0,action,x_m,y_m\n", "pose columns must come together"),
    ],
)
def test_csv_bad_structure(tmp_path: Path, text: str, expected: str) -> None:
    path = tmp_path / "s.csv"
    path.write_text(text)
    assert expected in _csv_error(path)


def test_csv_bad_pose_and_duration(tmp_path: Path) -> None:
    path = tmp_path / "pose.csv"
    path.write_text("r0,action,x_m,y_m,heading_deg,duration_s\n1,left,0,0,x,1\n2,left,0,0,0,1\n")
    assert "line 2: heading_deg 'x' is not a number" in _csv_error(path)
    path.write_text("r0,action,x_m,y_m,heading_deg,duration_s\n1,left,0,0,0,-2\n2,left,,,,\n")
    assert "line 2: duration_s is negative" in _csv_error(path)


def test_csv_wrong_encoding(tmp_path: Path) -> None:
    path = tmp_path / "latin.csv"
    path.write_bytes("# caf\xe9\nr0,action\n1,left\n2,left\n".encode("latin-1"))
    assert "not UTF-8 text" in _csv_error(path)


def test_csv_missing_file(tmp_path: Path) -> None:
    assert _csv_error(tmp_path / "none.csv").endswith("file not found")
    assert _csv_error(tmp_path).endswith("not a regular file")


def test_csv_episodes(tmp_path: Path) -> None:
    path = tmp_path / "ep.csv"
    path.write_text(
        "r0,action,episode\n"
        "1,forward,1\n2,left,1\n"  # episode 1: one triple
        "3,right,2\n"  # episode 2: a single row, no triple
        "4,backward,3\n5,forward,3\n6,,3\n"  # episode 3: two triples after a reset
    )
    exp = Experience.from_csv(path)
    np.testing.assert_array_equal(exp.before[:, 0], [1, 4, 5])
    np.testing.assert_array_equal(exp.after[:, 0], [2, 5, 6])
    assert exp.action.tolist() == [0, 1, 0]
    assert exp.reset.tolist() == [False, True, False]
    assert exp.metadata["resets"] == 1 and exp.metadata["episodes"] == 3


@settings(max_examples=40, deadline=None, suppress_health_check=[FIXTURE_CHECK])
@given(
    rows=st.lists(
        st.tuples(
            st.lists(st.floats(0, 10, allow_nan=False, width=32), min_size=3, max_size=3),
            st.sampled_from([*ACTION_NAMES, "0", "1", "2", "3", "LEFT"]),
            st.integers(0, 2),
        ),
        min_size=2,
        max_size=25,
    )
)
def test_csv_matches_an_independent_oracle(tmp_path: Path, rows: list[Any]) -> None:
    path = tmp_path / "h.csv"
    lines = ["r0,r1,r2,action,episode"]
    lines += [f"{r[0]!r},{r[1]!r},{r[2]!r},{a},{e}" for r, a, e in rows]
    path.write_text("\n".join(lines) + "\n")
    pairs = [i for i in range(len(rows) - 1) if rows[i][2] == rows[i + 1][2]]
    if not pairs:
        assert "no triples" in _csv_error(path)
        return
    exp = Experience.from_csv(path)
    ids = {name: k for k, name in enumerate(ACTION_NAMES)} | {str(k): k for k in range(4)}
    assert exp.action.tolist() == [ids[rows[i][1].lower()] for i in pairs]
    np.testing.assert_array_equal(exp.before, [rows[i][0] for i in pairs])
    np.testing.assert_array_equal(exp.after, [rows[i + 1][0] for i in pairs])
    expected_reset = [k > 0 and pairs[k - 1] != i - 1 for k, i in enumerate(pairs)]
    assert exp.reset.tolist() == expected_reset


# --------------------------------------------------------------------------------------------
# explore() on the fake world
# --------------------------------------------------------------------------------------------


def test_explore_shapes_and_metadata() -> None:
    exp, _ = fake_explore(300, seed=2)
    assert exp.before.shape == exp.after.shape == (300, 16)
    assert exp.pose_before.shape == (300, 3)
    meta = exp.metadata
    assert meta["source"] == "simulation" and meta["arena"] == "box"
    assert meta["robot"] == DEFAULT_ROBOT.model_dump(mode="json")
    assert meta["steps"] == 300 and meta["resets"] == exp.n_resets
    assert meta["seed"] is None and meta["version"] == __version__
    assert "steps" not in meta["exploration"]
    assert meta["exploration"]["far_from_wall_m"] == exploration_config().far_from_wall_m


def test_explore_chains_perceptions_and_resets_by_the_rule() -> None:
    cfg = exploration_config(far_from_wall_m=1.2, reset_max_m=1.1)
    exp, world = fake_explore(1500, seed=4, config=cfg)
    assert exp.n_resets > 5  # the 6 m room's centre is 3 m from every wall
    # one sense per step, plus the first perception and one after every later reset
    assert world.sense_calls == 1500 + 1 + exp.n_resets - int(exp.reset[0])

    for i in range(1, len(exp)):
        x, y, _ = exp.pose_after[i - 1]
        wandered = world.wall_distance(x, y) > 1.2 or x > world.region_max_x_m
        assert exp.reset[i] == wandered, i
        if not exp.reset[i]:
            np.testing.assert_array_equal(exp.before[i], exp.after[i - 1])
            np.testing.assert_array_equal(exp.pose_before[i], exp.pose_after[i - 1])
        else:
            d = world.wall_distance(*exp.pose_before[i, :2])
            assert cfg.reset_min_m <= d <= cfg.reset_max_m
    assert all(
        world.wall_distance(x, y) <= 1.2 and x <= world.region_max_x_m
        for x, y in exp.pose_before[:, :2]
    )
    durations = {round(d, 6) for d in exp.duration_s[exp.action >= 2]}
    assert durations == {round(40 / 30 + 1, 6)}


def test_explore_actions_are_uniform() -> None:
    exp, _ = fake_explore(4000, seed=8)
    fractions = exp.action_counts() / len(exp)
    assert ((fractions > 0.22) & (fractions < 0.28)).all(), fractions


def test_explore_is_deterministic() -> None:
    a, _ = fake_explore(200, seed=21)
    b, _ = fake_explore(200, seed=21)
    c, _ = fake_explore(200, seed=22)
    assert_same(a, b)
    assert not np.array_equal(a.before, c.before)


def test_explore_start_pose_and_progress() -> None:
    calls: list[int] = []
    exp, _ = fake_explore(25, seed=3, start_pose=(3.0, 3.0, 0.0), progress=calls.append)
    assert calls == [1] * 25
    assert exp.reset[0]  # the room's centre is far from every wall: reset before action 0
    near, _ = fake_explore(5, seed=3, start_pose=(0.5, 3.0, 0.0))
    assert not near.reset[0]
    np.testing.assert_array_equal(near.pose_before[0], [0.5, 3.0, 0.0])


@pytest.mark.parametrize("steps", [0, -3, 2.5, True])
def test_explore_rejects_bad_steps(steps: Any) -> None:
    with pytest.raises(ValueError, match="steps must be an integer >= 1"):
        explore(FakeWorld(), steps, np.random.default_rng(0))


def test_explore_rejects_inconsistent_sensor_count() -> None:
    class Shrinking(FakeWorld):
        def sense(self, rng: np.random.Generator) -> np.ndarray:
            out = super().sense(rng)
            return out if self.sense_calls == 1 else out[:8]

    with pytest.raises(RuntimeError, match=r"world\.sense returned shape"):
        explore(Shrinking(), 3, np.random.default_rng(0))


# --------------------------------------------------------------------------------------------
# explore() on the real world (subsymbolic.world): a broken import fails these, never skips them
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def lab_experience() -> Experience:
    from subsymbolic.exploration import explore_arena

    return explore_arena("lab", 2823, seed=1)


def test_lab_exploration_like_the_paper(lab_experience: Experience) -> None:
    exp = lab_experience
    robot = DEFAULT_ROBOT
    assert len(exp) == 2823 and exp.n_sensors == robot.sonar.count
    for arr in (exp.before, exp.after):
        assert arr.min() >= robot.sonar.min_range_m
        assert arr.max() <= robot.sonar.max_range_m
    fractions = exp.action_counts() / len(exp)
    assert ((fractions >= 0.20) & (fractions <= 0.30)).all(), fractions
    assert exp.metadata["arena"] == "lab" and exp.metadata["seed"] == 1
    assert exp.metadata["resets"] == exp.n_resets
    assert np.isfinite(exp.pose_before).all() and (exp.duration_s > 0).all()
    chained = ~exp.reset[1:]
    np.testing.assert_array_equal(exp.before[1:][chained], exp.after[:-1][chained])


def test_lab_exploration_is_byte_identical(lab_experience: Experience, tmp_path: Path) -> None:
    from subsymbolic.exploration import explore_arena

    again = explore_arena("lab", 2823, seed=1)
    assert lab_experience.save(tmp_path / "a.npz").read_bytes() == again.save(
        tmp_path / "b.npz").read_bytes()


def test_real_world_explore_reset_rule() -> None:
    from subsymbolic.world import World, load_arena

    world = World(load_arena("lab"))
    cfg = exploration_config()
    exp = explore(world, 400, np.random.default_rng(5), config=cfg)
    for i in range(1, len(exp)):
        x, y, _ = exp.pose_after[i - 1]
        wandered = (not world.in_exploration_region(x, y)
                    or world.distance_to_nearest_wall(x, y) > cfg.far_from_wall_m)
        assert exp.reset[i] == wandered


def test_explore_arena_rejects_negative_seed() -> None:
    from subsymbolic.exploration import explore_arena

    with pytest.raises(InputError, match="seed must be a non-negative integer"):
        explore_arena("lab", 10, seed=-1)
