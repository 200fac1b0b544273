"""What the Dask executor works around in ``distributed`` itself (one known bug, so far).

A Ctrl-C while a :class:`distributed.Client` call waits in ``distributed.utils.sync``, just before
the loop thread started that call's coroutine, makes ``sync`` schedule its ``cancel`` callback,
which reads the coroutine's ``future`` before the coroutine assigned it (distributed 2026.11.0
declares ``future: asyncio.Future[T]`` and never initialises it; 2022's dask/distributed#5758 had
handled the unassigned future). Tornado logs the callback's ``NameError`` with a traceback on
stderr, beside our one line ("interrupted; run again to resume"). Nothing is lost by dropping
that record: the call was being cancelled, and the executor closes the client and its cluster
right after the Ctrl-C, which ends whatever the call had started.

:func:`quiet_unassigned_future` installs a :class:`logging.Filter` on tornado's application
logger that drops exactly that record (a ``NameError`` about ``future`` raised in a function
named ``cancel`` of ``distributed/utils.py``); every other record passes.

Examples
--------
>>> import logging
>>> quiet_unassigned_future()
>>> any(isinstance(f, UnassignedSyncFuture)
...     for f in logging.getLogger(TORNADO_LOGGER).filters)
True
"""

from __future__ import annotations

import logging
import os
from typing import Final

__all__ = ["TORNADO_LOGGER", "UnassignedSyncFuture", "quiet_unassigned_future"]

#: The logger tornado reports exceptions of loop callbacks to.
TORNADO_LOGGER: Final = "tornado.application"

_SOURCE: Final = os.path.join("distributed", "utils.py")


class UnassignedSyncFuture(logging.Filter):
    """Drops tornado's record of ``distributed.utils.sync``'s ``cancel`` reading an unassigned
    ``future`` (the module's bug); passes every other record."""

    def filter(self, record: logging.LogRecord) -> bool:
        exc = record.exc_info[1] if record.exc_info else None
        if not isinstance(exc, NameError) or "'future'" not in str(exc):
            return True
        tb = exc.__traceback__
        while tb is not None and tb.tb_next is not None:
            tb = tb.tb_next
        if tb is None:
            return True
        code = tb.tb_frame.f_code
        return not (code.co_name == "cancel" and code.co_filename.endswith(_SOURCE))


def quiet_unassigned_future() -> None:
    """Install :class:`UnassignedSyncFuture` on tornado's application logger (once)."""
    logger = logging.getLogger(TORNADO_LOGGER)
    if not any(isinstance(f, UnassignedSyncFuture) for f in logger.filters):
        logger.addFilter(UnassignedSyncFuture())
