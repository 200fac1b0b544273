"""Run many experimental runs: serially, on local processes, or on a Dask cluster.

:func:`run_all` takes a run function ``fn(payload, spec) -> dict``, a payload (everything the runs
share: configuration, trained models, tasks), the :class:`~subsymbolic.experiment.specs.RunSpec`
of each run and where to run them (an :class:`Execution`: the executor, its workers, a Dask
scheduler), and yields ``(spec, result)`` pairs as runs finish. The payload is sent to every
worker once, not with every run. What a run computes depends on the payload and its spec only
(its random numbers come from :meth:`RunSpec.seed_sequence`), so the three executors give identical
results, in whatever order runs finish.

Start method
------------
Local worker processes are started as :mod:`subsymbolic.processes` starts every process that runs
the package's code (its fork rule): forked from a fork server, a small single-threaded process
started afresh that imports the run function's modules and sets up Numba once before it forks the
first worker, or spawned where there is no fork server; never forked from the caller, whose threads
(Numba's, BLAS's, Dask's, Rich's) may hold a lock at that moment. Numba kernels load from their
on-disk cache (``cache=True``) in each worker.

Failures
--------
A run that raises is retried up to ``retries`` times (it is deterministic, so a retry recomputes
the same result; retries are for transient trouble such as a lost worker). A local worker process
that dies (segfault, out of memory) breaks the pool: the pool is restarted and every run that was
in flight counts one attempt. Workers end by themselves when the process that started them is
killed (no orphans are left behind), and quietly: once the parent is gone a worker writes nothing
to stderr. Workers ignore Ctrl-C (SIGINT reaches the whole process group); the parent, on Ctrl-C,
stops its workers at once and lets the ``KeyboardInterrupt`` through. On Dask, the scheduler
reruns the runs of a worker that dies (also finished runs whose results had not been fetched
yet). A run that still fails raises
:class:`RunFailedError` naming it.
"""

from __future__ import annotations

import contextvars
import logging
import os
import re
import signal
import uuid
from collections import Counter, deque
from collections.abc import Callable, Generator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing.reduction import ForkingPickler
from typing import TYPE_CHECKING, Any, Literal

from subsymbolic.cores import worker_budget
from subsymbolic.errors import InputError, SubsymbolicError
from subsymbolic.experiment.dask_quirks import quiet_unassigned_future
from subsymbolic.experiment.specs import RunSpec, pending_specs
from subsymbolic.processes import (
    become_worker,
    quiet_resource_tracker,
    start_forkserver,
    terminate_workers,
    worker_context,
)

if TYPE_CHECKING:
    from subsymbolic.experiment.store import ResultsStore

#: The executors :func:`run_all` knows.
EXECUTORS: tuple[str, ...] = ("serial", "processes", "dask")

ExecutorName = Literal["serial", "processes", "dask"]
RunFn = Callable[[Any, RunSpec], dict[str, Any]]
Progress = Callable[[int, int], None]

_log = logging.getLogger(__name__)
_INSTALL_DASK = "pip install 'subsymbolic[distributed]'"


class RunFailedError(SubsymbolicError, RuntimeError):
    """A run kept failing after its retries.

    Attributes
    ----------
    spec
        The run that failed.
    attempts
        How many times it was tried.
    """

    def __init__(self, spec: RunSpec, attempts: int, cause: BaseException | str) -> None:
        self.spec = spec
        self.attempts = attempts
        detail = cause if isinstance(cause, str) else f"{type(cause).__name__}: {cause}"
        super().__init__(f"run {spec.key} failed after {attempts} attempt(s): {detail}")


# -- worker side of the process pool --------------------------------------------------------------

#: The payload of the runs of this worker process, set once by :func:`_init_worker` (unset in
#: the parent and in a serial run, which pass it on themselves).
_WORKER_PAYLOAD: contextvars.ContextVar[Any] = contextvars.ContextVar("worker_payload")


def _init_worker(payload: Any, parent_pid: int | None = None) -> None:
    """Process-pool initializer: keep the shared payload (sent once per worker) for every run.

    The worker ignores Ctrl-C and ends with its parent
    (:func:`subsymbolic.processes.become_worker`). The payload is held in the worker's context:
    the pool's worker loop runs every run in the thread and context its initializer ran in.
    """
    _WORKER_PAYLOAD.set(payload)
    become_worker(parent_pid)


