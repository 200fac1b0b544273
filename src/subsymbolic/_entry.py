"""The ``subsymbolic`` console script's entry point, and ``python -m subsymbolic``'s.

Loading the command line takes a few tenths of a second (NumPy, SciPy, Numba and the package's
modules). A Ctrl-C meanwhile would end with the traceback of whichever import it interrupted, or
be lost in an import's cleanup ("Exception ignored in ..."). So :func:`main` loads it with SIGINT
blocked and unblocks it once it is loaded: a Ctrl-C that came meanwhile arrives then, and ends the
command with one line and exit code 130. This module imports nothing heavy; only
``import subsymbolic`` itself comes before that.
"""

from __future__ import annotations

import signal
import sys
from typing import Final, NoReturn

#: The line of a Ctrl-C before any command ran (``subsymbolic.cli._common.INTERRUPTED``'s words:
#: a test checks that they agree; this module does not import the command line to say it).
INTERRUPTED: Final = "interrupted; nothing was written"


def _interrupted() -> NoReturn:
    sys.stderr.write(f"{INTERRUPTED}\n")
    sys.stderr.flush()
    sys.exit(130)


def _reap_worker_server() -> None:
    """After a command that succeeded: end the experiment's fork server, if one runs, and wait
    for it. Left alone it ends just after this process, waited for by no one this process
    reports to, so its CPU time and its workers' (reaped by it) would be missing from ``time``
    and from a batch scheduler's accounting of the command. Not after a failure or a Ctrl-C:
    a server still importing would hold up the exit."""
    from subsymbolic.processes import stop_forkserver

    stop_forkserver()


def main() -> None:
    """Run the command line (:func:`subsymbolic.cli.main`); a Ctrl-C while it loads, or at any
    moment its own handlers do not cover, prints the one line and exits 130."""
    masking = hasattr(signal, "pthread_sigmask")
    try:
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if masking else None
        try:
            from subsymbolic.cli import main as run
        finally:
            if previous is not None:
                signal.pthread_sigmask(signal.SIG_SETMASK, previous)  # a pending Ctrl-C: now
    except KeyboardInterrupt:
        _interrupted()
    try:
        run()
    except KeyboardInterrupt:  # between the command line's own handlers (e.g. at its exit)
        _interrupted()
    except SystemExit as end:
        if end.code in (None, 0):
            _reap_worker_server()
        raise
    else:
        _reap_worker_server()
    finally:
        # The command has ended (its output written, its exit code set): a Ctrl-C during the
        # interpreter's own exit has nothing left to stop. Left to the default handler, it would
        # end the process by SIGINT, without a line and with the signal's status, not the code.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
