"""The report's render pool: figures rendered in forked children while the caller builds the next.

Inside :func:`background_rendering` the rendering of every figure saved
(:func:`subsymbolic.report.saver.save_figure`), most of a figure's cost, happens in forked child
processes, at most one per free core (:func:`subsymbolic.cores.worker_budget`), while the
caller builds the next figures: a child inherits the finished figures in memory (nothing is
pickled or sent), renders them, writes the files atomically and exits; leaving the block waits
for every child and raises if one failed. The files are byte for byte those of rendering in
the caller. The children are started by :class:`subsymbolic.processes.ForkedChildren` and follow
its fork rule: they draw with the Matplotlib backends imported before the first fork and write
files, nothing else.

A caller may start drawing before it has read all its input (``hold``: the files wait for
:meth:`RenderPool.release`) and run whole drawing jobs in a renderer (:func:`run_in_background`,
used by :func:`subsymbolic.report.run_figures.plot_runs`). Small figures waiting for a renderer go
to one child together (a fork costs about as much as drawing a small figure).

The pool of the block is held by the block's context (:data:`contextvars`), not by a global: the
figure code asks :func:`active` for it; outside any block that is an inline pool, which runs
every job at once in the caller.
"""

from __future__ import annotations

import codecs
import contextlib
import contextvars
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

from subsymbolic.cores import worker_budget
from subsymbolic.errors import SubsymbolicError
from subsymbolic.io import write_group
from subsymbolic.processes import ForkedChildren, can_fork, stop_forkserver

__all__ = ["RenderPool", "active", "background_rendering", "background_workers",
           "run_in_background"]

#: The least work (in figure weights, see :func:`subsymbolic.report.saver.figure_weight`) a
#: renderer is forked for, if that much waits.
_MIN_SHARE = 3

Job = tuple[Callable[[], object], str, int]  # the job, what it draws (for errors), its weight


@dataclass(frozen=True)
class _Batch:
    """What a renderer draws (for its errors) and, if held, the end of its control pipe."""

    whats: tuple[str, ...]
    control: int | None