def _call_in_worker(fn: RunFn, spec: RunSpec) -> dict[str, Any]:
    return _checked(fn(_WORKER_PAYLOAD.get(), spec), spec)


def _checked(result: Any, spec: RunSpec) -> dict[str, Any]:
    if not isinstance(result, dict):
        raise TypeError(f"run function returned {type(result).__name__} for {spec.key}, not dict")
    return result


# -- where runs run -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Execution:
    """Where the runs run and how many at once: the executor, its workers, a Dask scheduler.

    Checked on construction, before any work or connection, so a command refuses a bad
    ``--executor``, ``--workers`` or ``--scheduler`` at once (an :class:`InputError` naming the
    option). Every layer that runs runs (:func:`run_all`, the experiment, the pipeline, the
    studies) takes one.

    Parameters
    ----------
    executor
        ``"serial"`` (in this process), ``"processes"`` (local worker processes) or ``"dask"``.
        Default: ``"dask"`` when ``scheduler`` is given, else ``"processes"`` (:attr:`name`).
    workers
        Local worker processes (``"processes"``, and ``"dask"`` with ``scheduler="local"``), at
        least 1; default: the free CPU cores (:func:`subsymbolic.cores.worker_budget`). Ignored
        for a remote scheduler.
    scheduler
        ``"tcp://host:8786"``-style address of a running Dask scheduler
        (:func:`check_scheduler`), or ``"local"`` for a ``LocalCluster`` of ``workers``
        single-threaded processes.

    Raises
    ------
    InputError
        Workers that are not a positive integer, an unknown executor, a scheduler with a
        non-Dask executor, or a scheduler that is not an address.

    Examples
    --------
    >>> Execution().name, Execution(scheduler="local").name, Execution("serial").name
    ('processes', 'dask', 'serial')
    >>> Execution("serial", scheduler="local")
    Traceback (most recent call last):
    ...
    subsymbolic.errors.InputError: --scheduler: a Dask scheduler was given, but the executor is \
'serial'
    """

    executor: ExecutorName | None = None
    workers: int | None = None
    scheduler: str | None = None

    def __post_init__(self) -> None:
        workers = self.workers
        if workers is not None and (
            isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
        ):
            raise InputError(f"workers must be a positive integer, got {workers!r}", "--workers")
        if self.executor is not None and self.executor not in EXECUTORS:
            raise InputError(
                f"unknown executor {self.executor!r}; choose one of {EXECUTORS}", "--executor"
            )
        if self.scheduler is not None and self.executor not in (None, "dask"):
            raise InputError(
                f"a Dask scheduler was given, but the executor is {self.executor!r}",
                "--scheduler",
            )
        if self.scheduler is not None:
            check_scheduler(self.scheduler)

    @property
    def chosen(self) -> bool:
        """Whether the caller chose anything (an executor, workers or a scheduler); if not, the
        pipeline may run work beside other work of its own in this process.

        >>> Execution().chosen, Execution(workers=2).chosen
        (False, True)
        """
        return not (self.executor is None and self.workers is None and self.scheduler is None)

    @property
    def name(self) -> ExecutorName:
        """The executor that runs: the one given, else ``"dask"`` with a scheduler, else
        ``"processes"``."""
        if self.executor is not None:
            return self.executor
        return "dask" if self.scheduler is not None else "processes"

    @property
    def address(self) -> str:
        """The Dask scheduler's address as checked (stripped), or ``"local"`` without one."""
        return "local" if self.scheduler is None else check_scheduler(self.scheduler)


# -- the public entry point -----------------------------------------------------------------------


