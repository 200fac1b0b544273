"""The exploration phase: random actions, perception-action-perception triples, datasets.

The robot executes actions drawn uniformly from its four primitive actions and records, for each,
the perception before it, the action and the perception after it (paper, section 4.2). When it
wanders off (outside the arena's exploration region, or farther than
:attr:`~subsymbolic.config.ExplorationConfig.far_from_wall_m` from every wall) it is moved to a
random pose 0.5–1.5 m from the closest wall before its next action, as the paper's experimenters
did 16 times in 2823 actions.

The result is an :class:`Experience`, saved as a deterministic ``.npz`` file with JSON metadata
(see ``docs/dataset-format.md``). A real robot's log enters the same way from CSV
(:meth:`Experience.from_csv`).
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from subsymbolic.actions import ACTION_NAMES, N_ACTIONS, Action
from subsymbolic.config import ExplorationConfig, RobotConfig
from subsymbolic.errors import InputError
from subsymbolic.seeding import exploration_rng

__all__ = [
    "ARRAY_NAMES",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "Experience",
    "ExplorableWorld",
    "explore",
    "explore_arena",
]

#: Value of ``metadata["format"]`` in every dataset file.
FORMAT_NAME = "subsymbolic.experience"
#: Version of the dataset layout described in ``docs/dataset-format.md``.
FORMAT_VERSION = 1
#: The arrays every dataset holds, in the order they are written.
ARRAY_NAMES: tuple[str, ...] = (
    "before",
    "action",
    "after",
    "pose_before",
    "pose_after",
    "reset",
    "duration_s",
)
#: Where a dataset can come from.
SOURCES: tuple[str, ...] = ("simulation", "csv")
#: Largest CSV log we agree to read (bytes): 64 MiB, about half a million rows of 16 ranges,
#: which the csv parser reads in about a minute.
MAX_CSV_BYTES = 64 << 20

_FLOAT_ARRAYS = ("before", "after", "pose_before", "pose_after", "duration_s")


# --------------------------------------------------------------------------------------------
# Validation shared by the constructor, load() and from_csv()
# --------------------------------------------------------------------------------------------


def _fail(message: str, path: str | os.PathLike[str] | None) -> InputError:
    return InputError(message, path)


def _as_float(
    name: str, value: Any, path: str | os.PathLike[str] | None
) -> np.ndarray:
    arr = np.asarray(value)
    if arr.dtype.kind not in "biuf":
        raise _fail(f"array {name!r} has dtype {arr.dtype}, expected real numbers", path)
    return np.array(arr, dtype=np.float64, copy=True)


def _validate(
    arrays: Mapping[str, Any],
    metadata: Mapping[str, Any],
    path: str | os.PathLike[str] | None,
    *,
    require_samples: bool,
) -> dict[str, np.ndarray]:
    """Check and convert the arrays of an experience; every problem names the array."""
    missing = [name for name in ARRAY_NAMES if name not in arrays]
    if missing:
        names = ", ".join(repr(m) for m in missing)
        raise _fail(f"missing array{'s' if len(missing) > 1 else ''} {names}", path)

    out: dict[str, np.ndarray] = {}
    for name in _FLOAT_ARRAYS:
        out[name] = _as_float(name, arrays[name], path)

    action = np.asarray(arrays["action"])
    if action.dtype.kind not in "iu":
        raise _fail(f"array 'action' has dtype {action.dtype}, expected integer action ids", path)
    reset = np.asarray(arrays["reset"])
    if reset.dtype.kind == "b":
        reset = np.array(reset, dtype=bool, copy=True)
    elif reset.dtype.kind in "iu" and np.isin(reset, (0, 1)).all():
        reset = reset.astype(bool)
    else:
        raise _fail(f"array 'reset' has dtype {reset.dtype}, expected booleans", path)

    before = out["before"]
    if before.ndim != 2:
        raise _fail(f"array 'before' must be 2-D (N, S), got shape {before.shape}", path)
    n, s = before.shape
    if require_samples and n < 1:
        raise _fail("array 'before' holds no samples", path)
    if s < 1:
        raise _fail("array 'before' has no sensors (shape (N, 0))", path)
    expected: dict[str, tuple[int, ...]] = {
        "after": (n, s),
        "pose_before": (n, 3),
        "pose_after": (n, 3),
        "duration_s": (n,),
    }
    for name, shape in expected.items():
        if out[name].shape != shape:
            raise _fail(
                f"array {name!r} has shape {out[name].shape}, expected {shape} "
                f"to match 'before' {before.shape}",
                path,
            )
    for name, arr in (("action", action), ("reset", reset)):
        if arr.shape != (n,):
            raise _fail(
                f"array {name!r} has shape {arr.shape}, expected ({n},) to match 'before'", path
            )

    for name in ("before", "after"):
        arr = out[name]
        if not np.isfinite(arr).all():
            row = int(np.argwhere(~np.isfinite(arr))[0, 0])
            raise _fail(f"array {name!r} has a NaN or infinite range (sample {row})", path)
        if (arr < 0).any():
            row = int(np.argwhere(arr < 0)[0, 0])
            raise _fail(f"array {name!r} has a negative range (sample {row})", path)

    bad = (action < 0) | (action >= N_ACTIONS)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise _fail(
            f"array 'action' has unknown action id {int(action[row])} (sample {row}); "
            f"ids are 0..{N_ACTIONS - 1}",
            path,
        )

    # Only an imported log may lack poses and durations (NaN); infinities are never allowed.
    unknown_allowed = metadata.get("source") == "csv"
    for name in ("pose_before", "pose_after", "duration_s"):
        arr = out[name]
        if np.isinf(arr).any() or (not unknown_allowed and np.isnan(arr).any()):
            raise _fail(f"array {name!r} has a NaN or infinite value", path)
    dur = out["duration_s"]
    if (dur[~np.isnan(dur)] < 0).any():
        raise _fail("array 'duration_s' has a negative duration", path)

    out["action"] = action.astype(np.int8)
    out["reset"] = reset
    return out


def _validate_metadata(metadata: Any, path: str | os.PathLike[str] | None) -> dict[str, Any]:
    if not isinstance(metadata, Mapping):
        raise _fail("metadata must be a mapping (JSON object)", path)
    meta = dict(metadata)
    fmt = meta.get("format", FORMAT_NAME)
    if fmt != FORMAT_NAME:
        raise _fail(f"not an experience dataset (metadata format is {fmt!r})", path)
    version = meta.get("format_version", FORMAT_VERSION)
    if not isinstance(version, int) or version > FORMAT_VERSION or version < 1:
        raise _fail(
            f"dataset format version {version!r} is not supported (this is version "
            f"{FORMAT_VERSION})",
            path,
        )
    source = meta.get("source")
    if source not in SOURCES:
        raise _fail(f"metadata 'source' must be one of {', '.join(SOURCES)}, got {source!r}", path)
    return meta


# --------------------------------------------------------------------------------------------
# Experience
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Experience:
    """Perception-action-perception triples gathered while exploring.

    Row ``i`` says: in perception ``before[i]`` (at pose ``pose_before[i]``) the robot executed
    ``action[i]``, which took ``duration_s[i]`` seconds and led to perception ``after[i]`` (at pose
    ``pose_after[i]``). ``reset[i]`` is true when the robot was moved (reset) just before step
    ``i``, so ``before[i]`` is then *not* ``after[i - 1]``.

    The arrays are converted to their dtypes on construction, copied and made read-only; a
    problem raises :class:`~subsymbolic.errors.InputError` naming the array.

    Attributes
    ----------
    before : ndarray of shape (N, S), float64
        Ranges in metres sensed before each action.
    action : ndarray of shape (N,), int8
        Action ids 0..3 (:class:`subsymbolic.actions.Action`).
    after : ndarray of shape (N, S), float64
        Ranges in metres sensed after each action.
    pose_before, pose_after : ndarray of shape (N, 3), float64
        True poses ``(x_m, y_m, heading_rad)``. NaN only in datasets imported from a real
        robot's CSV log (``metadata["source"] == "csv"``) where the poses are unknown.
    reset : ndarray of shape (N,), bool
        A reset happened just before this step.
    duration_s : ndarray of shape (N,), float64
        Simulated (or logged) time each action took. NaN only for CSV logs without durations.
    metadata : dict
        JSON-serialisable facts: ``source`` ("simulation" or "csv"), ``arena``, ``robot``,
        ``seed``, ``steps``, ``resets``, ``version`` and more (``docs/dataset-format.md``).

    Examples
    --------
    >>> import numpy as np
    >>> exp = Experience(
    ...     before=np.ones((2, 16)), action=np.array([0, 2]), after=np.ones((2, 16)),
    ...     pose_before=np.zeros((2, 3)), pose_after=np.zeros((2, 3)),
    ...     reset=np.array([False, False]), duration_s=np.array([3.5, 2.3]),
    ...     metadata={"source": "simulation"})
    >>> len(exp), exp.n_sensors, exp.action.dtype
    (2, 16, dtype('int8'))
    """

    before: np.ndarray
    action: np.ndarray
    after: np.ndarray
    pose_before: np.ndarray
    pose_after: np.ndarray
    reset: np.ndarray
    duration_s: np.ndarray
    metadata: dict[str, Any] = field(default_factory=lambda: {"source": "simulation"})

    def __post_init__(self) -> None:
        meta = _validate_metadata(self.metadata, None)
        arrays = _validate(
            {name: getattr(self, name) for name in ARRAY_NAMES}, meta, None, require_samples=False
        )
        for name, arr in arrays.items():
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "metadata", meta)

    # -- sizes ----------------------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Number of triples ``N``."""
        return int(self.before.shape[0])

    @property
    def n_sensors(self) -> int:
        """Number of range sensors ``S`` in each perception."""
        return int(self.before.shape[1])

    def __len__(self) -> int:
        return self.n_samples

    def action_counts(self) -> np.ndarray:
        """Number of triples of each action, in action-id order (shape ``(4,)``)."""
        return np.bincount(self.action.astype(np.int64), minlength=N_ACTIONS)

    @property
    def n_resets(self) -> int:
        """Number of steps preceded by a reset."""
        return int(self.reset.sum())

    def subset(self, action: int | Action) -> Experience:
        """The triples of one action only (for the per-action RBF networks).

        Parameters
        ----------
        action
            Action id 0..3 or :class:`~subsymbolic.actions.Action`.

        Returns
        -------
        Experience
            A new experience (possibly empty) whose metadata also records ``subset_action``.

        Examples
        --------
        >>> import numpy as np
        >>> exp = Experience(np.ones((3, 2)), np.array([0, 1, 0]), np.ones((3, 2)),
        ...                  np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3, bool), np.ones(3))
        >>> len(exp.subset(Action.FORWARD))
        2
        """
        a = int(action)
        if not 0 <= a < N_ACTIONS:
            raise ValueError(f"unknown action id {a}; ids are 0..{N_ACTIONS - 1}")
        rows = self.action == a
        meta = dict(self.metadata)
        meta["subset_action"] = ACTION_NAMES[a]
        return Experience(
            **{name: getattr(self, name)[rows] for name in ARRAY_NAMES}, metadata=meta
        )

    def arrays(self) -> dict[str, np.ndarray]:
        """The seven arrays by name, in :data:`ARRAY_NAMES` order."""
        return {name: getattr(self, name) for name in ARRAY_NAMES}

    # -- files ----------------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the dataset as ``.npz`` with JSON metadata, atomically and deterministically.

        The same experience always gives a byte-identical file (fixed zip timestamps, sorted
        JSON keys). Existing files are replaced only once the new one is completely written.

        Parameters
        ----------
        path
            Destination file (written exactly as given; no suffix is added).

        Returns
        -------
        Path
            The written file.

        Examples
        --------
        >>> import numpy as np, tempfile, pathlib
        >>> exp = Experience(np.ones((1, 2)), np.array([3]), np.ones((1, 2)), np.zeros((1, 3)),
        ...                  np.zeros((1, 3)), np.zeros(1, bool), np.ones(1))
        >>> out = exp.save(pathlib.Path(tempfile.mkdtemp()) / "data.npz")
        >>> Experience.load(out).action.tolist()
        [3]
        """
        from subsymbolic.io import save_npz_with_metadata

        if self.n_samples < 1:
            raise ValueError("refusing to save an empty experience (no triples)")
        meta = dict(self.metadata)
        meta.setdefault("format", FORMAT_NAME)
        meta.setdefault("format_version", FORMAT_VERSION)
        return save_npz_with_metadata(path, self.arrays(), meta)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Experience:
        """Read and validate a dataset written by :meth:`save`.

        Pickles are refused without being unpickled; missing arrays, inconsistent shapes,
        non-numeric dtypes, NaN/infinite or negative ranges and unknown action ids each raise
        :class:`~subsymbolic.errors.InputError` naming the file and the array.

        Examples
        --------
        >>> Experience.load("no/such/file.npz")
        Traceback (most recent call last):
        ...
        subsymbolic.errors.InputError: no/such/file.npz: file not found
        """
        from subsymbolic.io import load_npz, split_metadata

        raw = load_npz(path)
        meta = _validate_metadata(split_metadata(raw, path), path)
        arrays = _validate(raw, meta, path, require_samples=True)
        return cls(**arrays, metadata=meta)

    @classmethod
    def from_csv(
        cls, path: str | os.PathLike[str], *, max_range_m: float | None = None
    ) -> Experience:
        """Import a real robot's log (format in ``docs/dataset-format.md``).

        Each data row holds the ranges ``r0, r1, ...`` (metres) sensed *before* the row's action
        and the action (``forward``/``backward``/``left``/``right`` or id ``0..3``). A robot with
        the wider sensor suite adds infrared columns ``ir0, ir1, ...`` (metres) and camera columns
        ``cam0_r, cam0_g, cam0_b, cam1_r, ...`` (0..1); they follow the sonar ranges in the
        perception, scaled as the simulated suite's defaults scale them (``robot.sensors``), and
        ``metadata["modalities"]`` records the layout. Consecutive
        rows form triples: before = row ``i``, after = row ``i + 1``. Optional columns:
        ``x_m, y_m, heading_deg`` (all three; the true pose, empty = unknown), ``episode`` (a
        change of value marks a reset: no triple spans it) and ``duration_s`` (time the row's
        action took). The action of the last row of an episode has no outcome and may be empty.
        Lines starting with ``#`` and blank lines are ignored.

        Parameters
        ----------
        path
            The CSV file (UTF-8).
        max_range_m
            If given, ranges above it are clipped to it (a sonar reporting "no echo" as a huge
            value); the number of clipped readings goes into the metadata.

        Returns
        -------
        Experience
            With ``metadata["source"] == "csv"``; unknown poses and durations are NaN.

        Examples
        --------
        >>> import tempfile, pathlib
        >>> log = pathlib.Path(tempfile.mkdtemp()) / "log.csv"
        >>> _ = log.write_text("r0,r1,action\\n1.0,2.0,forward\\n0.5,2.0,left\\n0.5,1.8,\\n")
        >>> exp = Experience.from_csv(log)
        >>> exp.action.tolist(), exp.after[1].tolist()
        ([0, 2], [0.5, 1.8])
        """
        return _read_csv_log(Path(path), max_range_m)


# --------------------------------------------------------------------------------------------
# CSV logs
# --------------------------------------------------------------------------------------------

_POSE_COLUMNS = ("x_m", "y_m", "heading_deg")
_ACTION_IDS = tuple(str(i) for i in range(N_ACTIONS))
_RANGE_COLUMN = re.compile(r"r(0|[1-9][0-9]*)")
_IR_COLUMN = re.compile(r"ir(0|[1-9][0-9]*)")
_CAMERA_COLUMN = re.compile(r"cam(0|[1-9][0-9]*)_([rgb])")
_Header = tuple[list[int], int, list[int] | None, int | None, int | None, list[str]]


def _log_scales() -> dict[str, float]:
    """Map units per physical unit of each modality in an imported log (the suite's defaults)."""
    from subsymbolic.config import CameraConfig, InfraredConfig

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


def _read_csv_log(path: Path, max_range_m: float | None) -> Experience:
    from subsymbolic import __version__
    from subsymbolic.io import read_limited

    if max_range_m is not None and not (math.isfinite(max_range_m) and max_range_m > 0):
        raise InputError(f"max_range_m must be a positive number, got {max_range_m}", path)
    try:
        text = read_limited(path, MAX_CSV_BYTES).decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise InputError(f"not UTF-8 text ({e})", path) from None

    header: _Header | None = None
    n_columns = 0
    ranges: list[list[float]] = []
    actions: list[int | None] = []
    poses: list[list[float]] = []
    episodes: list[str] = []
    durations: list[float] = []
    lines: list[int] = []
    clipped = 0
    header_names: list[str] = []
    scales = _log_scales()
    for lineno, raw_line in enumerate(text.splitlines(), start=1):
        stripped = raw_line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        try:
            fields = next(csv.reader([raw_line], strict=True))
        except csv.Error as e:
            raise InputError(f"line {lineno}: malformed CSV ({e})", path) from None
        if header is None:
            header = _parse_header(fields, path, lineno)
            n_columns = len(fields)
            header_names = [fields[c].strip() for c in header[0]]
            continue
        if len(fields) != n_columns:
            raise InputError(
                f"line {lineno}: expected {n_columns} columns, found {len(fields)}", path
            )
        range_cols, action_col, pose_cols, episode_col, duration_col, kinds = header
        row: list[float] = []
        for sensor, col in enumerate(range_cols):
            kind = kinds[sensor]
            label = ("range " if kind == "sonar" else "reading ") + header_names[sensor]
            value = _number(fields[col], label, path, lineno)
            if value < 0:
                raise InputError(f"line {lineno}: {label} is negative ({value})", path)
            if kind == "sonar" and max_range_m is not None and value > max_range_m:
                value = max_range_m
                clipped += 1
            row.append(value * scales[kind])
        ranges.append(row)
        action_text = fields[action_col].strip()
        action = _parse_action(action_text) if action_text else None
        if action_text and action is None:
            raise InputError(
                f"line {lineno}: unknown action {action_text!r} (expected one of "
                f"{', '.join(ACTION_NAMES)} or an id 0..{N_ACTIONS - 1})",
                path,
            )
        actions.append(action)
        if pose_cols is None:
            poses.append([math.nan] * 3)
        else:
            cells = [fields[c].strip() for c in pose_cols]
            pose = [
                _number(cell, name, path, lineno) if cell else math.nan
                for cell, name in zip(cells, _POSE_COLUMNS, strict=True)
            ]
            pose[2] = math.radians(pose[2])
            poses.append(pose)
        episodes.append(fields[episode_col].strip() if episode_col is not None else "")
        if duration_col is not None and fields[duration_col].strip():
            duration = _number(fields[duration_col], "duration_s", path, lineno)
            if duration < 0:
                raise InputError(f"line {lineno}: duration_s is negative ({duration})", path)
            durations.append(duration)
        else:
            durations.append(math.nan)
        lines.append(lineno)

    if header is None:
        raise InputError("no header row (expected r0, r1, ..., action)", path)

    triples: list[int] = []
    reset_flags: list[bool] = []
    pending_reset = False
    for i in range(len(ranges) - 1):
        if episodes[i + 1] != episodes[i]:
            pending_reset = bool(triples)
            continue
        if actions[i] is None:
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

    idx = np.asarray(triples, dtype=np.intp)
    r = np.asarray(ranges, dtype=np.float64)
    p = np.asarray(poses, dtype=np.float64)
    act = np.asarray([actions[i] for i in triples], dtype=np.int8)
    metadata: dict[str, Any] = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "source": "csv",
        "log": path.name,
        "arena": None,
        "robot": None,
        "seed": None,
        "steps": len(triples),
        "resets": int(sum(reset_flags)),
        "episodes": len(dict.fromkeys(episodes)),
        "rows": len(ranges),
        "n_sensors": int(r.shape[1]),
        "modalities": _log_modalities(header[5]),
        "max_range_m": max_range_m,
        "clipped_readings": clipped,
        "poses_known": header[2] is not None,
        "version": __version__,
    }
    return Experience(
        before=r[idx],
        action=act,
        after=r[idx + 1],
        pose_before=p[idx],
        pose_after=p[idx + 1],
        reset=np.asarray(reset_flags, dtype=bool),
        duration_s=np.asarray(durations, dtype=np.float64)[idx],
        metadata=metadata,
    )


