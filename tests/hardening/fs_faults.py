"""File-system faults for the hardening tests: a read-only or a full file system under one folder.

The tests run as root (here and in CI), and root writes through ``chmod`` read-only folders, so a
read-only directory is not a fault root ever sees. Two ways to make the faults real:

* :func:`inject` patches the ``os`` functions every writer goes through (``os.open``,
  ``os.mkdir``, ``os.replace``, ``os.rename``, ``os.unlink``, ``os.rmdir``, ``os.fsync`` and
  ``open`` for writing) so that, for paths under ``root`` only, they fail as the kernel would:
  ``EROFS`` on a read-only file system (an existing folder still gives ``EEXIST`` to ``mkdir``),
  ``ENOSPC`` when data reaches a full one (at ``fsync``, as with delayed allocation, and at
  ``write``). Everything outside ``root`` works as usual.
* :func:`tmpfs` mounts a small real ``tmpfs`` (read-write, then remounted read-only or left to
  fill up) where the machine allows it (root with ``CAP_SYS_ADMIN``); otherwise it yields None.
"""

from __future__ import annotations

import builtins
import contextlib
import errno
import io
import os
import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any, Literal

import pytest

Fault = Literal["readonly", "full"]

_WRITE = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_TRUNC


def _under(path: Any, root: Path) -> bool:
    if isinstance(path, int):
        try:
            path = os.readlink(f"/proc/self/fd/{path}")
        except OSError:
            return False
    try:
        p = Path(os.fsdecode(path)).absolute()
    except TypeError:
        return False
    return p == root or root in p.parents


def _error(code: int, path: Any) -> OSError:
    name = path if not isinstance(path, int) else None
    return OSError(code, os.strerror(code), None if name is None else os.fsdecode(name))


@contextlib.contextmanager
def inject(fault: Fault, root: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Make the file system under ``root`` read-only (``"readonly"``) or full (``"full"``)."""
    root = Path(root).absolute()
    real_open, real_mkdir, real_fsync = os.open, os.mkdir, os.fsync
    real_write = os.write
    real_builtin_open = builtins.open
    changing = {name: getattr(os, name) for name in ("replace", "rename", "unlink", "rmdir")}
    code = errno.EROFS if fault == "readonly" else errno.ENOSPC

    def fake_open(path: Any, flags: int, *args: Any, **kwargs: Any) -> int:
        if fault == "readonly" and flags & _WRITE and _under(path, root):
            raise _error(code, path)
        return real_open(path, flags, *args, **kwargs)

    def fake_mkdir(path: Any, *args: Any, **kwargs: Any) -> None:
        if _under(path, root):
            if os.path.lexists(path):
                raise FileExistsError(errno.EEXIST, os.strerror(errno.EEXIST), os.fsdecode(path))
            if fault == "readonly":
                raise _error(code, path)
        real_mkdir(path, *args, **kwargs)

    def fake_fsync(fd: int) -> None:
        if fault == "full" and _under(fd, root) and os.path.isfile(f"/proc/self/fd/{fd}"):
            raise _error(code, None)
        real_fsync(fd)

    def fake_write(fd: int, data: Any) -> int:
        if fault == "full" and _under(fd, root) and os.path.isfile(f"/proc/self/fd/{fd}"):
            raise _error(code, None)
        return real_write(fd, data)

    def fake_builtin_open(file: Any, mode: str = "r", *args: Any, **kwargs: Any) -> Any:
        if (
            fault == "readonly"
            and not isinstance(file, int)
            and any(c in mode for c in "wax+")
            and _under(file, root)
        ):
            raise _error(code, file)
        return real_builtin_open(file, mode, *args, **kwargs)

    def changer(name: str) -> Any:
        real = changing[name]

        def fake(*args: Any, **kwargs: Any) -> Any:
            if fault == "readonly" and any(_under(a, root) for a in args[:2]):
                raise _error(code, args[0])
            return real(*args, **kwargs)

        return fake

    monkeypatch.setattr(os, "open", fake_open)
    monkeypatch.setattr(os, "mkdir", fake_mkdir)
    monkeypatch.setattr(os, "fsync", fake_fsync)
    monkeypatch.setattr(os, "write", fake_write)
    monkeypatch.setattr(builtins, "open", fake_builtin_open)
    monkeypatch.setattr(io, "open", fake_builtin_open)
    for name in changing:
        monkeypatch.setattr(os, name, changer(name))
    try:
        yield
    finally:
        monkeypatch.undo()


def can_mount() -> bool:
    """Whether this process may mount a tmpfs (tried once, on a scratch folder)."""
    global _CAN_MOUNT
    if _CAN_MOUNT is None:
        probe = Path(f"/tmp/.subsymbolic-mount-probe-{os.getpid()}")
        probe.mkdir(exist_ok=True)
        try:
            ok = _run("mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(probe))
            if ok:
                _run("umount", str(probe))
            _CAN_MOUNT = ok
        finally:
            with contextlib.suppress(OSError):
                probe.rmdir()
    return _CAN_MOUNT


_CAN_MOUNT: bool | None = None


def _run(*argv: str) -> bool:
    try:
        return subprocess.run(argv, capture_output=True, timeout=20).returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False


@contextlib.contextmanager
def tmpfs(folder: Path, size: str = "256k") -> Iterator[Path | None]:
    """Mount a real tmpfs of ``size`` on ``folder`` (made if missing); None where not allowed."""
    folder.mkdir(parents=True, exist_ok=True)
    if not can_mount() or not _run("mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs",
                                   str(folder)):
        yield None
        return
    try:
        yield folder
    finally:
        _run("umount", "-l", str(folder))


def remount_readonly(folder: Path) -> bool:
    """Remount the tmpfs at ``folder`` read-only."""
    return _run("mount", "-o", "remount,ro", str(folder))


def fill(folder: Path) -> None:
    """Fill the file system of ``folder`` up to the last byte (a file ``filler``)."""
    with real_open_write(folder / "filler") as fh:
        block = b"\0" * 4096
        with contextlib.suppress(OSError):
            while True:
                fh.write(block)
                fh.flush()
        with contextlib.suppress(OSError):
            while True:
                fh.write(b"\0")
                fh.flush()


def real_open_write(path: Path) -> Any:
    """``open(path, "wb", buffering=0)``."""
    return open(path, "wb", buffering=0)
