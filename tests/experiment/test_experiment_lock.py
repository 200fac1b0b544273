"""The run-directory lock: contention in and across processes, stale locks, refusals."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from subsymbolic.errors import InputError
from subsymbolic.experiment.layout import GUARD_FILE
from subsymbolic.experiment.layout import LOCK_FILE as LOCK_FILENAME
from subsymbolic.experiment.lock import acquire_lock, lock_holder
from subsymbolic.experiment.store import ResultsStore


def dead_pid() -> int:
    proc = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    return int(proc.stdout)


def test_lock_contention_in_process(tmp_path: Path) -> None:
    with ResultsStore.lock(tmp_path) as lock:
        assert (tmp_path / LOCK_FILENAME).exists()
        with pytest.raises(InputError, match=f"PID {os.getpid()}"):
            acquire_lock(tmp_path)
        assert lock.held
    assert not (tmp_path / LOCK_FILENAME).exists()
    acquire_lock(tmp_path).release()


def test_lock_contention_across_processes(tmp_path: Path) -> None:
    code = (
        "import sys\n"
        "from subsymbolic.errors import InputError\n"
        "from subsymbolic.experiment.lock import acquire_lock\n"
        "try:\n"
        "    acquire_lock(sys.argv[1])\n"
        "except InputError as e:\n"
        "    print(e); sys.exit(2)\n"
    )
    with acquire_lock(tmp_path):
        proc = subprocess.run(
            [sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True
        )
    assert proc.returncode == 2, proc.stderr
    assert f"PID {os.getpid()}" in proc.stdout
    assert "in use" in proc.stdout


def write_lock(run_dir: Path, **info: Any) -> Path:
    path = run_dir / LOCK_FILENAME
    path.write_text(json.dumps(info))
    return path


def test_stale_lock_of_dead_process_recovered(tmp_path: Path) -> None:
    pid = dead_pid()
    path = write_lock(tmp_path, pid=pid, host=socket.gethostname(), created_utc="then")
    with acquire_lock(tmp_path) as lock:
        info = json.loads(path.read_text())
        assert info["pid"] == os.getpid() == lock.pid
    assert not path.exists()


def test_stale_lock_with_reused_pid_recovered(tmp_path: Path) -> None:
    import psutil

    started = psutil.Process().create_time()
    write_lock(tmp_path, pid=os.getpid(), host=socket.gethostname(), process_start=started - 500)
    with acquire_lock(tmp_path) as lock:
        assert lock.held


def test_lock_from_other_host_refused(tmp_path: Path) -> None:
    write_lock(tmp_path, pid=dead_pid(), host="some-other-host.invalid")
    with pytest.raises(InputError, match="another host"):
        acquire_lock(tmp_path)


def test_unreadable_lock_refused(tmp_path: Path) -> None:
    (tmp_path / LOCK_FILENAME).write_bytes(b"\xff\xfe garbage")
    with pytest.raises(InputError, match="unreadable lock file") as info:
        acquire_lock(tmp_path)
    assert info.value.path == str(tmp_path / LOCK_FILENAME)


def test_release_leaves_a_lock_that_is_not_ours(tmp_path: Path) -> None:
    lock = acquire_lock(tmp_path)
    other = write_lock(tmp_path, pid=1, host="elsewhere.invalid")
    lock.release()
    assert other.exists()


def test_lock_holder_and_guard_left_behind(tmp_path: Path) -> None:
    with acquire_lock(tmp_path):
        holder = lock_holder(tmp_path / LOCK_FILENAME)
        assert holder is not None and holder["pid"] == os.getpid()
    assert lock_holder(tmp_path / LOCK_FILENAME) is None
    assert not (tmp_path / GUARD_FILE).exists()  # the releasing experiment tidies up