# --------------------------------------------------------------------------------------------
# Exploring a world
# --------------------------------------------------------------------------------------------


class _StepOutcome(Protocol):
    @property
    def pose(self) -> np.ndarray: ...

    @property
    def duration_s(self) -> float: ...

    @property
    def reflex(self) -> Any: ...


class _Named(Protocol):
    @property
    def name(self) -> str: ...


class _Dumpable(Protocol):
    def model_dump(self, *, mode: str = ...) -> dict[str, Any]: ...


class ExplorableWorld(Protocol):
    """What :func:`explore` needs of a world (:class:`subsymbolic.world.World` has it all)."""

    @property
    def pose(self) -> np.ndarray: ...

    @property
    def arena(self) -> _Named: ...

    @property
    def robot(self) -> _Dumpable: ...

    def set_pose(self, pose: Sequence[float]) -> None: ...

    def sense(self, rng: np.random.Generator) -> np.ndarray: ...

    def step(self, action: int, rng: np.random.Generator) -> _StepOutcome: ...

    def distance_to_nearest_wall(self, x: float, y: float) -> float: ...

    def in_exploration_region(self, x: float, y: float) -> bool: ...

    def random_pose_near_wall(
        self, rng: np.random.Generator, min_m: float, max_m: float
    ) -> np.ndarray: ...


