"""Saving figures: PNG and PDF, atomically, never drawn twice.

Figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot, no global backend
state) and written with :func:`save_figure`, which renders PNG and PDF to memory and writes both
atomically; inside :func:`subsymbolic.report.render_pool.background_rendering` the rendering
happens in a forked renderer while the caller builds the next figure (the files are byte for
byte the same). The arena drawing itself is the world's, :mod:`subsymbolic.world.drawing`.

Where the time goes, and what is not spent: a figure is laid out once for both formats and
then drawn once per format (savefig would lay it out and draw it twice per format); its PNG
is encoded by :mod:`subsymbolic.report.png` (the same pixels, several times faster than
Pillow); a figure already drawn the same way is not drawn again (:func:`figure_fingerprint`),
and the fingerprint leaves the axes' ticks to the renderer. Figures drawn on one reused
figure (:class:`LayeredPNG`) hash the unchanging artists once and measure only what changes
for their layout.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import io
import os
import re
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axis import Axis
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from subsymbolic.errors import InputError
from subsymbolic.io import atomic_write_bytes
from subsymbolic.report.png import encode_png
from subsymbolic.report.render_pool import active
from subsymbolic.world import drawing as _drawing

__all__ = ["LayeredPNG", "figure_fingerprint", "figure_weight", "render_figure", "save_figure"]


def _layout(fig: Figure) -> None:
    """Lay ``fig`` out once for all its formats, and leave it without a layout engine."""
    engine = fig.get_layout_engine()
    if engine is not None and type(engine).__name__ == "ConstrainedLayoutEngine":
        # lay the figure out once for all its formats (savefig would do it once per format);
        # then no engine at all: with any engine (even "none") savefig draws the whole figure
        # once more, without output, before the real draw -- half of its time, for nothing
        engine.execute(fig)
        fig.set_layout_engine(None)
        if fig.get_layout_engine() is not None:  # an rc setting chose an engine after all
            fig.set_layout_engine("none")


def _render(fig: Figure, targets: Sequence[tuple[Path, str, dict[str, Any] | None]],
            dpi: int) -> None:
    _layout(fig)
    blobs = {}
    for target, fmt, metadata in targets:
        if fmt == "png":
            blobs[target] = _png_bytes(fig, dpi, metadata)
            continue
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=dpi, metadata=metadata)
        blobs[target] = buf.getvalue()
    for target, data in blobs.items():
        atomic_write_bytes(target, data)


def _png_bytes(fig: Figure, dpi: int, metadata: dict[str, Any] | None) -> bytes:
    """``fig`` as PNG: the pixels ``savefig(format="png")`` draws, encoded faster.

    Matplotlib writes every PNG as RGBA through Pillow (every row filter tried, zlib level 6).
    A figure is opaque, so this writes the same pixels as RGB (an image with transparent
    pixels stays RGBA) with :func:`subsymbolic.report.png.encode_png`: several times faster to
    encode, the file about as large. The text chunks are Matplotlib's (``Software``) and
    ``metadata``'s; the resolution is recorded as savefig records it.
    """
    canvas = FigureCanvasAgg(fig)
    raw = io.BytesIO()
    fig.savefig(raw, format="raw", dpi=dpi)  # the pixels of savefig's PNG (same settings)
    width, height = int(canvas.renderer.width), int(canvas.renderer.height)
    pixels = np.frombuffer(raw.getbuffer(), dtype=np.uint8)
    if pixels.size != width * height * 4:  # not the renderer's buffer after all: the usual way
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi, metadata=metadata)
        return buf.getvalue()
    return _encode(pixels.reshape(height, width, 4), dpi, metadata)


def _encode(rgba: np.ndarray, dpi: int, metadata: dict[str, Any] | None) -> bytes:
    image = rgba[:, :, :3] if int(rgba[:, :, 3].min()) == 255 else rgba
    texts = {"Software": f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/",
             **(metadata or {})}
    return encode_png(image, texts, dpi)


class LayeredPNG:
    """Figures that differ only in a few artists, drawn faster: the rest drawn once.

    :meth:`save` writes the figure as :func:`save_figure` does (PNG and PDF, skipped when
    already drawn the same way), but its PNG is drawn in two layers: everything except
    ``changing`` (drawn once, kept, and drawn again only when the layout or ``layer_key``
    changes), then the ``changing`` artists over it, in the order of their z-order. That is
    pixel for pixel the whole figure drawn at once where the changing artists lie above the
    others (a higher z-order) or apart from them (a title above the axes); the caller
    guarantees it, and that the rest stays the same while ``layer_key`` does. The constrained
    layout is computed again only when what it measures changes. Used by
    :func:`subsymbolic.report.run_figures.plot_runs`.

    Parameters
    ----------
    fig
        The figure, reused for every save: change its artists between calls.
    dpi
        Resolution of the PNG.
    """

    def __init__(self, fig: Figure, dpi: int = 150) -> None:
        self.fig = fig
        self.dpi = dpi
        self.canvas = FigureCanvasAgg(fig)
        self.engine = fig.get_layout_engine()
        self.positions = [ax.get_position(original=True) for ax in fig.axes]
        self._key: Any = None
        self._layer: Any = None
        self._layout: tuple[Any, list[Any]] | None = None  # what was measured, positions
        self._hashed: dict[int, tuple[Any, bytes]] = {}  # id: the artist, its fingerprint bytes

    def _targets(self, path: str | os.PathLike[str]
                 ) -> tuple[tuple[Path, str, dict[str, Any] | None], ...]:
        png, pdf = Path(path).with_suffix(".png"), Path(path).with_suffix(".pdf")
        return (png, "png", None), (pdf, "pdf", {"CreationDate": None})

    def _reset(self) -> None:
        """Put the figure back as a new one is before its layout (the layout starts there)."""
        self.fig.set_layout_engine(self.engine)
        for ax, position in zip(self.fig.axes, self.positions, strict=True):
            ax.set_position(position)
            ax.set_in_layout(True)  # set_position takes an axes out of the layout

    def fingerprint(self, path: str | os.PathLike[str], fresh: Sequence[Any]) -> str:
        """:func:`figure_fingerprint` of the figure as it is now, saved to ``path``.

        Drawing moves some of a figure's texts (axis labels), so a fingerprint taken after a
        draw would differ from the same figure's taken before one: each artist is hashed as it
        was at the first fingerprint that met it (taken before any draw), except the ``fresh``
        ones (and what they hold), hashed as they are now: the artists added or changed since,
        not drawn yet. The fingerprint of a figure is then the same whether or not others were
        drawn before it, and only the fresh artists are hashed again (an artist changed but not
        named fresh would keep its first fingerprint: name every one).
        """
        self._reset()
        for ax in self.fig.axes:
            # hashing an axes asks for its position, which applies its aspect and so moves
            # what is placed by it (a legend's anchor): as if it were hashed again
            ax.get_position()
        renew = {id(a) for artist in fresh for a in _drawn_artists(artist)}
        h = _fingerprint_head(self.fig, self._targets(path), self.dpi)
        for artist in _drawn_artists(self.fig):
            if id(artist) in renew:
                h.update(_artist_bytes(artist))
                continue
            entry = self._hashed.get(id(artist))
            if entry is None or entry[0] is not artist:  # (an id may be a removed one's)
                entry = self._hashed[id(artist)] = (artist, _artist_bytes(artist))
            h.update(entry[1])
        return h.hexdigest()

    @staticmethod
    def is_drawn(path: str | os.PathLike[str], key: str) -> bool:
        """Whether ``<stem>.png`` and ``.pdf`` are there, drawn from fingerprint ``key``."""
        png, pdf = Path(path).with_suffix(".png"), Path(path).with_suffix(".pdf")
        return _drawn_key(png) == key and png.is_file() and pdf.is_file()

    def save(self, changing: Sequence[Any], path: str | os.PathLike[str], key: str,
             layer_key: Any = None) -> tuple[Path, Path]:
        """Write the figure as ``<stem>.png`` and ``<stem>.pdf`` (here, never in a child).

        ``key`` is the figure's :meth:`fingerprint`, recorded in the PNG.
        """
        fig = self.fig
        (png, _, _), (pdf, _, _) = self._targets(path)
        self._reset()
        # The constrained layout is a function of what it measures, each axes' box for the
        # layout (its tight box, in which a title counts by its height only), taken from the
        # positions _reset restores: the same boxes, the same layout, without computing it.
        # The rest of the figure stays the same while layer_key does, so the boxes are the
        # same when the changing artists' own boxes for the layout are (measuring those alone
        # spares measuring every tick label of every axes at each save)
        renderer = self.canvas.get_renderer()
        measured = (layer_key, _layout_boxes(changing, renderer))
        if self._layout is not None and self._layout[0] == measured:
            for ax, position in zip(fig.axes, self._layout[1], strict=True):
                ax.set_position(position)
                ax.set_in_layout(True)
            fig.set_layout_engine(None)
            if fig.get_layout_engine() is not None:
                fig.set_layout_engine("none")
        else:
            _layout(fig)
            self._layout = (measured, [ax.get_position(original=True) for ax in fig.axes])
        layout = tuple(tuple(ax.get_position(original=True).bounds) for ax in fig.axes)
        original_dpi = fig.dpi
        fig.dpi = self.dpi
        try:
            if self._key != (layout, layer_key):
                hidden = [a for a in changing if a.get_visible()]
                for artist in hidden:
                    artist.set_visible(False)
                try:
                    self.canvas.draw()
                finally:
                    for artist in hidden:
                        artist.set_visible(True)
                self._layer = self.canvas.copy_from_bbox(fig.bbox)
                self._key = (layout, layer_key)
            else:
                self.canvas.restore_region(self._layer)
                for ax in fig.axes:  # as drawing the axes would (an equal aspect moves them)
                    locator = ax.get_axes_locator()
                    renderer = self.canvas.get_renderer()
                    ax.apply_aspect(None if locator is None else locator(ax, renderer))
            renderer = self.canvas.get_renderer()
            for artist in sorted(changing, key=lambda a: a.get_zorder()):
                artist.draw(renderer)
            pixels = np.asarray(self.canvas.buffer_rgba())
            data = _encode(pixels, self.dpi, {_KEY_CHUNK: key})
        finally:
            fig.dpi = original_dpi
        buf = io.BytesIO()
        fig.savefig(buf, format="pdf", dpi=self.dpi, metadata={"CreationDate": None})
        atomic_write_bytes(png, data)
        atomic_write_bytes(pdf, buf.getvalue())
        return png, pdf


def _layout_boxes(artists: Sequence[Any], renderer: Any) -> tuple[Any, ...]:
    """What the constrained layout measures of each of ``artists`` (None: nothing).

    As :meth:`matplotlib.axes.Axes.get_tightbbox` counts it for the layout: an axes' title by
    its height (its box narrowed to one pixel about its centre), another artist by its tight
    box where the axes counts it (:meth:`~matplotlib.axes.Axes.get_default_bbox_extra_artists`:
    visible, in the layout, not clipped to the axes), a figure's own artist by its tight box.
    """
    extra: dict[int, set[int]] = {}
    out: list[Any] = []
    for artist in artists:
        ax = getattr(artist, "axes", None)
        box = None
        if not artist.get_visible():
            pass
        elif ax is not None and any(artist is getattr(ax, name, None)
                                    for name in ("title", "_left_title", "_right_title")):
            bt = artist.get_window_extent(renderer)
            x0, y0, x1, y1 = bt.extents
            if bt.width > 0:
                x0 = (x0 + x1) / 2 - 0.5
                x1 = x0 + 1.0
            box = (x0, y0, x1, y1)
        else:
            if ax is not None and id(ax) not in extra:
                extra[id(ax)] = {id(a) for a in ax.get_default_bbox_extra_artists()}
            if ax is None or id(artist) in extra[id(ax)]:
                bb = artist.get_tightbbox(renderer)
                box = None if bb is None else tuple(bb.extents)
        out.append(box)
    return tuple(out)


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


@functools.cache
def _code_key() -> bytes:
    """The drawing code's identity: matplotlib's version, this package's figure modules and the
    world's drawing (:mod:`subsymbolic.world.drawing`); read once per process."""
    h = hashlib.sha256(matplotlib.__version__.encode())
    here = Path(__file__).parent
    for name in sorted(p.name for p in here.glob("*.py")):
        h.update(name.encode() + (here / name).read_bytes())
    drawing = Path(_drawing.__file__)
    h.update(b"world/" + drawing.name.encode() + drawing.read_bytes())
    return h.digest()


