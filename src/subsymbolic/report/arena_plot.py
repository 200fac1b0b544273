"""Saving figures: PNG and PDF, atomically, rendered in the background, never drawn twice.

The arena drawing (walls, objects, task area, exploration region, trajectories, tasks) is the
world's own, :mod:`subsymbolic.world.drawing`; :func:`plot_arena`, :func:`arena_figure` and
:func:`label_offsets` are importable from here too. Figures are built on
:class:`matplotlib.figure.Figure` directly (no pyplot, no global backend state) and written with
:func:`save_figure`, which renders PNG and PDF to memory and writes both atomically.

Inside :func:`background_rendering` the rendering (most of a figure's cost) happens in forked
child processes, one per usable core, while the caller builds the next figure: the child inherits
the finished figure in memory (nothing is pickled or sent), renders it, writes the files
atomically and exits; leaving the block waits for every child and raises if one failed. The files
are byte-for-byte those of rendering in the caller.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from subsymbolic.cores import usable_cores
from subsymbolic.errors import InputError, SubsymbolicError
from subsymbolic.io import atomic_write_bytes
from subsymbolic.world import drawing as _drawing

# The drawing itself is the world's (world/drawing.py); these names stay importable from here.
from subsymbolic.world.drawing import arena_figure as arena_figure
from subsymbolic.world.drawing import label_offsets as label_offsets
from subsymbolic.world.drawing import plot_arena as plot_arena


class _Background:
    """The forked renderers of one :func:`background_rendering` block."""

    def __init__(self, workers: int) -> None:
        self.workers = max(1, workers)
        self.running: list[tuple[int, int, str]] = []  # (pid, read end of its pipe, what)
        self.failures: list[str] = []

    def _reap(self, pid: int, fd: int, what: str) -> None:
        _, status = os.waitpid(pid, 0)
        with os.fdopen(fd, "rb") as pipe:
            message = pipe.read().decode("utf-8", "replace").strip()
        if not (os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0):
            self.failures.append(f"{what}: {message or f'renderer ended with status {status}'}")

    def submit(self, job: Any, what: str) -> None:
        while len(self.running) >= self.workers:
            self._reap(*self.running.pop(0))
        read_fd, write_fd = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: render, write, leave without running the parent's cleanup
            code = 0
            try:
                os.close(read_fd)
                job()
            except BaseException as e:
                code = 1
                with contextlib.suppress(BaseException):
                    os.write(write_fd, f"{type(e).__name__}: {e}".encode())
            finally:
                os._exit(code)
        os.close(write_fd)
        self.running.append((pid, read_fd, what))

    def drain(self) -> None:
        while self.running:
            self._reap(*self.running.pop(0))


_background: _Background | None = None


@contextlib.contextmanager
def background_rendering(workers: int | None = None) -> Iterator[None]:
    """Render the figures saved inside the block in forked processes, several at once.

    Where ``os.fork`` is missing (Windows) or ``workers`` is 1, figures are rendered in the
    caller as usual. Blocks do not nest (an inner block is a no-op). On leaving, every child has
    finished; a child that failed raises :class:`~subsymbolic.errors.SubsymbolicError` naming the
    figure (its files are then missing or left as they were: writes are atomic).

    Examples
    --------
    >>> import tempfile
    >>> from subsymbolic.world import load_arena
    >>> out = Path(tempfile.mkdtemp()) / "lab.png"
    >>> with background_rendering(2):
    ...     png, pdf = save_figure(arena_figure(load_arena("lab")), out)
    >>> png.stat().st_size > 0 and pdf.stat().st_size > 0
    True
    """
    global _background
    n = usable_cores() if workers is None else int(workers)
    if _background is not None or n <= 1 or not hasattr(os, "fork"):
        yield
        return
    # the renderers import nothing: load the backends before the first fork
    import matplotlib.backends.backend_agg
    import matplotlib.backends.backend_pdf  # noqa: F401

    sys.stdout.flush()
    sys.stderr.flush()
    pool = _Background(n)
    _background = pool
    try:
        yield
    finally:
        _background = None
        pool.drain()
    if pool.failures:
        raise SubsymbolicError("could not render " + "; ".join(pool.failures))


def _render(fig: Figure, targets: Sequence[tuple[Path, str, dict[str, Any] | None]],
            dpi: int) -> None:
    engine = fig.get_layout_engine()
    if engine is not None and type(engine).__name__ == "ConstrainedLayoutEngine":
        # lay the figure out once for all its formats (savefig would do it once per format)
        engine.execute(fig)
        fig.set_layout_engine("none")
    blobs = {}
    for target, fmt, metadata in targets:
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=dpi, metadata=metadata)
        blobs[target] = buf.getvalue()
    for target, data in blobs.items():
        atomic_write_bytes(target, data)


#: Getters whose values make up a drawn artist's fingerprint (see :func:`figure_fingerprint`).
_FINGERPRINT_GETTERS = (
    "get_xydata", "get_offsets", "get_array", "get_text", "get_position", "get_xlim", "get_ylim",
    "get_facecolor", "get_edgecolor", "get_color", "get_linewidth", "get_linestyle",
    "get_alpha", "get_hatch", "get_fontsize", "get_fontweight", "get_visible", "get_zorder",
    "get_rotation", "get_marker", "get_markersize", "get_sizes", "get_extent", "get_width",
    "get_height", "get_xy", "get_bbox_to_anchor", "get_ha", "get_va",
)


def _value_bytes(value: Any) -> bytes:
    if isinstance(value, np.ndarray):
        arr = np.ma.getdata(value)
        return repr((arr.shape, arr.dtype.str)).encode() + np.ascontiguousarray(arr).tobytes()
    points = getattr(value, "get_points", None)  # a bounding box: its corners
    if callable(points):
        with contextlib.suppress(TypeError, ValueError, AttributeError, NotImplementedError):
            return _value_bytes(np.asarray(points()))
    # an object shown by address is not part of the drawing's identity: its type is
    return re.sub(r" at 0x[0-9a-fA-F]+", "", repr(value)).encode()


def _code_key() -> bytes:
    """The drawing code's identity: matplotlib's version, this package's figure modules and the
    world's drawing (:mod:`subsymbolic.world.drawing`)."""
    import hashlib

    import matplotlib

    h = hashlib.sha256(matplotlib.__version__.encode())
    here = Path(__file__).parent
    for name in sorted(p.name for p in here.glob("*.py")):
        h.update(name.encode() + (here / name).read_bytes())
    drawing = Path(_drawing.__file__)
    h.update(b"world/" + drawing.name.encode() + drawing.read_bytes())
    return h.digest()


