"""A real robot's CSV log as perception-action-perception triples (``docs/dataset-format.md``).

Each data row holds the ranges sensed before the row's action and the action; consecutive rows of
one episode form the triples. :func:`read_csv_log` returns the arrays and metadata of an
:class:`~subsymbolic.experience.Experience`, which :meth:`Experience.from_csv
<subsymbolic.experience.Experience.from_csv>` validates and wraps.
"""

from __future__ import annotations

import csv
import math
import re
from array import array
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from subsymbolic._version import __version__
from subsymbolic.actions import ACTION_NAMES, N_ACTIONS
from subsymbolic.config import CameraConfig, InfraredConfig
from subsymbolic.errors import InputError, check_digits
from subsymbolic.io import file_kind

__all__ = ["MAX_CSV_BYTES", "read_csv_log"]

#: Largest CSV log we agree to read (bytes): 64 MiB, about half a million rows of 16 ranges,
#: which the csv parser reads in about a minute.
MAX_CSV_BYTES = 64 << 20

_POSE_COLUMNS = ("x_m", "y_m", "heading_deg")
_ACTION_IDS = tuple(str(i) for i in range(N_ACTIONS))
_RANGE_COLUMN = re.compile(r"r(0|[1-9][0-9]*)")
_IR_COLUMN = re.compile(r"ir(0|[1-9][0-9]*)")
_CAMERA_COLUMN = re.compile(r"cam(0|[1-9][0-9]*)_([rgb])")
_Header = tuple[list[int], int, list[int] | None, int | None, int | None, list[str]]


def _log_scales() -> dict[str, float]:
    """Map units per physical unit of each modality in an imported log (the suite's defaults)."""
    return {"sonar": 1.0, "ir": InfraredConfig().scale, "camera": CameraConfig().scale}


def _log_modalities(kinds: list[str]) -> list[dict[str, Any]]:
    """The ``modalities`` metadata of an imported log whose sensor columns are ``kinds``."""
    scales = _log_scales()
    units = {"sonar": "m", "ir": "m", "camera": "intensity"}
    out: list[dict[str, Any]] = []
    for name in ("sonar", "ir", "camera"):
        idx = [i for i, k in enumerate(kinds) if k == name]
        if idx:
            out.append({"name": name, "start": idx[0], "stop": idx[-1] + 1,
                        "unit": units[name], "scale": scales[name]})
    return out


def _parse_action(text: str) -> int | None:
    word = text.strip().lower()
    if word in ACTION_NAMES:
        return ACTION_NAMES.index(word)
    if word in _ACTION_IDS:
        return _ACTION_IDS.index(word)
    return None


def _parse_header(fields: list[str], path: Path, line: int) -> _Header:
    names = [f.strip() for f in fields]
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise InputError(f"line {line}: column {name!r} appears twice in the header", path)
        seen.add(name)
    range_cols: dict[int, int] = {}
    ir_cols: dict[int, int] = {}
    cam_cols: dict[tuple[int, str], int] = {}
    known = {"action", "episode", "duration_s", *_POSE_COLUMNS}
    for col, name in enumerate(names):
        check_digits(name, f"line {line}: column", path)  # before int() below
        cam = _CAMERA_COLUMN.fullmatch(name)
        if _RANGE_COLUMN.fullmatch(name):
            range_cols[int(name[1:])] = col
        elif _IR_COLUMN.fullmatch(name):
            ir_cols[int(name[2:])] = col
        elif cam is not None:
            cam_cols[(int(cam.group(1)), cam.group(2))] = col
        elif name not in known:
            raise InputError(
                f"line {line}: unknown column {name!r} in the header (expected r0, r1, ..., "
                "action and optionally ir0, ir1, ..., cam0_r, cam0_g, cam0_b, ..., x_m, y_m, "
                "heading_deg, episode, duration_s)",
                path,
            )
    if ir_cols and sorted(ir_cols) != list(range(len(ir_cols))):
        raise InputError(
            f"line {line}: infrared columns must be ir0..ir{len(ir_cols) - 1} without gaps", path
        )
    n_cam = len({k for k, _ in cam_cols})
    if cam_cols and set(cam_cols) != {(k, c) for k in range(n_cam) for c in "rgb"}:
        raise InputError(
            f"line {line}: camera columns must be cam0_r, cam0_g, cam0_b .. "
            f"cam{n_cam - 1}_b, all three channels of every column without gaps",
            path,
        )
    if not range_cols:
        raise InputError(f"line {line}: the header names no range columns r0, r1, ...", path)
    n_sensors = len(range_cols)
    if sorted(range_cols) != list(range(n_sensors)):
        raise InputError(
            f"line {line}: range columns must be r0..r{n_sensors - 1} without gaps", path
        )
    if "action" not in seen:
        raise InputError(f"line {line}: the header has no 'action' column", path)
    present = [c for c in _POSE_COLUMNS if c in seen]
    if present and len(present) != len(_POSE_COLUMNS):
        raise InputError(
            f"line {line}: pose columns must come together (x_m, y_m, heading_deg); "
            f"found only {', '.join(present)}",
            path,
        )
    pose_cols = [names.index(c) for c in _POSE_COLUMNS] if present else None
    sensor_cols = [range_cols[i] for i in range(n_sensors)]
    sensor_cols += [ir_cols[i] for i in range(len(ir_cols))]
    sensor_cols += [cam_cols[(k, c)] for k in range(n_cam) for c in "rgb"]
    kinds = ["sonar"] * n_sensors + ["ir"] * len(ir_cols) + ["camera"] * (3 * n_cam)
    return (
        sensor_cols,
        names.index("action"),
        pose_cols,
        names.index("episode") if "episode" in seen else None,
        names.index("duration_s") if "duration_s" in seen else None,
        kinds,
    )


