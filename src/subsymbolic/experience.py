"""The exploration dataset format: the :class:`Experience` arrays, their validation, save and load.

An experience is a set of perception-action-perception triples (paper, section 4.2) with the true
poses, the reset flags and the action durations; it is saved as a deterministic ``.npz`` file with
JSON metadata (``docs/dataset-format.md``). It comes from the simulator
(:func:`subsymbolic.exploration.explore`), from a real robot's CSV log
(:meth:`Experience.from_csv`, parsed by :mod:`subsymbolic.robot_log`) or from a Gymnasium
environment (:func:`subsymbolic.gym.explore_env`).

The number of actions is the data's: ``metadata["n_actions"]`` (with ``metadata["action_names"]``)
where a dataset says it -- a Gymnasium environment's datasets do --, else the sonar robot's four
(:data:`~subsymbolic.actions.N_ACTIONS`; every dataset of the simulator, a CSV log or a ROS bag).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from subsymbolic.actions import N_ACTIONS, Action, default_action_names
from subsymbolic.errors import InputError
from subsymbolic.io import load_npz, save_npz_with_metadata, split_metadata
from subsymbolic.robot_log import read_csv_log

__all__ = ["ARRAY_NAMES", "FORMAT_NAME", "FORMAT_VERSION", "SOURCES", "Experience"]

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
SOURCES: tuple[str, ...] = ("simulation", "csv", "rosbag")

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


def _check_headers(
    headers: Mapping[str, tuple[tuple[int, ...], np.dtype]], path: str | os.PathLike[str]
) -> None:
    """The shapes of a dataset's arrays, from the ``.npz`` headers (before decompressing any):
    every array must agree with ``before``'s ``(N, S)`` as :func:`_validate` checks again."""
    if "before" not in headers:
        return  # _validate names the missing array
    before = headers["before"][0]
    if len(before) != 2:
        raise _fail(f"array 'before' must be 2-D (N, S), got shape {before}", path)
    n, s = before
    expected = {"after": (n, s), "pose_before": (n, 3), "pose_after": (n, 3),
                "duration_s": (n,), "action": (n,), "reset": (n,)}
    for name, shape in expected.items():
        if name in headers and headers[name][0] != shape:
            raise _fail(
                f"array {name!r} has shape {headers[name][0]}, expected {shape} to match "
                f"'before' {before}",
                path,
            )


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

    n_actions = _metadata_n_actions(metadata, path)
    bad = (action < 0) | (action >= n_actions)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise _fail(
            f"array 'action' has unknown action id {int(action[row])} (sample {row}); "
            f"ids are 0..{n_actions - 1}",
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


def _metadata_n_actions(metadata: Mapping[str, Any], path: str | os.PathLike[str] | None) -> int:
    """``metadata["n_actions"]`` (checked), else the sonar robot's four."""
    n = metadata.get("n_actions", N_ACTIONS)
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 127:
        raise _fail(f"metadata 'n_actions' must be an integer 1..127, got {n!r}", path)
    return n


def _validate_metadata(metadata: Any, path: str | os.PathLike[str] | None) -> dict[str, Any]:
    if not isinstance(metadata, Mapping):
        raise _fail("metadata must be a mapping (JSON object)", path)
    meta = dict(metadata)
    fmt = meta.get("format", FORMAT_NAME)
    if fmt != FORMAT_NAME:
        raise _fail(f"not an experience dataset (metadata format is {fmt!r})", path)
    version = meta.get("format_version", FORMAT_VERSION)
    if (
        isinstance(version, bool)
        or not isinstance(version, int)
        or version > FORMAT_VERSION
        or version < 1
    ):
        raise _fail(
            f"dataset format version {version!r} is not supported (this is version "
            f"{FORMAT_VERSION})",
            path,
        )
    source = meta.get("source")
    if source not in SOURCES:
        raise _fail(f"metadata 'source' must be one of {', '.join(SOURCES)}, got {source!r}", path)
    names = meta.get("action_names")
    if names is not None:
        n = _metadata_n_actions(meta, path)
        if (
            not isinstance(names, list)
            or len(names) != n
            or not all(isinstance(v, str) and v for v in names)
        ):
            raise _fail(f"metadata 'action_names' must be a list of {n} names (one per action)",
                        path)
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
        Action ids ``0 .. n_actions - 1``: the sonar robot's 0..3
        (:class:`subsymbolic.actions.Action`), or a Gymnasium environment's actions in the order
        of ``metadata["env_actions"]``.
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
        JSON-serialisable facts: ``source`` ("simulation", "csv" or "rosbag"), ``arena``,
        ``robot``, ``seed``, ``steps``, ``resets``, ``version``, for data with another number of
        actions than the sonar robot's four ``n_actions`` and ``action_names``, and more
        (``docs/dataset-format.md``).

    Examples
    --------
    >>> import numpy as np
    >>> exp = Experience(
    ...     before=np.ones((2, 16)), action=np.array([0, 2]), after=np.ones((2, 16)),
    ...     pose_before=np.zeros((2, 3)), pose_after=np.zeros((2, 3)),
    ...     reset=np.array([False, False]), duration_s=np.array([3.5, 2.3]),
    ...     metadata={"source": "simulation"})
    >>> len(exp), exp.n_sensors, exp.action.dtype, exp.n_actions
    (2, 16, dtype('int8'), 4)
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

    @property
    def n_actions(self) -> int:
        """Number of actions: ``metadata["n_actions"]``, else the sonar robot's four.

        Examples
        --------
        >>> import numpy as np
        >>> exp = Experience(np.ones((2, 3)), np.array([0, 5]), np.ones((2, 3)),
        ...                  np.zeros((2, 3)), np.zeros((2, 3)), np.zeros(2, bool), np.ones(2),
        ...                  metadata={"source": "simulation", "n_actions": 6})
        >>> exp.n_actions, exp.action_counts().tolist()
        (6, [1, 0, 0, 0, 0, 1])
        """
        return _metadata_n_actions(self.metadata, None)

    @property
    def action_names(self) -> tuple[str, ...]:
        """Names of the action ids: ``metadata["action_names"]`` (a Gymnasium environment's),
        else :func:`~subsymbolic.actions.default_action_names` (the sonar robot's four)."""
        names = self.metadata.get("action_names")
        if names is not None:
            return tuple(str(v) for v in names)
        return default_action_names(self.n_actions)

    def __len__(self) -> int:
        return self.n_samples

    def action_counts(self) -> np.ndarray:
        """Number of triples of each action, in action-id order (shape ``(n_actions,)``)."""
        return np.bincount(self.action.astype(np.int64), minlength=self.n_actions)

    @property
    def n_resets(self) -> int:
        """Number of steps preceded by a reset."""
        return int(self.reset.sum())

    def subset(self, action: int | Action) -> Experience:
        """The triples of one action only (for the per-action RBF networks).

        Parameters
        ----------
        action
            Action id ``0 .. n_actions - 1`` or :class:`~subsymbolic.actions.Action`.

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
        if not 0 <= a < self.n_actions:
            raise ValueError(f"unknown action id {a}; ids are 0..{self.n_actions - 1}")
        rows = self.action == a
        meta = dict(self.metadata)
        meta["subset_action"] = self.action_names[a]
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
        raw = load_npz(path, check_headers=lambda headers: _check_headers(headers, path))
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
        arrays, meta = read_csv_log(Path(path), max_range_m)
        return cls(
            **arrays, metadata={"format": FORMAT_NAME, "format_version": FORMAT_VERSION, **meta}
        )

