"""The run-directory lock: one experiment at a time works in a run directory.

:func:`acquire_lock` creates ``experiment.lock`` (:data:`~subsymbolic.experiment.layout.LOCK_FILE`)
exclusively with the owner's PID, host and start time; a lock left behind by a process that is
gone (killed, crashed) is recovered automatically, one held by a live process is refused.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import json
import math
import os
import socket
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import Any, Final

from subsymbolic.errors import InputError
from subsymbolic.experiment.layout import GUARD_FILE, LOCK_FILE

__all__ = ["GUARD_FILE", "LOCK_FILE", "RunDirLock", "acquire_lock", "lock_holder", "utc_now"]

#: The guard file that serialises taking the lock (removed by the releasing experiment).


def utc_now() -> str:
    """The time now, UTC, to the second, in ISO 8601 (the lock's and the store's stamps)."""
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")



def _process_start_time(pid: int) -> float | None:
    """Start time of a live process on this host, or None if there is no such live process."""
    import psutil

    try:
        proc = psutil.Process(pid)
        if proc.status() == psutil.STATUS_ZOMBIE:
            return None
        return float(proc.create_time())
    except (psutil.NoSuchProcess, psutil.ZombieProcess):
        return None
    except psutil.AccessDenied:  # pragma: no cover - alive, but another user's
        return math.inf


class RunDirLock:
    """An exclusive lock on a run directory, held through the file ``experiment.lock``.

    Made by :func:`acquire_lock`; released by :meth:`release` or at the end of a ``with`` block.
    """

    def __init__(self, path: Path, pid: int, host: str) -> None:
        self.path = path
        self.pid = pid
        self.host = host
        self.held = True

    def release(self) -> None:
        """Remove the lock file if it is still ours (idempotent)."""
        if not self.held:
            return
        self.held = False
        info = _read_lock(self.path)
        if info is not None and info.get("pid") == self.pid and info.get("host") == self.host:
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()
            # leave no guard file behind (taken, so no one is between its checks)
            with contextlib.suppress(InputError, OSError), _guard(self.path.parent, remove=True):
                pass

    def __enter__(self) -> RunDirLock:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.release()

    def __repr__(self) -> str:
        return f"RunDirLock({str(self.path)!r}, pid={self.pid}, host={self.host!r})"


#: Largest lock file read (bytes): a lock is a short JSON object.
_MAX_LOCK_BYTES: Final = 4096


def _read_lock(path: Path) -> dict[str, Any] | None:
    """The lock file's content; None if it is missing; ``{}`` if it is unreadable.

    The lock is opened without following a symbolic link and without blocking (a FIFO), and
    only a regular file of at most 4 KiB is read: a link to an endless device or a FIFO in its
    place is "unreadable", never read or waited on.
    """
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        return None
    except OSError:
        return {}
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return {}
        data = os.read(fd, _MAX_LOCK_BYTES + 1)
    except OSError:
        return {}
    finally:
        os.close(fd)
    if len(data) > _MAX_LOCK_BYTES:
        return {}
    try:
        info = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        return {}
    return info if isinstance(info, dict) else {}


def lock_holder(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """Who holds the lock file ``path``: its content, ``{}`` if unreadable, None if free.

    A lock left by a process that no longer runs on this host counts as free.

    Examples
    --------
    >>> import tempfile
    >>> d = tempfile.mkdtemp()
    >>> with acquire_lock(d):
    ...     lock_holder(Path(d) / LOCK_FILE)["pid"] == os.getpid()
    True
    >>> lock_holder(Path(d) / LOCK_FILE) is None
    True
    """
    info = _read_lock(Path(path))
    if info is None or (info and _is_stale(info, socket.gethostname())):
        return None
    return info


@contextlib.contextmanager
def _guard(run_dir: Path, remove: bool = False) -> Iterator[None]:
    """Serialise lock acquisition between processes (so two never both recover a stale lock).

    With ``remove`` the guard file is deleted while still held (the releasing experiment tidies
    up). A process that was waiting on a deleted guard notices that the path no longer names the
    file it holds and takes the guard again, so two processes never hold it at once.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows: O_EXCL alone
        yield
        return
    guard = run_dir / GUARD_FILE
    for _ in range(100):
        with _guard_once(fcntl, guard) as current:
            if not current:
                continue  # deleted (and perhaps made anew) while we waited: take it again
            try:
                yield
            finally:
                if remove:
                    with contextlib.suppress(OSError):
                        guard.unlink()
            return
    raise InputError("the lock guard keeps being replaced; is another program deleting it?", guard)