class RenderPool:
    """Forked renderers: at most ``workers`` children at once (or none: an inline pool).

    A job submitted while a renderer is free is forked at once; jobs submitted while all are
    busy wait, and the next child to start takes a share of the waiting ones (an equal share per
    worker, by weight, and at least :data:`_MIN_SHARE`) and runs them one after another: fewer
    forks when the caller builds faster than the children draw (each fork costs the caller the
    copy of its page tables, and the child the pages it touches, about as much as drawing a
    small figure). Without ``fork``, or where there is no ``os.fork``, every job runs at once in
    the caller (an inline pool).

    With ``held``, the children's files are written (renamed into place) only once
    :meth:`release` says so; a child still waiting when the caller gives up writes nothing.

    Examples
    --------
    >>> pool = RenderPool(1, fork=False)
    >>> pool.submit(lambda: print("drawn here"), "a figure")
    drawn here
    """

    def __init__(self, workers: int, held: bool = False, *, fork: bool = True) -> None:
        self.workers = max(1, workers)
        self.forking = fork and can_fork()
        self.held = held and self.forking
        self.pending: list[Job] = []
        self.failures: list[str] = []
        self._children: ForkedChildren[_Batch] = ForkedChildren()
        self._controls: set[int] = set()  # held children's pipes: the end that lets them write

    def submit(self, job: Callable[[], object], what: str, weight: int = 1) -> None:
        """Run ``job`` (named ``what`` in its error) in a renderer, or here in an inline pool."""
        if not self.forking:
            job()
            return
        self.pending.append((job, what, max(1, weight)))
        self._reap(block=False)
        self._launch()

    def _launch(self) -> None:
        while self.pending and len(self._children) < self.workers:
            # an equal share of the waiting work per worker (weights: axes drawn), and never
            # less than a few small figures' worth: a fork costs about as much as drawing a
            # small figure (the child copies the pages it touches), so several go together
            share = max(-(-sum(w for _, _, w in self.pending) // self.workers), _MIN_SHARE)
            n = taken = 0
            while n < len(self.pending) and (n == 0 or taken + self.pending[n][2] <= share):
                taken += self.pending[n][2]
                n += 1
            batch, self.pending = self.pending[:n], self.pending[n:]
            self._fork(batch)

    def _fork(self, batch: list[Job]) -> None:
        whats = tuple(what for _, what, _ in batch)
        if not self.held:
            self._children.start(lambda report_fd: _run_batch(batch, report_fd, None),
                                 _Batch(whats, None))
            return
        read_end, write_end = os.pipe()
        self._children.start(lambda report_fd: _run_batch(batch, report_fd, read_end),
                             _Batch(whats, write_end), child_only=[read_end],
                             parent_only=[write_end])
        self._controls.add(write_end)

    def release(self, write: bool = True) -> None:
        """Let the held children write their files (``write``) or leave without writing; the
        children started later write theirs at once."""
        for fd in self._controls:
            with contextlib.suppress(OSError):
                if write:
                    os.write(fd, b"1")
            self._children.close(fd)
        self._controls.clear()
        self.held = False

    def _reap(self, block: bool) -> None:
        for ended in self._children.collect(block):
            control = ended.tag.control
            if control in self._controls:
                self._controls.discard(control)
                self._children.close(control)
            if not ended.ok:
                self.failures.extend(
                    ended.message.splitlines() if ended.message else
                    [f"{', '.join(ended.tag.whats)}: renderer ended with status {ended.status}"])

    def drain(self, render_pending: bool = True) -> None:
        """Wait for every child; with ``render_pending``, render the waiting jobs first and let
        held children write, else drop the waiting jobs and held children's files."""
        if not render_pending:
            self.pending.clear()
        self.release(write=render_pending)
        while len(self._children) or self.pending:
            self._launch()
            self._reap(block=True)


class _Abort(Exception):
    """The caller failed: a held renderer leaves without writing."""


def _run_batch(batch: Sequence[Job], report_fd: int, control_fd: int | None) -> int:
    """A renderer's work: run its jobs; a held one writes its files only when the caller says.

    Returns the exit status: 1 if a job failed (named on ``report_fd``), else 0.
    """
    _ACTIVE.set(None)  # what the child saves, it renders itself
    code = 0

    def run() -> None:
        nonlocal code
        for job, what, _ in batch:
            try:
                job()
            except BaseException as e:
                code = 1
                with contextlib.suppress(BaseException):
                    os.write(report_fd, f"{what}: {type(e).__name__}: {e}\n".encode())

    if control_fd is None:
        run()
        return code
    # held: every file waits, written but not renamed, for the caller's word (write_group)
    with contextlib.suppress(_Abort), write_group():
        run()
        if os.read(control_fd, 1) != b"1":  # the caller's end closed without it: an error
            raise _Abort
    return code


#: The pool of the innermost :func:`background_rendering` block of this context (None: none).
_ACTIVE: contextvars.ContextVar[RenderPool | None] = contextvars.ContextVar(
    "render_pool", default=None)


def active() -> RenderPool:
    """The pool of the :func:`background_rendering` block the caller is in; outside any, an
    inline pool (every job runs at once, here)."""
    pool = _ACTIVE.get()
    return RenderPool(1, fork=False) if pool is None else pool


@contextlib.contextmanager
def background_rendering(workers: int | None = None, *,
                         hold: bool = False) -> Iterator[RenderPool]:
    """Render the figures saved inside the block in forked processes, several at once.

    Yields the block's :class:`RenderPool` (default: one renderer per free core). Where
    ``os.fork`` is missing (Windows) or ``workers`` is 1, figures are rendered in the caller as
    usual. Blocks do not nest (an inner block yields the outer one's pool). On leaving, every
    child has finished; a child that failed raises :class:`~subsymbolic.errors.SubsymbolicError`
    naming the figure (its files are then missing or left as they were: writes are atomic).

    With ``hold``, figures saved before :meth:`RenderPool.release` are drawn at once but their
    files are written only then (or when the block ends without an error); if the block ends
    with an error first, none of them is written. A caller can so start drawing before it has
    checked all its input (the pool's ``held`` says whether it may).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from subsymbolic.report.saver import save_figure
    >>> from subsymbolic.world import load_arena
    >>> from subsymbolic.world.drawing import arena_figure
    >>> out = Path(tempfile.mkdtemp()) / "lab.png"
    >>> with background_rendering(2):
    ...     png, pdf = save_figure(arena_figure(load_arena("lab")), out)
    >>> png.stat().st_size > 0 and pdf.stat().st_size > 0
    True
    """
    outer = _ACTIVE.get()
    if outer is not None:
        yield outer
        return
    n = worker_budget() if workers is None else int(workers)
    pool = RenderPool(n, held=hold, fork=n > 1)
    # the experiment's fork server is idle by now: ended (and reaped) whether or not renderers
    # are forked, so as not to hold its 150-200 MB beside them or beside the drawing, and so
    # that its CPU time and its workers' reach this process's own accounting (a server left to
    # end after this process does is no child of anyone's that waits for it)
    stop_forkserver()
    if pool.forking:
        # the renderers load no module (the fork rule): the backends before the first fork,
        # the codec the PDF backend writes its texts with and the Pillow plugins it embeds
        # images with (loaded on first use)
        import matplotlib.backends.backend_agg
        import matplotlib.backends.backend_pdf  # noqa: F401
        from PIL import Image

        codecs.lookup("utf-16-be")
        Image.preinit()
        sys.stdout.flush()
        sys.stderr.flush()
    token = _ACTIVE.set(pool)
    done = False
    try:
        yield pool
        done = True
    finally:
        _ACTIVE.reset(token)
        pool.drain(render_pending=done)  # after an error: no more figures, wait for the rest
    if pool.failures:
        raise SubsymbolicError("could not render " + "; ".join(pool.failures))


def background_workers() -> int:
    """How many renderers draw at once: the workers of the :func:`background_rendering` block
    (1 outside it, where figures are drawn by the caller)."""
    pool = active()
    return pool.workers if pool.forking else 1


def run_in_background(job: Callable[[], object], what: str, figures: int = 1) -> None:
    """Run ``job`` (drawing and writing ``figures`` figures) in a renderer: inside
    :func:`background_rendering` in a forked child, as figures are, else here and now.

    ``what`` names it in the error if it fails. Figures the job saves are rendered by the job's
    process itself.
    """
    active().submit(job, what, figures)
