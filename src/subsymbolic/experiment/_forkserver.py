"""Start-up work done once in the fork server of the local worker processes, not in each worker.

:func:`subsymbolic.processes.start_forkserver` has the fork server import this module (after the
run function's module) as the server starts, with :data:`~subsymbolic.processes.FORKSERVER_ENV`
in its environment; only then does the import act (:func:`set_up_server`), and it takes the
variable out of the environment. Imported anywhere else (a test, a documentation tool), it
changes nothing.

Where the run function's module uses Numba, Numba's CPU target is initialised here by loading
one kernel from the on-disk cache: the first kernel a process loads sets up Numba's typing and
lowering registries (about 0.3 s of CPU); a worker forked afterwards inherits them and loads its
kernels in milliseconds. The fork server is started after the experiment's warm-up has filled the
cache, so this loads and does not compile; its result is not used. Then SIGINT, blocked while the
server imported, is ignored and unblocked, the server's ``sys.excepthook`` is made quiet about
abandoned worker starts (see :func:`set_up_server`), and last the file named by the variable (if
any) is created: the parent waits for it before it asks for a worker.

The fork server is single-threaded and stays so: Numba starts no thread here (no parallel kernel
runs), so forking its workers from it follows the fork rule of :mod:`subsymbolic.processes`.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from collections.abc import Callable
from types import TracebackType

from subsymbolic.processes import FORKSERVER_ENV

__all__ = ["quiet_when_abandoned", "set_up_server"]

ExceptHook = Callable[[type[BaseException], BaseException, TracebackType | None], object]


def quiet_when_abandoned(print_exception: ExceptHook) -> ExceptHook:
    """An excepthook that says nothing of an abandoned worker start, else ``print_exception``.

    A worker whose start the parent abandoned (a Ctrl-C while it was being started: the parent
    stopped writing its start-up data, or removed the pool's semaphores, before the worker read
    them) fails in multiprocessing's start-up code, and the server's child prints that with
    ``sys.excepthook``. Such a start has nobody left to serve: it ends silently (the parent
    already said "interrupted"). Any other failure is printed as before.

    Examples
    --------
    >>> seen = []
    >>> hook = quiet_when_abandoned(lambda kind, error, tb: seen.append(kind.__name__))
    >>> hook(EOFError, EOFError(), None); hook(ValueError, ValueError("x"), None); seen
    ['ValueError']
    """

    def hook(kind: type[BaseException], error: BaseException, tb: TracebackType | None) -> None:
        abandoned = issubclass(kind, EOFError | FileNotFoundError | BrokenPipeError) or (
            kind.__name__ == "UnpicklingError" and "truncated" in str(error)
        )
        if not abandoned:
            print_exception(kind, error, tb)

    return hook


def set_up_server(ready: str) -> None:
    """The fork server's start-up: Numba set up, SIGINT ignored, excepthook, ``ready`` created.

    ``ready`` is the file the parent waits for ("" for none).
    """
    if "numba" in sys.modules:  # the run function's module uses Numba
        with contextlib.suppress(Exception):  # a head start only: a worker loads what it needs
            import numpy as np

            from subsymbolic.perception import _som_kernels

            _som_kernels.best_units(np.zeros((1, 1)), np.zeros((1, 1)))
    # The parent started the server with SIGINT blocked, so that a Ctrl-C does not interrupt
    # the imports with a traceback. From here on the server, and every worker it forks, ignores
    # SIGINT: multiprocessing gives a forked worker the handlers the server had before its loop
    # began (these), so no worker is ever, between its start and its initializer (which ignores
    # SIGINT too), where a Ctrl-C would raise KeyboardInterrupt in the middle of start-up code.
    # Ctrl-C reaches the parent, which stops the runs and ends the workers; a worker it
    # abandoned half started ends silently (the excepthook). A Ctrl-C that came during the
    # imports (pending) is dropped as SIGINT is unblocked.
    if hasattr(signal, "pthread_sigmask") and signal.SIGINT in signal.pthread_sigmask(
        signal.SIG_BLOCK, set()
    ):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    sys.excepthook = quiet_when_abandoned(sys.excepthook)
    if ready:  # the parent waits for this file before it asks for a worker
        with contextlib.suppress(OSError):
            os.close(os.open(ready, os.O_CREAT | os.O_WRONLY, 0o600))


# Only the fork server started by subsymbolic.processes.start_forkserver has the variable.
_ready = os.environ.pop(FORKSERVER_ENV, None)
if _ready is not None:
    set_up_server(_ready)
