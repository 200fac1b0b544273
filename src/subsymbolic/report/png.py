"""A small, fast PNG encoder for rendered figures (8-bit RGB or RGBA, no interlacing).

Matplotlib hands its PNGs to Pillow, which tries every PNG row filter on every row and then
compresses at zlib level 6: for a figure (large flat areas, thin lines, text) most of that time
buys little. :func:`encode_png` writes every row unfiltered and compresses at zlib level 3:
several times faster, files about as large (a figure's flat areas compress well without a
filter). Any PNG reader reads the result; the pixels are exactly the array given.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Mapping

import numpy as np

__all__ = ["encode_png"]

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: zlib level of the image data: 3 is as small as 6 for figures, at half the time.
_LEVEL = 3


def _chunk(kind: bytes, data: bytes) -> bytes:
    return (struct.pack(">I", len(data)) + kind + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))


def _text_chunk(key: str, value: str) -> bytes:
    """A ``tEXt`` chunk (Latin-1), or an ``iTXt`` one (UTF-8) for other characters."""
    keyword = key.encode("latin-1")[:79]
    try:
        return _chunk(b"tEXt", keyword + b"\0" + value.encode("latin-1"))
    except UnicodeEncodeError:
        return _chunk(b"iTXt", keyword + b"\0\0\0\0\0" + value.encode("utf-8"))


def encode_png(pixels: np.ndarray, texts: Mapping[str, str | None] | None = None,
               dpi: float | None = None) -> bytes:
    """The PNG file of an ``(height, width, 3)`` RGB or ``(height, width, 4)`` RGBA uint8 array.

    Parameters
    ----------
    pixels
        The image, row 0 at the top.
    texts
        Text chunks to write (keyword: text; ``None`` values are left out), before the image
        data, as Pillow writes them.
    dpi
        If given, the resolution (a ``pHYs`` chunk, in pixels per metre as PNG records it).

    Returns
    -------
    bytes

    Examples
    --------
    >>> import io
    >>> from PIL import Image
    >>> rgb = np.zeros((2, 3, 3), dtype=np.uint8); rgb[0, 1] = (255, 128, 0)
    >>> data = encode_png(rgb, {"Software": "test"}, dpi=150)
    >>> im = Image.open(io.BytesIO(data))
    >>> im.mode, im.size, im.text["Software"], round(im.info["dpi"][0])
    ('RGB', (3, 2), 'test', 150)
    >>> bool((np.asarray(im) == rgb).all())
    True
    """
    image = np.asarray(pixels)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4):
        raise ValueError(f"expected an (h, w, 3) or (h, w, 4) uint8 array, got "
                         f"{image.dtype} {image.shape}")
    height, width, channels = image.shape
    if height == 0 or width == 0:
        raise ValueError("a PNG needs at least one pixel")
    colour_type = 2 if channels == 3 else 6
    # each row: filter type 0 (none), then the row's bytes
    rows = np.empty((height, 1 + width * channels), dtype=np.uint8)
    rows[:, 0] = 0
    rows[:, 1:] = image.reshape(height, width * channels)
    out = [_SIGNATURE,
           _chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, colour_type, 0, 0, 0))]
    for key, value in (texts or {}).items():
        if value is not None:
            out.append(_text_chunk(key, value))
    if dpi is not None:
        per_metre = int(dpi / 0.0254 + 0.5)
        out.append(_chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1)))
    out.append(_chunk(b"IDAT", zlib.compress(rows.data, _LEVEL)))
    out.append(_chunk(b"IEND", b""))
    return b"".join(out)
