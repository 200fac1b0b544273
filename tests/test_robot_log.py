"""A robot's CSV log as an experience (subsymbolic.robot_log, Experience.from_csv)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from experience_helpers import assert_same
from subsymbolic import __version__
from subsymbolic.actions import ACTION_NAMES, Action
from subsymbolic.errors import InputError
from subsymbolic.experience import Experience

FIXTURES = Path(__file__).parent / "fixtures" / "exploration"
FIXTURE_CHECK = HealthCheck.function_scoped_fixture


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


def test_read_csv_log_gives_arrays_and_metadata_without_the_format(tmp_path: Path) -> None:
    """The parser knows the log, not the dataset format: Experience.from_csv adds that."""
    from subsymbolic.robot_log import read_csv_log

    log = tmp_path / "log.csv"
    log.write_text("r0,r1,action\n1.0,2.0,forward\n0.5,2.0,left\n0.5,1.8,\n")
    arrays, meta = read_csv_log(log, None)
    assert list(arrays) == ["before", "action", "after", "pose_before", "pose_after", "reset",
                            "duration_s"]
    assert arrays["action"].tolist() == [0, 2] and arrays["after"][1].tolist() == [0.5, 1.8]
    assert "format" not in meta and meta["source"] == "csv" and meta["log"] == "log.csv"
    exp = Experience.from_csv(log)
    assert exp.metadata["format"] == "subsymbolic.experience"
    assert exp.metadata["format_version"] == 1
