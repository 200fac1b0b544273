"""The one owner of process concurrency: how the package starts other processes and ends them.

Two kinds of processes are started: the experiment's worker processes
(:mod:`subsymbolic.experiment.executors`, which schedules runs on them) and the report's figure
renderers (:mod:`subsymbolic.report.render_pool`, which schedules figures on them). Both are
started here, under one rule; how many of them run at once is :mod:`subsymbolic.cores`'s to say
(:func:`~subsymbolic.cores.worker_budget`: the free cores).

The fork rule
-------------
**A process is forked (``os.fork``) only to run code that is loaded already and needs nothing
another thread might hold; anything else starts from a clean process.** Forking copies the whole
memory but only the forking thread: a lock that another thread (Rich's progress refresher,
Numba's threading layer, a BLAS pool, Dask's event loop) held at that moment stays held in the
child for ever. So a forked child (:class:`ForkedChildren`) imports nothing, starts no thread,
prints and logs nothing, runs no threaded numerical code, reports through its own pipe and
leaves with :func:`os._exit` (no ``atexit`` handlers, no flushing of buffers copied from the
parent); its garbage collector is off (a collection would walk, and so copy, every page
inherited from the parent). The report's renderers fit that: they draw with Matplotlib's Agg
and PDF backends, imported before the first fork, and write files. The experiment's workers do
not (they import modules, run Numba kernels, start a watchdog thread), so they are never forked
from the caller: they are forked from a fork server, a fresh single-threaded process that
imports their modules once before it forks any (:func:`start_forkserver`), or spawned where
the platform has no fork server (:func:`worker_context`).

Ctrl-C reaches the whole process group. A worker ignores it (:func:`become_worker`; the parent
stops the runs and ends its workers), and a worker ends by itself, silently, once the process
that started it is gone. A forked renderer leaves when it has drawn, whatever the signal.

The fork server lives as long as the process that started it, holding the modules it preloaded
(150-200 MB); :func:`stop_forkserver` ends it when no worker is wanted for a while (before the
report's renderers are forked), and the next pool starts a new one.
"""

from __future__ import annotations

import contextlib
import gc
import multiprocessing
import os
import select
import shutil
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

__all__ = [
    "FORKSERVER_ENV",
    "FORKSERVER_MODULE",
    "Ended",
    "ForkedChildren",
    "become_worker",
    "can_fork",
    "quiet_resource_tracker",
    "start_forkserver",
    "stop_forkserver",
    "terminate_workers",
    "worker_context",
    "worker_start_method",
]

#: Set (to the file to create once ready, or "") in the environment of a fork server being
#: started by :func:`start_forkserver`; its start-up module reads it (and only there acts).
FORKSERVER_ENV = "SUBSYMBOLIC_FORKSERVER"
#: The module a fork server imports last, its start-up work
#: (:mod:`subsymbolic.experiment._forkserver`).
FORKSERVER_MODULE = "subsymbolic.experiment._forkserver"
#: Seconds to wait at most for the fork server's imports (then the pool waits for them itself).
_FORKSERVER_WAIT_S = 120.0

T = TypeVar("T")


# -- forked children ------------------------------------------------------------------------------


def can_fork() -> bool:
    """Whether this platform has ``os.fork`` (not Windows)."""
    return hasattr(os, "fork")


@dataclass(frozen=True)
class Ended(Generic[T]):
    """A child of :class:`ForkedChildren` that has ended.

    Attributes
    ----------
    tag
        What the caller gave :meth:`ForkedChildren.start` for it.
    ok
        Whether it exited with status 0.
    message
        What it wrote to its pipe (decoded, stripped).
    status
        Its wait status (:func:`os.waitpid`).
    """

    tag: T
    ok: bool
    message: str
    status: int


