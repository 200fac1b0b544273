"""The one record of distributed's own bug at a Ctrl-C is dropped, and nothing else."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
from pathlib import Path

import pytest

from subsymbolic.experiment.dask_quirks import (
    TORNADO_LOGGER,
    UnassignedSyncFuture,
    quiet_unassigned_future,
)

# the shape of distributed.utils.sync: `future` declared, read by `cancel` before it is assigned
_SYNC = """
def sync():
    future: object
    def cancel():
        if future is not None:
            pass
    return cancel
"""


def _record_of(source: str, filename: str, name: str = "sync") -> logging.LogRecord:
    namespace: dict[str, object] = {}
    exec(compile(source, filename, "exec"), namespace)
    try:
        namespace[name]()()  # type: ignore[operator]
    except NameError:
        exc_info = sys.exc_info()
    else:  # pragma: no cover - the source must raise
        pytest.fail("no NameError")
    return logging.LogRecord(TORNADO_LOGGER, logging.ERROR, __file__, 1,
                             "Exception in callback %r", ("cancel",), exc_info)


def test_the_bugs_record_is_dropped() -> None:
    record = _record_of(_SYNC, os.path.join("site-packages", "distributed", "utils.py"))
    assert "cannot access free variable 'future'" in str(record.exc_info[1])  # type: ignore[index]
    assert UnassignedSyncFuture().filter(record) is False


@pytest.mark.parametrize("filename", [os.path.join("mine", "utils.py"), "distributed.py"])
def test_the_same_error_elsewhere_passes(filename: str) -> None:
    assert UnassignedSyncFuture().filter(_record_of(_SYNC, filename)) is True


def test_other_records_pass() -> None:
    other = _SYNC.replace("future", "promise")  # another name, the same place
    path = os.path.join("distributed", "utils.py")
    assert UnassignedSyncFuture().filter(_record_of(other, path)) is True
    renamed = _SYNC.replace("cancel", "stop")  # another function of the module
    assert UnassignedSyncFuture().filter(_record_of(renamed, path)) is True
    plain = logging.LogRecord(TORNADO_LOGGER, logging.ERROR, __file__, 1, "no exception", (),
                              None)
    assert UnassignedSyncFuture().filter(plain) is True


def test_installed_once_on_tornados_logger() -> None:
    logger = logging.getLogger(TORNADO_LOGGER)
    quiet_unassigned_future()
    quiet_unassigned_future()
    assert sum(isinstance(f, UnassignedSyncFuture) for f in logger.filters) == 1


_RACE = """
import logging, os, signal, sys, threading, time
from distributed import Client
from distributed.utils import sync
if sys.argv[1] == "quiet":
    from subsymbolic.experiment.dask_quirks import quiet_unassigned_future
    quiet_unassigned_future()
logging.basicConfig(level=logging.ERROR)
if __name__ == "__main__":
    client = Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0")
    async def work():
        return 1
    client.loop.add_callback(time.sleep, 1.0)  # the loop busy: sync's coroutine cannot start
    threading.Timer(0.2, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
    try:
        sync(client.loop, work)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
    time.sleep(1.5)  # the cancel callback runs once the loop is free
    client.close()
"""


def test_a_ctrl_c_before_syncs_coroutine_started_prints_no_traceback(tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    script = tmp_path / "race.py"
    script.write_text(_RACE)

    def run(mode: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, str(script), mode], capture_output=True,
                              text=True, timeout=120)

    loud = run("loud")
    if "NameError" not in loud.stderr:
        pytest.skip("this distributed does not have the bug (or the race was missed)")
    quiet = run("quiet")
    assert quiet.stdout == "interrupted\n", quiet.stderr
    assert "NameError" not in quiet.stderr and "Traceback" not in quiet.stderr, quiet.stderr
