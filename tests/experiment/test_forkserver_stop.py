"""The idle fork server is ended before the report's renderers (its memory is not held beside
them), and the next pool starts a new one (issue 23: the process tree under 1 GiB)."""

from __future__ import annotations

import os
from multiprocessing import forkserver

import pytest

from subsymbolic.processes import can_fork, start_forkserver, stop_forkserver, worker_context


def _server_pid() -> int | None:
    return getattr(getattr(forkserver, "_forkserver", None), "_forkserver_pid", None)


@pytest.mark.skipif(worker_context().get_start_method() != "forkserver", reason="no fork server")
def test_stopping_the_fork_server_ends_it_and_a_new_pool_starts_another() -> None:
    context = worker_context()
    start_forkserver(context, ["json"])
    pid = _server_pid()
    assert pid is not None
    stop_forkserver()
    assert _server_pid() is None
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)  # ended and reaped
    stop_forkserver()  # none runs: nothing happens
    with context.Pool(1) as pool:
        assert pool.map(abs, [-3]) == [3]
    assert _server_pid() not in (None, pid)
    stop_forkserver()


@pytest.mark.skipif(not can_fork(), reason="no os.fork")
def test_the_render_pool_ends_the_fork_server_before_it_forks() -> None:
    from subsymbolic.report.render_pool import background_rendering

    start_forkserver(worker_context(), ["json"])
    with background_rendering(2) as pool:
        assert pool.forking
        assert _server_pid() is None


@pytest.mark.skipif(worker_context().get_start_method() != "forkserver", reason="no fork server")
def test_the_render_pool_ends_the_fork_server_when_it_draws_alone_too() -> None:
    # a budget of one (a busy machine): no renderers, but the idle server is ended all the same
    from subsymbolic.report.render_pool import background_rendering

    start_forkserver(worker_context(), ["json"])
    pid = _server_pid()
    assert pid is not None
    with background_rendering(1) as pool:
        assert not pool.forking
        assert _server_pid() is None
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)  # ended and reaped by this process