def _drawn_artists(fig: Any) -> Iterator[Any]:
    """Every artist of ``fig`` (what ``fig.findobj()`` gives), without the axes' tick objects;
    ``fig`` may be any artist (it and what it holds).

    Ticks are made lazily, when a figure is drawn; asking an axis for them makes them (most of
    a figure's building time, and in the caller rather than in the renderer). An axis is
    hashed by what its ticks will show instead (see :func:`_axis_bytes`).
    """
    stack: list[Any] = [fig]
    while stack:
        artist = stack.pop()
        yield artist
        if isinstance(artist, Axis):
            children = [artist.label, artist.offsetText]
        else:
            children = artist.get_children()
        stack.extend(reversed(children))


def _axis_bytes(axis: Axis) -> bytes:
    """What an axis's ticks will draw: the tick locations, their labels and the tick style."""
    parts = [repr(sorted(getattr(axis, attr, {}).items(), key=str)).encode()
             for attr in ("_major_tick_kw", "_minor_tick_kw")]
    for ticker, minor in ((axis.major, False), (axis.minor, True)):
        with contextlib.suppress(TypeError, ValueError, AttributeError, NotImplementedError):
            locs = np.asarray(axis.get_ticklocs(minor=minor), dtype=np.float64)
            parts.append(_value_bytes(locs))
            if ticker.formatter is not None:
                parts.append(repr(ticker.formatter.format_ticks(locs.tolist())).encode())
    return b"".join(parts)


