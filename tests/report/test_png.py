"""The PNG encoder of rendered figures: exact pixels, text chunks, resolution, bad input."""

from __future__ import annotations

import io
import zlib

import numpy as np
import pytest
from PIL import Image

from subsymbolic.report.png import encode_png


def _read(data: bytes) -> Image.Image:
    image = Image.open(io.BytesIO(data))
    image.load()
    return image


@pytest.mark.parametrize("channels, mode", [(3, "RGB"), (4, "RGBA")])
def test_pixels_come_back_exactly(channels: int, mode: str) -> None:
    rng = np.random.default_rng(7)
    pixels = rng.integers(0, 256, size=(37, 53, channels), dtype=np.uint8)
    image = _read(encode_png(pixels))
    assert image.mode == mode and image.size == (53, 37)
    assert np.array_equal(np.asarray(image), pixels)


def test_a_view_of_a_larger_array_is_encoded_as_its_pixels() -> None:
    rgba = np.zeros((4, 5, 4), dtype=np.uint8)
    rgba[..., 0] = np.arange(5)
    rgba[..., 3] = 255
    rgb = rgba[:, :, :3]  # not contiguous
    assert np.array_equal(np.asarray(_read(encode_png(rgb))), rgb)


def test_text_chunks_and_resolution_are_recorded() -> None:
    data = encode_png(np.zeros((2, 2, 3), dtype=np.uint8),
                      {"Software": "x", "key": "0123abcd", "skipped": None, "name": "Größe √"},
                      dpi=150)
    image = _read(data)
    assert image.text == {"Software": "x", "key": "0123abcd", "name": "Größe √"}
    assert image.info["dpi"][0] == pytest.approx(150, abs=0.05)  # stored per metre, rounded
    # the text chunks come before the image data (a reader of the head finds them)
    assert data.index(b"0123abcd") < data.index(b"IDAT")


def test_every_chunk_has_a_valid_checksum() -> None:
    data = encode_png(np.full((3, 4, 3), 200, dtype=np.uint8), {"a": "b"}, dpi=72)
    pos, kinds = 8, []
    while pos < len(data):
        length = int.from_bytes(data[pos:pos + 4], "big")
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        crc = int.from_bytes(data[pos + 8 + length:pos + 12 + length], "big")
        assert zlib.crc32(kind + body) & 0xFFFFFFFF == crc
        kinds.append(kind)
        pos += 12 + length
    assert kinds == [b"IHDR", b"tEXt", b"pHYs", b"IDAT", b"IEND"]


@pytest.mark.parametrize("bad", [np.zeros((2, 2), dtype=np.uint8),
                                 np.zeros((2, 2, 2), dtype=np.uint8),
                                 np.zeros((2, 2, 3), dtype=np.float64),
                                 np.zeros((0, 2, 3), dtype=np.uint8)])
def test_what_is_not_an_image_is_refused(bad: np.ndarray) -> None:
    with pytest.raises(ValueError):
        encode_png(bad)