def _number(text: str, what: str, path: Path, line: int) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"line {line}: {what} {text.strip()!r} is not a number", path) from None
    if not math.isfinite(value):
        raise InputError(f"line {line}: {what} is {text.strip()!r}, not a finite number", path)
    return value


class _LogLines:
    """The data lines of a CSV log, read as a stream: ``(line number, text)`` of every line that
    is not blank or a ``#`` comment.

    Lines are split as ``str.splitlines`` splits them; the file must be UTF-8 (a BOM is
    skipped) and at most :data:`MAX_CSV_BYTES` long, checked from its size and again while
    reading (a file that grows, or reports size 0, cannot exhaust memory).
    """

    def __init__(self, path: Path) -> None:
        self.path = path

    def __iter__(self) -> Iterator[tuple[int, str]]:
        path = self.path
        kind = file_kind(path)
        if kind == "missing":
            raise InputError("file not found", path)
        if kind != "file":
            raise InputError("not a regular file", path)
        too_big = f"file is larger than the limit of {MAX_CSV_BYTES} bytes"
        read = lineno = 0
        try:
            if path.stat().st_size > MAX_CSV_BYTES:
                raise InputError(too_big, path)
            with open(path, encoding="utf-8-sig", newline=None) as fh:
                for physical in fh:
                    read += len(physical)
                    if read > MAX_CSV_BYTES:
                        raise InputError(too_big, path)
                    for text in physical.splitlines():
                        lineno += 1
                        stripped = text.strip()
                        if stripped and not stripped.startswith("#"):
                            yield lineno, text
        except UnicodeDecodeError as e:
            raise InputError(f"not UTF-8 text ({e})", path) from None
        except OSError as e:
            raise InputError(f"cannot read the file ({e.strerror or e})", path) from None


