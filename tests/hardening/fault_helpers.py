"""Fault injection for the hardening tests: kill a writer at every step, or at a random moment.

Two ways to kill a process that is writing a model directory or a dataset file:

* :func:`kill_each_step` saves the same object again and again, each time in a forked child that
  a Python audit hook SIGKILLs just before its ``k``-th file-system step (a folder or a file
  created for writing, a rename, a folder synced between two renames, a removal), for every
  ``k``. Every intermediate state a kill can leave behind is produced once, deterministically; no
  timing is involved. As a script: ``python fault_helpers.py kill-each-step {model|dataset}
  SOURCE WORKDIR [--previous PATH]`` (JSON on stdout; run it single-threaded, e.g. with
  ``OPENBLAS_NUM_THREADS=1``, as it forks).
* :func:`kill_when` SIGKILLs a real ``subsymbolic`` command after a condition holds (e.g. its
  temporary directory appeared) plus a random delay: the kill lands at a random moment of a real
  run.

The remaining helpers read back what was left: :func:`tree_digest` (a digest of a file's or a
directory's bytes, or ``None`` when missing), :func:`run_count` (committed runs of a results store,
read without touching its write-ahead log) and :func:`wait_gone` (wait for processes to end).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import psutil

#: Audit events that change the file system (``open`` only when opened for writing).
STEP_EVENTS = frozenset(
    {
        "os.mkdir",
        "os.rename",
        "os.remove",
        "os.rmdir",
        "shutil.rmtree",
        "shutil.copyfile",
        "ctypes.call_function",
        "open",
    }
)

_WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_TRUNC


def subsymbolic_argv(*args: str, overrides: Sequence[str] = ()) -> list[str]:
    """The command line of ``python -m subsymbolic ARGS --set O1 --set O2 ...``.

    Examples
    --------
    >>> subsymbolic_argv("train", "d.npz", overrides=["som.rows=4"])[-4:]
    ['train', 'd.npz', '--set', 'som.rows=4']
    """
    argv = [sys.executable, "-m", "subsymbolic", *args]
    for item in overrides:
        argv += ["--set", item]
    return argv


def tree_digest(path: Path) -> str | None:
    """SHA-256 over the relative names and bytes of every file under ``path``.

    ``None`` when ``path`` does not exist. A file is digested as a one-file tree whose file has
    no name, so two files with the same bytes have the same digest, whatever their names.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> tree_digest(d / "missing") is None
    True
    >>> _ = (d / "a").write_bytes(b"x")
    >>> tree_digest(d / "a") == tree_digest(d / "a")
    True
    """
    if not path.exists():
        return None
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    h = hashlib.sha256()
    for f in files:
        name = "" if f == path else f.relative_to(path).as_posix()
        h.update(name.encode() + b"\0" + hashlib.sha256(f.read_bytes()).digest())
    return h.hexdigest()


def leftovers(folder: Path, name: str) -> list[str]:
    """Hidden temporary siblings of ``folder / name`` that a killed writer left (``.name.*``).

    Examples
    --------
    >>> import tempfile
    >>> leftovers(Path(tempfile.mkdtemp()), "model")
    []
    """
    return sorted(p.name for p in folder.glob(f".{name}.*"))


def temporary_appeared(folder: Path, name: str) -> Callable[[], bool]:
    """A condition for :func:`kill_when`: a temporary sibling of ``folder / name`` exists.

    Examples
    --------
    >>> import tempfile
    >>> temporary_appeared(Path(tempfile.mkdtemp()), "model")()
    False
    """
    return lambda: bool(leftovers(folder, name))


def time_reached(at: float) -> Callable[[], bool]:
    """A condition for :func:`kill_when`: :func:`time.monotonic` reached ``at``.

    Examples
    --------
    >>> time_reached(0.0)()
    True
    """
    return lambda: time.monotonic() >= at


def run_count(store: Path) -> int:
    """Committed runs in a results database (0 if it cannot be read yet).

    Examples
    --------
    >>> import tempfile
    >>> run_count(Path(tempfile.mkdtemp()) / "results.sqlite")
    0
    """
    if not store.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=1) as conn:
            return int(conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
    except sqlite3.Error:
        return 0


@dataclass(frozen=True)
class Kill:
    """What happened when a process was to be killed.

    Attributes
    ----------
    condition_met
        The condition held before the kill (else the process ended or the wait ran out first).
    delay_s
        The random delay drawn after the condition.
    returncode
        The process's return code: ``-9`` when the kill landed, ``0`` when it had finished first.
    """

    condition_met: bool
    delay_s: float
    returncode: int

    @property
    def killed(self) -> bool:
        """The SIGKILL ended the process."""
        return self.returncode == -signal.SIGKILL


def kill_when(
    proc: subprocess.Popen[bytes],
    condition: Callable[[], bool],
    rng: np.random.Generator,
    max_delay_s: float,
    *,
    poll_s: float = 0.001,
    give_up_s: float = 120.0,
) -> Kill:
    """SIGKILL ``proc`` a random ``U(0, max_delay_s)`` after ``condition()`` first holds.

    The process is killed even if the condition never held (after ``give_up_s``, a guard against
    hanging) unless it ended by itself first.

    Examples
    --------
    >>> p = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    >>> kill_when(p, lambda: True, np.random.default_rng(0), 0.01).killed
    True
    """
    deadline = time.monotonic() + give_up_s
    met = False
    while proc.poll() is None and time.monotonic() < deadline:
        if condition():
            met = True
            break
        time.sleep(poll_s)
    delay = float(rng.uniform(0.0, max_delay_s))
    if proc.poll() is None:
        time.sleep(delay)
        try:
            os.kill(proc.pid, signal.SIGKILL)
        except ProcessLookupError:  # it ended during the delay
            pass
    return Kill(met, delay, proc.wait())


def wait_until(condition: Callable[[], bool], what: str, timeout_s: float = 60.0) -> None:
    """Poll ``condition`` until it holds; AssertionError naming ``what`` after ``timeout_s``.

    The timeout is a guard against hanging, not a timing requirement.

    Examples
    --------
    >>> wait_until(lambda: True, "nothing")
    """
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up waiting for {what} after {timeout_s} s")
        time.sleep(0.01)


def descendants(pid: int) -> list[psutil.Process]:
    """Every live descendant process of ``pid`` (empty if ``pid`` is gone).

    Examples
    --------
    >>> child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    >>> child.pid in [p.pid for p in descendants(os.getpid())]
    True
    >>> child.kill(); child.wait() != 0
    True
    >>> child.pid in [p.pid for p in descendants(os.getpid())]  # reaped: no longer a child
    False
    >>> descendants(child.pid)  # a process that is gone has none
    []
    """
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def wait_gone(processes: Iterable[psutil.Process], timeout_s: float) -> list[psutil.Process]:
    """Wait until the processes ended (zombies count as ended); return those still alive.

    Examples
    --------
    >>> wait_gone([], 1.0)
    []
    """
    pending = list(processes)
    deadline = time.monotonic() + timeout_s
    while pending and time.monotonic() < deadline:
        pending = [p for p in pending if _alive(p)]
        if pending:
            time.sleep(0.05)
    return pending


def _alive(proc: psutil.Process) -> bool:
    try:
        return proc.is_running() and proc.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


# -- killing at every step ------------------------------------------------------------------------


def _is_step(event: str, args: tuple[Any, ...]) -> bool:
    if event not in STEP_EVENTS:
        return False
    if event != "open":
        return True
    path, mode, flags = args
    if isinstance(path, int):  # an already open descriptor wrapped in a file object
        return False
    if isinstance(mode, str):
        return any(c in mode for c in "wax+")
    if isinstance(flags, int) and flags & _WRITE_FLAGS:
        return True
    # A folder opened to be synced: the moment between two renames (``ctypes`` calls such as an
    # atomic exchange raise no audit event of their own, but one follows such a sync).
    return os.path.isdir(path)


def _describe(event: str, args: tuple[Any, ...]) -> str:
    shown = [os.path.basename(str(a)) for a in args[:2] if isinstance(a, str | os.PathLike)]
    return f"{event}({', '.join(shown)})"


class _Killer:
    """An audit hook that records the steps, or SIGKILLs its process at step ``kill_at``."""

    def __init__(self) -> None:
        self.mode = "off"
        self.count = 0
        self.kill_at = 0
        self.log: list[str] = []

    def __call__(self, event: str, args: tuple[Any, ...]) -> None:
        if self.mode == "off" or not _is_step(event, args):
            return
        self.count += 1
        if self.mode == "record":
            self.log.append(_describe(event, args))
        elif self.count == self.kill_at:
            os.kill(os.getpid(), signal.SIGKILL)

    def arm(self, mode: str, kill_at: int = 0) -> None:
        self.mode, self.count, self.kill_at, self.log = mode, 0, kill_at, []


_KILLER: _Killer | None = None


def _killer() -> _Killer:
    """This process's audit hook (installed on first use; audit hooks cannot be removed)."""
    global _KILLER
    if _KILLER is None:
        _KILLER = _Killer()
        sys.addaudithook(_KILLER)
    return _KILLER