def run_all(
    fn: RunFn,
    payload: Any,
    specs: Sequence[RunSpec],
    *,
    execution: Execution | None = None,
    retries: int = 2,
    progress: Progress | None = None,
    timeout_s: float = 10.0,
) -> Generator[tuple[RunSpec, dict[str, Any]], None, None]:
    """Run ``fn(payload, spec)`` for every spec and yield ``(spec, result)`` as runs finish.

    Parameters
    ----------
    fn
        The run function, a top-level (picklable) function returning a JSON-able dict. It must
        not modify ``payload``, and its result must depend on ``payload`` and ``spec`` only.
    payload
        What every run needs; pickled once and sent once to each worker.
    specs
        The runs, distinct. Results come in completion order (in spec order when serial).
    execution
        Where the runs run (:class:`Execution`); default ``Execution()``: local worker
        processes, one per free core.
    retries
        How many times a failing run is tried again before :class:`RunFailedError`.
    progress
        Called as ``progress(done, total)`` after each finished run.
    timeout_s
        How long to try to reach a Dask scheduler.

    Yields
    ------
    tuple of (RunSpec, dict)
        Closing the generator early (``close()``, or leaving a ``for`` loop over it with
        ``break``/an exception and dropping it) cancels the runs not yet started and stops the
        workers (a local cluster too).

    Raises
    ------
    InputError
        Dask not installed, or a scheduler that cannot be reached within ``timeout_s`` (raised
        on first iteration); a bad executor, workers or scheduler is refused by
        :class:`Execution` itself.
    RunFailedError
        A run still failed after ``retries`` retries.
    ValueError
        Specs that are not distinct, a negative ``retries`` or a ``timeout_s`` that is not
        positive (no command passes these on: a programming error).

    Examples
    --------
    >>> from subsymbolic.experiment.specs import experiment_specs
    >>> def fn(payload, spec):  # in real use a top-level function of a module
    ...     return {"key": spec.key, "x": payload * spec.run}
    >>> out = run_all(fn, 10, experiment_specs(1, 2, ("rbf",)), execution=Execution("serial"))
    >>> [r["x"] for _, r in out]
    [10, 20]
    """
    specs = list(specs)
    if len(set(specs)) != len(specs):
        raise ValueError("specs must be distinct")
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries must be a non-negative integer, got {retries!r}")
    if not timeout_s > 0:
        raise ValueError(f"timeout_s must be positive, got {timeout_s!r}")
    execution = Execution() if execution is None else execution
    workers = execution.workers
    if execution.name == "dask":
        address = execution.address
        return _run_dask(fn, payload, specs, workers, address, retries, progress, timeout_s)
    if execution.name == "processes":
        return _run_processes(fn, payload, specs, workers, retries, progress)
    return _run_serial(fn, payload, specs, retries, progress)


#: The address schemes of dask.distributed's transports.
SCHEDULER_SCHEMES = ("tcp", "tls", "inproc", "ws", "wss", "ucx")
_HOST_RE = re.compile(r"[A-Za-z0-9_.\-]{1,253}|\[[0-9A-Fa-f:.]{2,45}\]")


def check_scheduler(address: str) -> str:
    """A Dask scheduler address checked before anything connects: ``local`` or
    ``[scheme://]host:port`` (scheme one of :data:`SCHEDULER_SCHEMES`, port 1..65535).

    Examples
    --------
    >>> check_scheduler(" tcp://10.0.0.5:8786 ")
    'tcp://10.0.0.5:8786'
    >>> check_scheduler("bogus://x")
    Traceback (most recent call last):
    ...
    subsymbolic.errors.InputError: --scheduler: 'bogus://x' is not a Dask scheduler address: \
the scheme must be one of tcp, tls, inproc, ws, wss, ucx (e.g. tcp://host:8786, or local)
    """
    text = address.strip()
    example = "(e.g. tcp://host:8786, or local)"
    if not text:
        raise InputError("the scheduler address is empty", "--scheduler")
    if text == "local":
        return text
    shown = text if len(text) <= 80 else text[:77] + "..."
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    if scheme not in SCHEDULER_SCHEMES:
        raise InputError(
            f"{shown!r} is not a Dask scheduler address: the scheme must be one of "
            f"{', '.join(SCHEDULER_SCHEMES)} {example}",
            "--scheduler",
        )
    if scheme in ("inproc", "ucx") and rest:
        return text
    host, colon, port = rest.rpartition(":")
    if not colon or not _HOST_RE.fullmatch(host) or not (
        port.isdigit() and len(port) <= 5 and 1 <= int(port) <= 65535
    ):
        raise InputError(
            f"{shown!r} is not a Dask scheduler address: expected host:port with a port "
            f"1..65535 {example}",
            "--scheduler",
        )
    return text


def offset_progress(progress: Progress | None, already: int, total: int) -> Progress | None:
    """``progress`` for a run of the pending specs only, told ``(already + done, total)``.

    So runs already stored show as done, and the bar runs over all ``total`` runs.

    Examples
    --------
    >>> seen = []
    >>> offset_progress(lambda done, n: seen.append((done, n)), 3, 10)(1, 7); seen
    [(4, 10)]
    >>> offset_progress(None, 3, 10) is None
    True
    """
    if progress is None:
        return None
    report = progress
    return lambda done, _pending: report(already + done, total)