def figure_fingerprint(fig: Figure, targets: Sequence[tuple[Path, str, dict[str, Any] | None]],
                       dpi: int) -> str:
    """A digest of what ``fig`` would draw into ``targets``, taken before drawing it.

    It covers the drawing code (matplotlib's version and the sources of
    :mod:`subsymbolic.report`), the figure's size, the formats, the resolution, and for every
    artist in the figure its type and its data and style (line and marker data, offsets, image
    arrays, texts, positions, colours, widths, hatches, limits, patch geometry, arrow fields).
    Two figures with the same fingerprint render to the same files.
    """
    import hashlib

    h = hashlib.sha256(_code_key())
    size = tuple(float(v) for v in fig.get_size_inches())
    h.update(repr((size, dpi, [(t.name, f, sorted((m or {}).items(), key=str))
                               for t, f, m in targets])).encode())
    for artist in fig.findobj():
        h.update(type(artist).__name__.encode())
        for name in _FINGERPRINT_GETTERS:
            getter = getattr(artist, name, None)
            if not callable(getter):
                continue
            try:
                value = getter()
            except (TypeError, ValueError, AttributeError, NotImplementedError):
                continue
            h.update(name.encode() + _value_bytes(value))
        for name in ("U", "V", "X", "Y"):  # a quiver's arrows
            if isinstance(getattr(artist, name, None), np.ndarray):
                h.update(name.encode() + _value_bytes(getattr(artist, name)))
        get_path = getattr(artist, "get_path", None)
        if callable(get_path):
            with contextlib.suppress(TypeError, ValueError, AttributeError, NotImplementedError):
                h.update(_value_bytes(np.asarray(get_path().vertices)))
        get_paths = getattr(artist, "get_paths", None)
        if callable(get_paths):
            with contextlib.suppress(TypeError, ValueError, AttributeError, NotImplementedError):
                for path in get_paths():
                    h.update(_value_bytes(np.asarray(path.vertices)))
        transform = getattr(artist, "get_patch_transform", None)
        if callable(transform):
            with contextlib.suppress(TypeError, ValueError, AttributeError, NotImplementedError):
                h.update(_value_bytes(np.asarray(transform().get_matrix())))
    return h.hexdigest()


