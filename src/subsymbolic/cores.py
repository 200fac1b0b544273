"""How many CPU cores this process may use, and how many of them are free (the one owner).

Every CPU-bound part that runs work side by side asks here how much at once: the RBF networks'
threads (:mod:`subsymbolic.prediction.predictor`, the model's and the Fig. 6 sweep's), the
experiment's worker processes (:mod:`subsymbolic.experiment.executors`) and the report's forked
renderers (:mod:`subsymbolic.report.render_pool`). Each takes :func:`worker_budget` when it
starts, unless its caller gave a number.

The rule
--------
**The budget is the usable cores that other work leaves free, rounded to the nearest core, at
least 1.** The usable cores are those of this process's CPU affinity mask (a batch scheduler's
allocation), not the machine's (:func:`usable_cores`). The other work is measured, not guessed:
over a short window (:data:`WINDOW_S`) the busy time of the usable cores, less this process
tree's own CPU time in the same window (:func:`busy_cores`). Other work takes a core only when
it is seen in two windows one after the other (the second is measured only when the first would
take a core): a burst of a tenth of a second elsewhere would otherwise cost a whole phase a core
(seen on an idle 2-core machine, once in six runs: the Fig. 6 sweep on one thread, 7 s instead
of 4; what ran there was not found). So on an idle 2-core machine the budget is 2, beside one
CPU-bound job of someone else's 1, and never more than the cores: a thread or process beyond
the free cores only takes turns with the others (and with their caches) and holds memory. The
price is paid on a busy machine: the operating system shares the cores per thread, so fewer
threads get this process a smaller share, and its phases take longer than with a thread per core
(the other work, in turn, is not slowed). The 1-minute load average is not used: it lags a
minute behind and counts this process's own threads.

Examples
--------
>>> 1 <= worker_budget() <= usable_cores()
True
>>> worker_budget(limit=1)
1
"""

from __future__ import annotations

import os
import time

__all__ = ["WINDOW_S", "busy_cores", "usable_cores", "worker_budget"]

#: Seconds over which :func:`busy_cores` measures the other work (its cost to the caller).
WINDOW_S = 0.1


def usable_cores() -> int:
    """The number of cores this process may run on (at least 1).

    Examples
    --------
    >>> usable_cores() >= 1
    True
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _usable_cpu_ids() -> list[int] | None:
    try:
        return sorted(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return None


def _busy_seconds(cpu_ids: list[int] | None) -> float | None:
    """CPU seconds the cores ``cpu_ids`` (None: all) have spent busy so far, or None if unknown."""
    import psutil

    try:
        per_cpu = psutil.cpu_times(percpu=True)
    except (OSError, psutil.Error):  # pragma: no cover - no /proc/stat
        return None
    chosen = per_cpu if cpu_ids is None else [per_cpu[i] for i in cpu_ids if i < len(per_cpu)]
    idle = sum(t.idle + getattr(t, "iowait", 0.0) for t in chosen)
    return sum(sum(t) for t in chosen) - idle - sum(
        getattr(t, "guest", 0.0) + getattr(t, "guest_nice", 0.0) for t in chosen
    )  # guest time is counted in user time as well


def _own_seconds() -> float:
    """CPU seconds of this process and its living descendants so far."""
    import psutil

    total = 0.0
    try:
        me = psutil.Process()
        procs = [me, *me.children(recursive=True)]
    except psutil.Error:  # pragma: no cover - /proc unreadable
        return 0.0
    for proc in procs:
        try:
            t = proc.cpu_times()
        except psutil.Error:  # ended meanwhile
            continue
        total += t.user + t.system
    return total


def busy_cores(window_s: float = WINDOW_S) -> float:
    """How many of the usable cores other work keeps busy, measured over ``window_s`` seconds.

    The busy time of the usable cores in the window, less this process tree's own CPU time in
    it, divided by the window (0.0 where the operating system does not tell).

    Examples
    --------
    >>> 0.0 <= busy_cores(0.02) <= usable_cores()
    True
    """
    cpu_ids = _usable_cpu_ids()
    busy0, own0, t0 = _busy_seconds(cpu_ids), _own_seconds(), time.monotonic()
    time.sleep(window_s)
    busy1, own1, t1 = _busy_seconds(cpu_ids), _own_seconds(), time.monotonic()
    if busy0 is None or busy1 is None or t1 <= t0:
        return 0.0
    others = (busy1 - busy0) - (own1 - own0)
    return min(max(others / (t1 - t0), 0.0), float(usable_cores()))


def worker_budget(limit: int | None = None, window_s: float = WINDOW_S) -> int:
    """How many CPU-bound threads or processes to run at once now (the module's rule).

    Parameters
    ----------
    limit
        At most this many (e.g. the number of jobs there are); None: no limit but the cores.
    window_s
        Seconds over which the other work is measured (:func:`busy_cores`).

    Returns
    -------
    int
        The usable cores less those other work keeps busy, rounded to the nearest core, at
        least 1 and at most ``limit``. The other work is the smaller of two readings, one
        window after the other, where the first leaves a core busy (a burst is not a job).

    Examples
    --------
    >>> worker_budget(limit=3) in range(1, 4)
    True
    """
    cores = usable_cores()
    if cores == 1:
        return 1
    busy = busy_cores(window_s)
    if int(cores - busy + 0.5) < cores:  # would take a core: see that the work is still there
        busy = min(busy, busy_cores(window_s))
    budget = max(1, min(cores, int(cores - busy + 0.5)))
    return budget if limit is None else max(1, min(budget, limit))