def read_csv_log(
    path: Path, max_range_m: float | None
) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Parse a robot's CSV log into the arrays and metadata of an experience.

    Parameters
    ----------
    path
        The CSV file (UTF-8, at most :data:`MAX_CSV_BYTES`).
    max_range_m
        If given, sonar ranges above it are clipped to it.

    Returns
    -------
    arrays : dict
        The seven arrays of :data:`subsymbolic.experience.ARRAY_NAMES`.
    metadata : dict
        ``source`` ``"csv"``, ``log``, ``steps``, ``resets``, ``modalities`` and the other facts
        of ``docs/dataset-format.md`` (without ``format`` and ``format_version``).

    Raises
    ------
    InputError
        Any problem of the file, naming it and the line.
    """
    if max_range_m is not None and not (math.isfinite(max_range_m) and max_range_m > 0):
        raise InputError(f"max_range_m must be a positive number, got {max_range_m}", path)
    header: _Header | None = None
    n_columns = 0
    # the rows as they are read, in typed buffers (8 bytes a number, not a Python float and a
    # list slot): memory grows with the dataset, a small multiple of it, never with the file
    ranges = array("d")
    actions = array("b")  # -1: empty (the last row of an episode)
    poses = array("d")
    episode_ids = array("l")  # index into ``episode_names``
    episode_names: dict[str, int] = {}
    durations = array("d")
    lines = array("l")
    n_rows = 0
    n_values = 0
    clipped = 0
    header_names: list[str] = []
    scales = _log_scales()
    for lineno, raw_line in _LogLines(path):
        try:  # each line on its own, as it is written (a quote never spans lines)
            fields = next(csv.reader([raw_line], strict=True))
        except csv.Error as e:
            raise InputError(f"line {lineno}: malformed CSV ({e})", path) from None
        if header is None:
            header = _parse_header(fields, path, lineno)
            n_columns = len(fields)
            header_names = [fields[c].strip() for c in header[0]]
            n_values = len(header[0])
            continue
        if len(fields) != n_columns:
            raise InputError(
                f"line {lineno}: expected {n_columns} columns, found {len(fields)}", path
            )
        range_cols, action_col, pose_cols, episode_col, duration_col, kinds = header
        for sensor, col in enumerate(range_cols):
            kind = kinds[sensor]
            label = ("range " if kind == "sonar" else "reading ") + header_names[sensor]
            value = _number(fields[col], label, path, lineno)
            if value < 0:
                raise InputError(f"line {lineno}: {label} is negative ({value})", path)
            if kind == "sonar" and max_range_m is not None and value > max_range_m:
                value = max_range_m
                clipped += 1
            ranges.append(value * scales[kind])
        action_text = fields[action_col].strip()
        action = _parse_action(action_text) if action_text else None
        if action_text and action is None:
            raise InputError(
                f"line {lineno}: unknown action {action_text!r} (expected one of "
                f"{', '.join(ACTION_NAMES)} or an id 0..{N_ACTIONS - 1})",
                path,
            )
        actions.append(-1 if action is None else action)
        if pose_cols is None:
            poses.extend((math.nan, math.nan, math.nan))
        else:
            cells = [fields[c].strip() for c in pose_cols]
            pose = [
                _number(cell, name, path, lineno) if cell else math.nan
                for cell, name in zip(cells, _POSE_COLUMNS, strict=True)
            ]
            pose[2] = math.radians(pose[2])
            poses.extend(pose)
        label = fields[episode_col].strip() if episode_col is not None else ""
        episode_ids.append(episode_names.setdefault(label, len(episode_names)))
        if duration_col is not None and fields[duration_col].strip():
            duration = _number(fields[duration_col], "duration_s", path, lineno)
            if duration < 0:
                raise InputError(f"line {lineno}: duration_s is negative ({duration})", path)
            durations.append(duration)
        else:
            durations.append(math.nan)
        lines.append(lineno)
        n_rows += 1

    if header is None:
        raise InputError("no header row (expected r0, r1, ..., action)", path)

    triples = array("q")
    reset_flags = array("b")
    pending_reset = False
    for i in range(n_rows - 1):
        if episode_ids[i + 1] != episode_ids[i]:
            pending_reset = bool(triples)
            continue
        if actions[i] < 0:
            raise InputError(
                f"line {lines[i]}: the action is empty but the next row continues the episode",
                path,
            )
        triples.append(i)
        reset_flags.append(pending_reset)
        pending_reset = False
    if not triples:
        raise InputError(
            "no triples: at least two consecutive rows of the same episode are needed", path
        )

    idx = np.frombuffer(triples, dtype=np.int64).astype(np.intp)
    r = np.frombuffer(ranges, dtype=np.float64).reshape(n_rows, n_values)
    p = np.frombuffer(poses, dtype=np.float64).reshape(n_rows, 3)
    act = np.frombuffer(actions, dtype=np.int8)[idx].copy()
    metadata: dict[str, Any] = {
        "source": "csv",
        "log": path.name,
        "arena": None,
        "robot": None,
        "seed": None,
        "steps": len(triples),
        "resets": int(sum(reset_flags)),
        "episodes": len(episode_names),
        "rows": n_rows,
        "n_sensors": int(r.shape[1]),
        "modalities": _log_modalities(header[5]),
        "max_range_m": max_range_m,
        "clipped_readings": clipped,
        "poses_known": header[2] is not None,
        "version": __version__,
    }
    arrays: dict[str, np.ndarray] = {
        "before": r[idx],
        "action": act,
        "after": r[idx + 1],
        "pose_before": p[idx],
        "pose_after": p[idx + 1],
        "reset": np.frombuffer(reset_flags, dtype=np.int8).astype(bool),
        "duration_s": np.frombuffer(durations, dtype=np.float64)[idx],
    }
    return arrays, metadata