class ForkedChildren(Generic[T]):
    """Children forked from this process under the fork rule, each with a pipe back to it.

    A child runs ``job(report_fd)`` and exits with the status it returns (1 if it raised); what
    it writes to ``report_fd`` comes back in :class:`Ended`. The children are collected by their
    pipes (a pipe ends when its child exits), so :meth:`collect` never reaps a child process
    that someone else started.

    Examples
    --------
    >>> children = ForkedChildren()
    >>> children.start(lambda fd: os.write(fd, b"hello") and 0, "greeter")
    >>> [(e.tag, e.ok, e.message) for e in children.collect(block=True)]
    [('greeter', True, 'hello')]
    """

    def __init__(self) -> None:
        self._running: dict[int, tuple[int, T]] = {}  # the read end of its pipe: pid, tag
        self._parent_only: set[int] = set()  # descriptors no child may keep

    def __len__(self) -> int:
        """How many children have not been collected yet."""
        return len(self._running)

    def start(self, job: Callable[[int], int], tag: T, *, child_only: Sequence[int] = (),
              parent_only: Sequence[int] = ()) -> None:
        """Fork a child that runs ``job`` with its pipe's write end, then exits.

        ``child_only`` are descriptors the child keeps and this process closes once it has
        forked; ``parent_only`` those this process keeps (until :meth:`close`) and no child
        does. Flush what this process has buffered for stdout and stderr before the first call.
        """
        read_fd, write_fd = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: never back into the caller's code
            code = 1
            try:
                gc.disable()
                for fd in (read_fd, *self._running, *self._parent_only, *parent_only):
                    os.close(fd)
                code = job(write_fd)
            finally:
                os._exit(code)
        os.close(write_fd)
        for fd in child_only:
            os.close(fd)
        self._running[read_fd] = (pid, tag)
        self._parent_only.update(parent_only)

    def close(self, fd: int) -> None:
        """Close a descriptor given as ``parent_only`` (no error if it is closed already)."""
        self._parent_only.discard(fd)
        with contextlib.suppress(OSError):
            os.close(fd)

    def collect(self, block: bool) -> list[Ended[T]]:
        """The children that have ended, reaped (with ``block``, wait for one at least)."""
        if not self._running:
            return []
        ready, _, _ = select.select(list(self._running), [], [], None if block else 0)
        ended = []
        for fd in ready:
            with os.fdopen(fd, "rb") as pipe:
                message = pipe.read().decode("utf-8", "replace").strip()
            pid, tag = self._running.pop(fd)
            _, status = os.waitpid(pid, 0)
            ok = os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0
            ended.append(Ended(tag, ok, message, status))
        return ended


# -- worker processes -----------------------------------------------------------------------------


def worker_start_method() -> str:
    """``"forkserver"`` where available, else ``"spawn"``: never ``"fork"`` (the fork rule).

    Examples
    --------
    >>> worker_start_method() in ("forkserver", "spawn")
    True
    """
    methods = multiprocessing.get_all_start_methods()
    return "forkserver" if "forkserver" in methods else "spawn"


def worker_context() -> Any:
    """The multiprocessing context worker processes are started with
    (:func:`worker_start_method`)."""
    return multiprocessing.get_context(worker_start_method())


def start_forkserver(context: Any, modules: Iterable[str]) -> None:
    """Start the fork server (if not yet running) with ``modules`` imported, Ctrl-C-proof.

    Each worker is forked from the fork server. Without a preload, every worker imports the
    run's modules (NumPy, Numba, the package: most of a worker's start-up) as it starts, and the
    next worker's start waits for those imports (the parent writes a worker's start-up data into
    a pipe that the worker reads only as it unpickles it). So the server imports ``modules``
    and then :data:`FORKSERVER_MODULE`, once, and the workers are forked with them. A module
    that cannot be imported there is skipped by the server and imported by the worker as before.

    The server is started with SIGINT blocked, as multiprocessing starts its resource tracker:
    Ctrl-C reaches the whole process group, and the server, busy with those imports, would
    print a ``KeyboardInterrupt`` traceback (it unblocks SIGINT for its workers once done:
    :mod:`~subsymbolic.experiment._forkserver`). A server started here is waited for until its
    imports are done (it says so by creating the file named by :data:`FORKSERVER_ENV`), before
    any worker is asked for: a Ctrl-C while a worker is being started would leave one that the
    server forks later, when its parent has gone, and it would print a traceback. The preload
    and the mask apply when the server starts, i.e. with the first pool of the process. Nothing
    happens for another start method.
    """
    if context.get_start_method() != "forkserver":
        return
    from multiprocessing import forkserver, resource_tracker

    names = ["__main__"]  # the default preload, kept
    for module in (*modules, FORKSERVER_MODULE):
        if module not in names and module != "builtins":
            names.append(module)
    context.set_forkserver_preload(names)
    # the resource tracker first: starting it unblocks SIGINT again (it blocks and unblocks it
    # around its own start), so it must already run when the server is started
    resource_tracker.ensure_running()
    server = getattr(forkserver, "_forkserver", None)
    starting = server is not None and getattr(server, "_forkserver_pid", 0) is None
    folder = None
    if starting:
        with contextlib.suppress(OSError):  # no temporary folder: start without waiting
            folder = tempfile.mkdtemp(prefix="subsymbolic-forkserver-")
    ready = None if folder is None else os.path.join(folder, "ready")
    blocked = hasattr(signal, "pthread_sigmask")
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if blocked else None
    try:
        if starting:
            os.environ[FORKSERVER_ENV] = ready or ""
        try:
            forkserver.ensure_running()
        finally:
            os.environ.pop(FORKSERVER_ENV, None)
            if old is not None:
                signal.pthread_sigmask(signal.SIG_SETMASK, old)
        if ready is not None:
            _wait_for_file(ready, getattr(server, "_forkserver_pid", None))
    finally:
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)