def _place(previous: Path | None, target: Path) -> None:
    if previous is None:
        return
    if previous.is_dir():
        shutil.copytree(previous, target)
    else:
        shutil.copy2(previous, target)


def kill_each_step(
    save: Callable[[Path], object], previous: Path | None, workdir: Path, name: str
) -> list[dict[str, Any]]:
    """Save into ``workdir/stepNN/name`` killed before step ``NN``, for every step of a save.

    ``previous`` (a file or directory), when given, is copied to each target first. A recorded
    save (``workdir/record``) counts the steps; then a forked child per step is SIGKILLed by an
    audit hook just before that step. Returns one dict per step: ``step``, ``event``, ``dir`` and
    ``status`` (the child's exit status as :func:`os.waitstatus_to_exitcode` gives it: ``-9`` when
    the kill landed).

    Must run in a single-threaded process (it forks).
    """
    if threading.active_count() != 1 or len(os.listdir("/proc/self/task")) != 1:
        raise RuntimeError("kill_each_step forks and needs a single-threaded process")
    killer = _killer()
    record = workdir / "record"
    record.mkdir(parents=True)
    _place(previous, record / name)
    killer.arm("record")
    save(record / name)
    steps = list(killer.log)
    killer.arm("off")
    out = []
    for k, event in enumerate(steps, start=1):
        folder = workdir / f"step{k:02d}"
        folder.mkdir()
        _place(previous, folder / name)
        pid = os.fork()
        if pid == 0:  # the child: save, and die at step k
            killer.arm("kill", k)
            try:
                save(folder / name)
            except BaseException:
                os._exit(3)
            os._exit(0)
        _, status = os.waitpid(pid, 0)
        out.append(
            {
                "step": k,
                "event": event,
                "dir": str(folder),
                "status": os.waitstatus_to_exitcode(status),
            }
        )
    return out


def _main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    each = sub.add_parser("kill-each-step", help="save killed at every step (JSON on stdout)")
    each.add_argument("kind", choices=("model", "dataset"))
    each.add_argument("source", type=Path, help="model directory or dataset file to save again")
    each.add_argument("workdir", type=Path)
    each.add_argument("--previous", type=Path, help="also: each target holds this before")
    args = parser.parse_args(argv)

    save: Callable[[Path], object]
    if args.kind == "model":
        from subsymbolic.model import Model

        model = Model.load(args.source)
        model.summary()  # load the Numba kernels from their cache before forking
        save, name = model.save, "model"
    else:
        from subsymbolic.exploration import Experience

        save, name = Experience.load(args.source).save, "data.npz"
    cases = {"fresh": kill_each_step(save, None, args.workdir / "fresh", name)}
    if args.previous is not None:
        cases["previous"] = kill_each_step(save, args.previous, args.workdir / "previous", name)
    json.dump(cases, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(_main())