def run_pending(
    fn: RunFn,
    payload: Any,
    specs: Sequence[RunSpec],
    store: ResultsStore,
    **kwargs: Any,
) -> int:
    """Run the specs not yet in ``store`` and commit each result as it arrives.

    This is the resume loop of an experiment: killed at any point and called again with the same
    specs, it runs exactly the missing ones, so the store ends with every run exactly once.

    Parameters
    ----------
    fn, payload, specs
        As for :func:`run_all`.
    store
        The results store to skip completed runs from and to commit to.
    **kwargs
        Passed on to :func:`run_all` (``execution``, ``retries``, ...).

    Returns
    -------
    int
        How many runs were made now.

    Examples
    --------
    >>> import tempfile
    >>> from subsymbolic.experiment.store import ResultsStore
    >>> from subsymbolic.experiment.specs import experiment_specs
    >>> store = ResultsStore(tempfile.mkdtemp(), fingerprint="f")
    >>> run_pending(lambda p, s: {}, None, [], store, execution=Execution("serial"))
    0
    """
    todo = pending_specs(specs, store.completed_keys())
    made = 0
    for _, result in run_all(fn, payload, todo, **kwargs):
        store.add(result)
        made += 1
    return made


# -- serial ---------------------------------------------------------------------------------------


def _run_serial(
    fn: RunFn, payload: Any, specs: list[RunSpec], retries: int, progress: Progress | None
) -> Generator[tuple[RunSpec, dict[str, Any]], None, None]:
    total = len(specs)
    for done, spec in enumerate(specs, start=1):
        attempt = 0
        while True:
            attempt += 1
            try:
                result = _checked(fn(payload, spec), spec)
                break
            except Exception as e:
                if attempt > retries:
                    raise RunFailedError(spec, attempt, e) from e
        if progress is not None:
            progress(done, total)
        yield spec, result


# -- local processes ------------------------------------------------------------------------------


def _check_picklable(obj: Any, what: str) -> None:
    """Fail early, with a clear message, for what multiprocessing could not send to a worker.

    (The payload is our own in-memory object, serialised by multiprocessing for its own worker
    processes; no file is ever unpickled.)
    """
    try:
        ForkingPickler.dumps(obj)
    except Exception as e:
        raise TypeError(
            f"the {what} cannot be pickled for worker processes ({type(e).__name__}: {e}); "
            "use a top-level function and plain data"
        ) from None


