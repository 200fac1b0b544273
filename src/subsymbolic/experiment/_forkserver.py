"""Start-up work done once in the fork server of the local worker processes, not in each worker.

:func:`subsymbolic.experiment.executors.run_all` has the fork server import this module (after
the run function's module) when it starts the server; nothing else imports it. Where the run
function's module uses Numba, Numba's CPU target is initialised here by loading one kernel from
the on-disk cache: the first kernel a process loads sets up Numba's typing and lowering
registries (about 0.3 s of CPU); a worker forked afterwards inherits them and loads its kernels
in milliseconds. The fork server is started after the experiment's warm-up has filled the
cache, so this loads and does not compile; its result is not used. Then SIGINT, blocked while
the server imported, is ignored and unblocked (see below), and last the module creates the
file named by ``SUBSYMBOLIC_FORKSERVER_READY`` (when set): the parent waits for it before it
asks for a worker.

The fork server is single-threaded and stays so: Numba starts no thread here (no parallel
kernel runs), so forking from it is safe (see the start-method notes of the executors module).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from types import TracebackType

if "numba" in sys.modules:  # the run function's module uses Numba
    with contextlib.suppress(Exception):  # only a head start: a worker loads what it needs anyway
        import numpy as np

        from subsymbolic.perception import _som_kernels

        _som_kernels.best_units(np.zeros((1, 1)), np.zeros((1, 1)))

# The parent started the server with SIGINT blocked, so that a Ctrl-C does not interrupt the
# imports above with a traceback. From here on the server, and every worker it forks, ignores
# SIGINT: multiprocessing gives a forked worker the handlers the server had before its loop
# began (these), so no worker is ever, between its start and its initializer (which ignores
# SIGINT too), where a Ctrl-C would raise KeyboardInterrupt in the middle of start-up code.
# Ctrl-C reaches the parent, which stops the runs and ends the workers; a worker it abandoned
# half started ends silently (below). A Ctrl-C that came during the imports (pending) is
# dropped as SIGINT is unblocked.
if hasattr(signal, "pthread_sigmask") and signal.SIGINT in signal.pthread_sigmask(
    signal.SIG_BLOCK, set()
):
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})

# A worker whose start the parent abandoned (a Ctrl-C while it was being started: the parent
# stopped writing its start-up data, or removed the pool's semaphores, before the worker read
# them) fails in multiprocessing's start-up code, and the server's child prints that with
# sys.excepthook. Such a start has nobody left to serve: it ends silently (the parent already
# said "interrupted"). Any other failure is printed as before.
_print_exception = sys.excepthook


def _quiet_when_abandoned(
    kind: type[BaseException], error: BaseException, tb: TracebackType | None
) -> None:
    abandoned = issubclass(kind, EOFError | FileNotFoundError | BrokenPipeError) or (
        kind.__name__ == "UnpicklingError" and "truncated" in str(error)
    )
    if not abandoned:
        _print_exception(kind, error, tb)


sys.excepthook = _quiet_when_abandoned

# the parent waits for this file before it asks for a worker (see executors._start_forkserver)
_ready = os.environ.pop("SUBSYMBOLIC_FORKSERVER_READY", None)
if _ready:
    with contextlib.suppress(OSError):
        os.close(os.open(_ready, os.O_CREAT | os.O_WRONLY, 0o600))