def figure_fingerprint(fig: Figure, targets: Sequence[tuple[Path, str, dict[str, Any] | None]],
                       dpi: int) -> str:
    """A digest of what ``fig`` would draw into ``targets``, taken before drawing it.

    It covers the drawing code (matplotlib's version and the sources of
    :mod:`subsymbolic.report`), the figure's size, the formats, the resolution, and for every
    artist in the figure its type and its data and style (line and marker data, offsets, image
    arrays, texts, positions, colours, widths, hatches, limits, patch geometry, arrow fields);
    for every axis its tick locations, tick labels and tick style. Two figures with the same
    fingerprint render to the same files.
    """
    h = _fingerprint_head(fig, targets, dpi)
    for artist in _drawn_artists(fig):
        h.update(_artist_bytes(artist))
    return h.hexdigest()


def _fingerprint_head(fig: Figure, targets: Sequence[tuple[Path, str, dict[str, Any] | None]],
                      dpi: int) -> Any:
    """The digest of :func:`figure_fingerprint` before the artists: code, size, formats."""
    h = hashlib.sha256(_code_key())
    size = tuple(float(v) for v in fig.get_size_inches())
    h.update(repr((size, dpi, [(t.name, f, sorted((m or {}).items(), key=str))
                               for t, f, m in targets])).encode())
    return h


