"""Watching a results store from outside: how far a writing child process has got."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import time
from pathlib import Path


def committed_runs(store: Path) -> int:
    """Runs committed to a results store by a writing child (0 while it cannot be read yet).

    A short read-only connection per call: WAL readers never block the writer, and the
    connection is closed before the next poll.
    """
    if not store.exists():
        return 0
    try:
        conn = sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=1)
    except sqlite3.Error:
        return 0
    try:
        return int(conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
    except sqlite3.Error:  # not created yet, or mid-creation
        return 0
    finally:
        conn.close()


def kill_after_runs(
    child: subprocess.Popen[bytes], store: Path, runs: int, deadline_s: float = 300.0
) -> None:
    """SIGKILL ``child`` once its store holds at least ``runs`` committed runs.

    Counted in runs, not in the write-ahead log's frames: a new store writes several frames
    (tables, fingerprint, model binding) before its first run, so a frame count could fire
    before any run was committed. The deadline guards against a hang; it is no timing assertion.
    """
    deadline = time.monotonic() + deadline_s
    while child.poll() is None and time.monotonic() < deadline:
        if committed_runs(store) >= runs:
            break
        time.sleep(0.002)
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