#: The PNG text chunk that records the fingerprint a PNG was drawn from.
_KEY_CHUNK = "subsymbolic-render-key"


def _drawn_key(png: Path) -> str | None:
    """The fingerprint recorded in a PNG this module wrote (None: none, or not readable)."""
    try:
        with open(png, "rb") as fh:
            head = fh.read(1 << 14)  # the text chunks come before the image data
    except OSError:
        return None
    match = re.search(re.escape(_KEY_CHUNK).encode() + rb"\x00([0-9a-f]{64})", head)
    return match.group(1).decode() if match else None


def _with_key(targets: Sequence[tuple[Path, str, dict[str, Any] | None]], key: str
              ) -> list[tuple[Path, str, dict[str, Any] | None]]:
    return [(t, f, {**(m or {}), _KEY_CHUNK: key} if f == "png" else m) for t, f, m in targets]


def render_figure(fig: Figure, targets: Sequence[tuple[Path, str, dict[str, Any] | None]],
                  dpi: int = 150) -> None:
    """Render ``fig`` to each ``(path, format, metadata)`` and write the files atomically.

    A figure already drawn the same way is not drawn again: the PNG records (in a text chunk) the
    :func:`figure_fingerprint` it was drawn from, and when that matches and every file is
    there, nothing is rendered (a report written again after a resume redraws only what
    changed). Inside :func:`background_rendering` the rendering happens in a forked child and
    this returns at once.
    """
    pngs = [t for t, f, _ in targets if f == "png"]
    if pngs:
        key = figure_fingerprint(fig, targets, dpi)
        if _drawn_key(pngs[0]) == key and all(t.is_file() for t, _, _ in targets):
            return
        targets = _with_key(targets, key)
    if _background is None:
        _render(fig, targets, dpi)
    else:
        _background.submit(lambda: _render(fig, targets, dpi), str(targets[0][0]))


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 150) -> tuple[Path, Path]:
    """Write ``fig`` as PNG and as PDF beside it (same stem), each atomically.

    ``path`` may end in ``.png`` or ``.pdf`` (or have no suffix); both files are written.

    Returns
    -------
    tuple of Path
        ``(png_path, pdf_path)``.

    Examples
    --------
    >>> import tempfile
    >>> from subsymbolic.world import load_arena
    >>> out = Path(tempfile.mkdtemp()) / "lab.png"
    >>> png, pdf = save_figure(arena_figure(load_arena("lab")), out)
    >>> png.name, pdf.name, png.stat().st_size > 0
    ('lab.png', 'lab.pdf', True)
    """
    p = Path(path)
    if p.suffix.lower() not in ("", ".png", ".pdf"):
        raise InputError(f"figure file must end in .png or .pdf, not {p.suffix!r}", p)
    png = p.with_suffix(".png")
    pdf = p.with_suffix(".pdf")
    # no creation date in the PDF, so the same figure gives the same bytes; the figures use
    # constrained layout, so no bbox_inches="tight" (which draws every figure twice)
    render_figure(fig, ((png, "png", None), (pdf, "pdf", {"CreationDate": None})), dpi)
    return png, pdf