def _pose_tuple(pose: np.ndarray | Sequence[float]) -> tuple[float, float, float]:
    arr = np.asarray(pose, dtype=np.float64).reshape(-1)
    if arr.shape != (3,):
        raise ValueError(f"a pose is three numbers (x_m, y_m, heading_rad), got {pose!r}")
    return float(arr[0]), float(arr[1]), float(arr[2])


def _sense(world: ExplorableWorld, rng: np.random.Generator, n_sensors: int | None) -> np.ndarray:
    reading = np.asarray(world.sense(rng), dtype=np.float64)
    if reading.ndim != 1 or (n_sensors is not None and reading.shape[0] != n_sensors):
        raise RuntimeError(f"world.sense returned shape {reading.shape}, expected ({n_sensors},)")
    return reading


def explore(
    world: ExplorableWorld,
    steps: int,
    rng: np.random.Generator,
    *,
    config: ExplorationConfig | None = None,
    start_pose: np.ndarray | tuple[float, float, float] | None = None,
    progress: Callable[[int], object] | None = None,
) -> Experience:
    """Let the robot execute ``steps`` random actions and record the triples.

    Actions are drawn uniformly from the four. Before each action, if the robot is outside the
    exploration region or farther than ``config.far_from_wall_m`` from every wall, it is moved to
    ``world.random_pose_near_wall(rng, config.reset_min_m, config.reset_max_m)`` (a *reset*,
    flagged in ``Experience.reset`` and counted in ``metadata["resets"]``) and senses anew.
    Otherwise the perception after action ``i`` is the perception before action ``i + 1``: the
    robot senses once per step, as a real robot does.

    Parameters
    ----------
    world
        The simulated world (:class:`subsymbolic.world.World`); its pose is changed.
    steps
        Number of actions (triples), at least 1.
    rng
        The only source of randomness (actions, resets, sensor and motion noise).
    config
        Reset rule; the defaults are the paper's. ``config.steps`` is not used (``steps`` is).
    start_pose
        ``(x_m, y_m, heading_rad)`` to start from; by default a random pose near a wall is drawn
        (not counted as a reset).
    progress
        Called with ``1`` after every step (e.g. ``lambda n: bar.advance(task, n)``).

    Returns
    -------
    Experience
        ``steps`` triples with ``metadata["source"] == "simulation"`` and ``seed`` None (see
        :func:`explore_arena` for a seeded run).

    Examples
    --------
    >>> import numpy as np
    >>> from subsymbolic.world import World, load_arena
    >>> world = World(load_arena("lab"))
    >>> exp = explore(world, 20, np.random.default_rng(0))
    >>> exp.n_samples, exp.n_sensors
    (20, 16)
    """
    from subsymbolic import __version__

    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    steps = int(steps)
    cfg = config if config is not None else ExplorationConfig.model_validate({})

    if start_pose is None:
        start_pose = world.random_pose_near_wall(rng, cfg.reset_min_m, cfg.reset_max_m)
    world.set_pose(_pose_tuple(start_pose))

    before: list[np.ndarray] = []
    after: list[np.ndarray] = []
    action = np.empty(steps, dtype=np.int8)
    pose_before = np.empty((steps, 3), dtype=np.float64)
    pose_after = np.empty((steps, 3), dtype=np.float64)
    reset = np.zeros(steps, dtype=bool)
    duration_s = np.empty(steps, dtype=np.float64)
    reflexes = 0
    n_sensors: int | None = None

    perception: np.ndarray | None = None
    for i in range(steps):
        pose = np.asarray(world.pose, dtype=np.float64)
        x, y = float(pose[0]), float(pose[1])
        if (
            not world.in_exploration_region(x, y)
            or world.distance_to_nearest_wall(x, y) > cfg.far_from_wall_m
        ):
            world.set_pose(
                _pose_tuple(world.random_pose_near_wall(rng, cfg.reset_min_m, cfg.reset_max_m))
            )
            pose = np.asarray(world.pose, dtype=np.float64)
            reset[i] = True
            perception = None
        if perception is None:
            perception = _sense(world, rng, n_sensors)
            n_sensors = perception.shape[0]
        a = int(rng.integers(N_ACTIONS))
        outcome = world.step(a, rng)
        sensed = _sense(world, rng, n_sensors)
        before.append(perception)
        action[i] = a
        after.append(sensed)
        pose_before[i] = pose
        pose_after[i] = np.asarray(outcome.pose, dtype=np.float64)
        duration_s[i] = float(outcome.duration_s)
        reflexes += bool(outcome.reflex)
        perception = sensed
        if progress is not None:
            progress(1)

    metadata: dict[str, Any] = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "source": "simulation",
        "arena": world.arena.name,
        "robot": world.robot.model_dump(mode="json"),
        "exploration": cfg.model_dump(mode="json", exclude={"steps"}),
        "seed": None,
        "steps": steps,
        "resets": int(reset.sum()),
        "reflexes": int(reflexes),
        "n_sensors": n_sensors,
        "version": __version__,
    }
    suite = getattr(world, "sensors", None)
    if suite is not None and hasattr(suite, "modalities"):
        metadata["modalities"] = [m.as_dict() for m in suite.modalities]
    return Experience(
        before=np.stack(before),
        action=action,
        after=np.stack(after),
        pose_before=pose_before,
        pose_after=pose_after,
        reset=reset,
        duration_s=duration_s,
        metadata=metadata,
    )