def _artist_bytes(artist: Any) -> bytes:
    """What :func:`figure_fingerprint` hashes of one artist (its children apart)."""
    kind: type = type(artist)
    parts = [kind.__name__.encode()]
    if isinstance(artist, Axis):
        parts.append(_axis_bytes(artist))
    for name in _getters(kind):
        try:
            value = getattr(artist, name)()
        except (TypeError, ValueError, AttributeError, NotImplementedError):
            continue
        parts.append(name.encode() + _value_bytes(value))
    for name in ("U", "V", "X", "Y"):  # a quiver's arrows
        if isinstance(getattr(artist, name, None), np.ndarray):
            parts.append(name.encode() + _value_bytes(getattr(artist, name)))
    get_path = getattr(artist, "get_path", None)
    if callable(get_path):
        with contextlib.suppress(TypeError, ValueError, AttributeError, NotImplementedError):
            parts.append(_value_bytes(np.asarray(get_path().vertices)))
    get_paths = getattr(artist, "get_paths", None)
    if callable(get_paths):
        with contextlib.suppress(TypeError, ValueError, AttributeError, NotImplementedError):
            parts.extend(_value_bytes(np.asarray(path.vertices)) for path in get_paths())
    transform = getattr(artist, "get_patch_transform", None)
    if callable(transform):
        with contextlib.suppress(TypeError, ValueError, AttributeError, NotImplementedError):
            parts.append(_value_bytes(np.asarray(transform().get_matrix())))
    return b"".join(parts)


@functools.cache
def _getters(kind: type) -> tuple[str, ...]:
    """The names in :data:`_FINGERPRINT_GETTERS` that artists of type ``kind`` have."""
    return tuple(n for n in _FINGERPRINT_GETTERS if callable(getattr(kind, n, None)))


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
    changed). Inside :func:`~subsymbolic.report.render_pool.background_rendering` the rendering
    happens in a forked child and this returns at once.
    """
    pngs = [t for t, f, _ in targets if f == "png"]
    if pngs:
        key = figure_fingerprint(fig, targets, dpi)
        if _drawn_key(pngs[0]) == key and all(t.is_file() for t, _, _ in targets):
            return
        targets = _with_key(targets, key)
    pool = active()
    if not pool.forking:
        _render(fig, targets, dpi)
    else:
        pool.submit(lambda: _render(fig, targets, dpi), str(targets[0][0]), figure_weight(fig))


def figure_weight(fig: Figure) -> int:
    """A figure's rendering cost, roughly, in run figures: its axes, and its collections'
    shapes by the five hundred (only the renderers' schedule depends on it).

    A collection's shapes are its paths or its offsets, the more numerous (a quiver makes its
    arrows' paths only when drawn; a scatter has one path, drawn at every offset).
    """
    shapes = sum(max(len(c.get_paths()), int(np.shape(c.get_offsets())[0]))
                 for ax in fig.axes for c in ax.collections)
    return max(1, len(fig.axes) + shapes // 500)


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
    >>> from subsymbolic.world.drawing import arena_figure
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
