"""Watching a results store from outside: how far a writing child process has got."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path


def wal_frames(store: Path) -> int:
    """Frames in the store's write-ahead log, read from its size: progress of a writing child
    without opening a connection in this process (which could hold the log's index open)."""
    wal = store.with_name(store.name + "-wal")
    try:
        with wal.open("rb") as fh:
            header = fh.read(32)
            size = wal.stat().st_size
    except OSError:
        return 0
    if len(header) < 32:
        return 0
    page_size = int.from_bytes(header[8:12], "big")
    return max(0, (size - 32) // (page_size + 24)) if page_size else 0


def kill_after_frames(
    child: subprocess.Popen[bytes], store: Path, frames: int, deadline_s: float = 300.0
) -> None:
    """SIGKILL ``child`` once its store's log has grown by ``frames`` past its first frames
    (the deadline guards against a hang; it is no timing assertion)."""
    deadline = time.monotonic() + deadline_s
    first = 0
    while child.poll() is None and time.monotonic() < deadline:
        now = wal_frames(store)
        if first == 0:
            first = now
        elif now - first >= frames:
            break
        time.sleep(0.002)
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