def explore_arena(
    arena: str,
    steps: int,
    seed: int,
    robot: RobotConfig | None = None,
    config: ExplorationConfig | None = None,
    *,
    progress: Callable[[int], object] | None = None,
) -> Experience:
    """Build the world of ``arena`` and explore it with a Generator seeded by ``seed``.

    The Generator is ``np.random.default_rng(np.random.SeedSequence(seed))``, so the same seed
    gives identical arrays (and a byte-identical saved file).

    Parameters
    ----------
    arena
        Arena name (``"lab"``) or path to an arena TOML file.
    steps
        Number of actions, at least 1.
    seed
        Non-negative integer seed; recorded in ``metadata["seed"]``.
    robot, config
        Robot and exploration settings (defaults: the paper's).
    progress
        As in :func:`explore`.

    Examples
    --------
    >>> exp = explore_arena("lab", 50, seed=1)
    >>> exp.metadata["arena"], exp.metadata["seed"], len(exp)
    ('lab', 1, 50)
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    from subsymbolic.world import World, load_arena

    world = World(load_arena(arena), robot)
    rng = exploration_rng(seed)
    exp = explore(world, steps, rng, config=config, progress=progress)
    meta = dict(exp.metadata)
    meta["seed"] = int(seed)
    return dataclasses.replace(exp, metadata=meta)