def _run_processes(
    fn: RunFn,
    payload: Any,
    specs: list[RunSpec],
    workers: int | None,
    retries: int,
    progress: Progress | None,
) -> Generator[tuple[RunSpec, dict[str, Any]], None, None]:
    if not specs:
        return
    _check_picklable(fn, "run function")
    _check_picklable(payload, "payload")
    n_workers = min(workers, len(specs)) if workers else worker_budget(limit=len(specs))
    context = worker_context()
    quiet_resource_tracker()
    # the fork server imports the run function's module and the payload's type's once
    modules = (getattr(fn, "__module__", None), type(payload).__module__)
    start_forkserver(context, [m for m in modules if isinstance(m, str)])

    def new_pool() -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            max_workers=n_workers,
            mp_context=context,
            initializer=_init_worker,
            initargs=(payload, os.getpid()),
        )

    total = len(specs)
    done = 0
    queue: deque[RunSpec] = deque(specs)
    attempts: Counter[RunSpec] = Counter()
    inflight: dict[Future[dict[str, Any]], RunSpec] = {}
    max_inflight = 2 * n_workers
    pool = new_pool()

    def failed(spec: RunSpec, error: BaseException) -> None:
        attempts[spec] += 1
        if attempts[spec] > retries:
            raise RunFailedError(spec, attempts[spec], error) from error
        queue.appendleft(spec)

    try:
        while queue or inflight:
            while queue and len(inflight) < max_inflight:
                spec = queue.popleft()
                try:
                    inflight[pool.submit(_call_in_worker, fn, spec)] = spec
                except BrokenProcessPool:
                    # a worker died since the last wait: this run was never handed over; the
                    # runs in flight fail with the pool below, and it is replaced
                    queue.appendleft(spec)
                    if not inflight:  # nothing left to tell of it: replace it now
                        pool.shutdown(wait=True, cancel_futures=True)
                        pool = new_pool()
                        continue
                    break
            finished, _ = wait(list(inflight), return_when=FIRST_COMPLETED)
            broken = False
            for fut in finished:
                spec = inflight.pop(fut)
                error = fut.exception()
                if isinstance(error, BrokenProcessPool):
                    broken = True
                    failed(spec, error)
                elif error is not None:
                    failed(spec, error)
                else:
                    done += 1
                    if progress is not None:
                        progress(done, total)
                    yield spec, fut.result()
            if broken:
                # A worker died: every run still in flight is lost with the pool.
                survivors = list(inflight.items())
                inflight.clear()
                pool.shutdown(wait=True, cancel_futures=True)
                pool = new_pool()
                for fut, spec in survivors:
                    if fut.done() and not fut.cancelled() and fut.exception() is None:
                        done += 1
                        if progress is not None:
                            progress(done, total)
                        yield spec, fut.result()
                    else:
                        failed(spec, BrokenProcessPool("a worker process died"))
    except BaseException:
        # Ctrl-C, a run that failed for good, or the generator closed early: the runs in
        # flight are not wanted any more, so end the workers now instead of waiting for them.
        terminate_workers(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


# -- Dask -----------------------------------------------------------------------------------------


def _run_dask(
    fn: RunFn,
    payload: Any,
    specs: list[RunSpec],
    workers: int | None,
    address: str,
    retries: int,
    progress: Progress | None,
    timeout_s: float,
) -> Generator[tuple[RunSpec, dict[str, Any]], None, None]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InputError(
            f"the Dask executor needs dask.distributed, not installed: {_INSTALL_DASK}"
        ) from None

    quiet_unassigned_future()  # a Ctrl-C at the wrong moment: distributed's own traceback
    cluster: Any = None
    client: Any = None
    futures: dict[Any, RunSpec] = {}
    try:
        if address == "local":
            # SIGINT blocked while the cluster starts: its event-loop thread and every worker
            # process it starts inherit the mask, so a Ctrl-C (sent by the terminal to the whole
            # process group) reaches this process only, which closes the cluster in order,
            # instead of each worker printing its own KeyboardInterrupt traceback
            # (the resource tracker first: starting it unblocks SIGINT in the thread that starts
            # it, and the cluster's thread would start it with the first worker)
            from multiprocessing import resource_tracker

            resource_tracker.ensure_running()
            blocked = hasattr(signal, "pthread_sigmask")
            mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if blocked else None
            try:
                cluster = LocalCluster(
                    n_workers=workers or worker_budget(),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    # its workers' own log lines (a run cancelled by Ctrl-C is a WARNING there)
                    # are not the user's business: errors still show
                    silence_logs=logging.ERROR,
                )
                client = Client(cluster, timeout=timeout_s, set_as_default=False)
            finally:
                if mask is not None:
                    signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a pending Ctrl-C: now
        else:
            try:
                client = Client(address, timeout=timeout_s, set_as_default=False)
            except Exception as e:
                raise InputError(
                    f"cannot reach Dask scheduler at {address}: {type(e).__name__}: {e}",
                    "--scheduler",
                ) from None
        _log.info("Dask dashboard: %s", client.dashboard_link)
        if not specs:
            return
        payload_future = client.scatter(payload, broadcast=True)
        token = uuid.uuid4().hex[:8]
        for spec in specs:
            fut = client.submit(
                fn,
                payload_future,
                spec,
                key=f"{spec.key}-{token}",
                pure=False,
                retries=retries,
            )
            futures[fut] = spec
        total = len(specs)
        done = 0
        finished = as_completed(list(futures), loop=client.loop)
        for fut in finished:
            spec = futures[fut]
            if fut.status in ("lost", "pending"):
                # It finished on a worker that died before its result was fetched: the scheduler
                # computes it again elsewhere, so wait for it once more.
                finished.add(fut)
                continue
            del futures[fut]
            if fut.status != "finished":
                error = fut.exception() if fut.status == "error" else fut.status
                raise RunFailedError(spec, retries + 1, error)
            try:
                result = _checked(fut.result(), spec)
            except TypeError as e:
                raise RunFailedError(spec, 1, e) from e
            fut.release()
            done += 1
            if progress is not None:
                progress(done, total)
            yield spec, result
    finally:
        if client is not None:
            if futures:
                client.cancel(list(futures))
            client.close()
        if cluster is not None:
            cluster.close()