@contextlib.contextmanager
def _guard_once(fcntl: Any, guard: Path) -> Iterator[bool]:
    """Open and flock ``guard``; yields whether the path still names the file locked."""
    flags = os.O_CREAT | os.O_RDWR | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(guard, flags, 0o644)
    except OSError as e:
        from subsymbolic.errors import os_error_message, write_error

        if e.errno in (errno.EISDIR, errno.ELOOP, errno.ENXIO, errno.EEXIST):
            raise InputError(
                f"the lock guard is in the way ({os_error_message(e)}); remove it if no "
                "experiment is running in this run directory",
                guard,
            ) from None
        raise write_error(e, guard, "cannot create the lock guard") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise InputError(
                "the lock guard is not a regular file; remove it if no experiment is running in "
                "this run directory",
                guard,
            )
        fcntl.flock(fd, fcntl.LOCK_EX)
        try:
            now = os.stat(guard, follow_symlinks=False)
        except FileNotFoundError:
            now = None
        held = os.fstat(fd)
        yield now is not None and (now.st_ino, now.st_dev) == (held.st_ino, held.st_dev)
    finally:
        os.close(fd)  # closing releases the flock


def _is_stale(info: dict[str, Any], host: str) -> bool:
    pid = info.get("pid")
    if info.get("host") != host or not isinstance(pid, int):
        return False
    started = _process_start_time(pid)
    if started is None:
        return True
    recorded = info.get("process_start")
    # The PID is alive but belongs to a process started after the lock's owner: PID reuse.
    return (
        isinstance(recorded, int | float)
        and math.isfinite(started)
        and (abs(started - recorded) > 1.0)
    )


def acquire_lock(run_dir: str | os.PathLike[str]) -> RunDirLock:
    """Lock ``run_dir`` for one experiment.

    Creates ``run_dir/experiment.lock`` exclusively (``O_CREAT | O_EXCL``) holding the PID, host and
    start time of this process. A lock left by a process that no longer runs on this host is
    recovered; a lock held by a live process (or by a process on another host, whose liveness
    cannot be checked) is refused.

    Raises
    ------
    InputError
        If another experiment holds the directory; the message names its PID and host.

    Examples
    --------
    >>> import tempfile
    >>> lock = acquire_lock(tempfile.mkdtemp())
    >>> lock.held
    True
    >>> lock.release()
    """
    directory = Path(run_dir)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / LOCK_FILE
    host = socket.gethostname()
    pid = os.getpid()
    me = {
        "pid": pid,
        "host": host,
        "process_start": _process_start_time(pid),
        "created_utc": utc_now(),
    }
    with _guard(directory):
        for _ in range(3):
            try:
                fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                fd = -1
            except OSError as e:  # a read-only file system, no space for the entry, ...
                from subsymbolic.errors import write_error

                raise write_error(e, path, "cannot create the lock file") from None
            if fd < 0:
                info = _read_lock(path)
                if info is None:  # removed meanwhile
                    continue
                if not info:
                    raise InputError(
                        "unreadable lock file (not a short regular file of JSON); remove it if "
                        "no experiment is running in this run directory",
                        path,
                    ) from None
                if _is_stale(info, host):
                    with contextlib.suppress(FileNotFoundError):
                        path.unlink()
                    continue
                where = info.get("host", "?")
                other = "" if where == host else " (another host: cannot check whether it runs)"
                raise InputError(
                    f"run directory is in use by another experiment: PID {info.get('pid', '?')} "
                    f"on {where}{other}, since {info.get('created_utc', '?')}; wait for it to end "
                    "or remove the lock file if that process is gone",
                    path,
                ) from None
            try:
                with os.fdopen(fd, "w", encoding="utf-8") as fh:
                    fh.write(json.dumps(me))
                    fh.flush()
                    os.fsync(fh.fileno())
            except BaseException as e:  # e.g. no space left: leave no empty lock behind
                with contextlib.suppress(OSError):
                    path.unlink()
                if isinstance(e, OSError):
                    from subsymbolic.errors import write_error

                    raise write_error(e, path, "cannot write the lock file") from None
                raise
            return RunDirLock(path, pid, host)
    raise InputError("could not create the lock file (it keeps reappearing)", path)