def stop_forkserver() -> None:
    """End the fork server of the worker processes, if one runs, and give back its memory.

    The server holds the modules it preloaded (NumPy, Numba, the package: 150-200 MB resident)
    until the process that started it exits; once the experiment's workers are done it serves
    nothing. Workers it forked already are not affected; the next pool
    (:func:`start_forkserver`) starts a new server. Nothing happens where none runs.
    """
    from multiprocessing import forkserver

    server = getattr(forkserver, "_forkserver", None)
    stop = getattr(server, "_stop", None)
    if getattr(server, "_forkserver_pid", None) is None or not callable(stop):
        return
    with contextlib.suppress(OSError):  # ended already (and reaped by someone else)
        stop()


def _wait_for_file(path: str, pid: int | None, timeout_s: float = _FORKSERVER_WAIT_S) -> None:
    """Wait until ``path`` exists, process ``pid`` has ended, or ``timeout_s`` have passed."""
    import psutil

    deadline = time.monotonic() + timeout_s
    process = None
    with contextlib.suppress(psutil.Error, TypeError, ValueError):
        process = psutil.Process(pid) if pid is not None else None
    while not os.path.exists(path) and time.monotonic() < deadline:
        try:
            if process is not None and process.status() == psutil.STATUS_ZOMBIE:
                return
        except psutil.Error:
            return
        time.sleep(0.005)


def become_worker(parent_pid: int | None) -> None:
    """Make this process a worker: Ctrl-C ignored, ended (silently) with its parent.

    Ctrl-C reaches the whole process group: the parent stops the runs and ends the workers, so a
    worker ignores it (else each would print its own ``KeyboardInterrupt`` traceback). With
    ``parent_pid``, a watchdog thread ends the worker once that process is gone (a parent killed
    with SIGKILL cannot shut its pool down, and its workers would wait for work for ever), and
    the worker's stderr stays silent from then on.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if parent_pid is not None:
        sys.stderr = _QuietWhenOrphaned(sys.stderr, parent_pid)
        threading.Thread(
            target=_exit_without_parent, args=(parent_pid,), name="parent-watchdog", daemon=True
        ).start()


def _parent_alive(parent_pid: int) -> bool:
    import psutil

    try:
        parent = psutil.Process(parent_pid)
        return parent.is_running() and parent.status() != psutil.STATUS_ZOMBIE
    except psutil.Error:
        return False


class _QuietWhenOrphaned:
    """A worker's stderr that stays silent once the parent is gone.

    A parent killed with SIGKILL leaves its workers reading a broken task pipe; before the
    watchdog ends them they would print a traceback (``UnpicklingError``, ``EOFError``) about
    it. What a worker writes to stderr while its parent lives is passed on unchanged.
    """

    def __init__(self, stream: Any, parent_pid: int) -> None:
        self._stream = stream
        self._parent_pid = parent_pid

    def write(self, text: str) -> int:
        if _parent_alive(self._parent_pid):
            return int(self._stream.write(text))
        return len(text)

    def flush(self) -> None:
        with contextlib.suppress(Exception):
            self._stream.flush()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _exit_without_parent(parent_pid: int, interval_s: float = 0.5) -> None:
    """End this process as soon as process ``parent_pid`` no longer runs (PID reuse detected)."""
    import psutil

    try:
        parent = psutil.Process(parent_pid)
        while parent.is_running() and parent.status() != psutil.STATUS_ZOMBIE:
            time.sleep(interval_s)
    except psutil.NoSuchProcess:
        pass
    os._exit(1)


def terminate_workers(pool: Any) -> None:
    """SIGTERM every worker process of a ``ProcessPoolExecutor`` (they hold nothing to keep)."""
    processes = getattr(pool, "_processes", None) or {}
    for proc in list(processes.values()):
        with contextlib.suppress(Exception):
            proc.terminate()


def quiet_resource_tracker() -> None:
    """Keep multiprocessing's resource tracker from warning about "leaked" semaphores.

    When the parent is killed (SIGKILL) the tracker, a separate process, removes the pool's
    semaphores itself and warns that it did so; the warning is noise, not a fault. The tracker
    takes its warning filters from this process's ``-W`` options when it starts, so the filter
    is added there before the first pool starts it.
    """
    rule = "ignore:resource_tracker:UserWarning"
    if rule not in sys.warnoptions:
        sys.warnoptions.append(rule)
