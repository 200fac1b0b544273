"""Issue 24, cause 10: memory before refusal, and memory of a large CSV log.

* a small ``dataset.npz`` whose headers declare arrays of shapes that disagree (``after``
  longer than ``before``, a zip bomb of zeros) is refused from the headers, before the member
  is decompressed: the peak stays far below the declared size;
* ``import-log`` streams the CSV: its peak is bounded by a small multiple of the dataset it
  makes, not by the file held as text and as lists of Python floats.
"""

from __future__ import annotations

import io
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fuzz_helpers import npy_header, zip_bomb
from tally import count

from subsymbolic.errors import InputError
from subsymbolic.experience import Experience
from subsymbolic.exploration import explore_arena

CAUSE = "10 memory bounded before refusal"


def _peak(call: object) -> tuple[int, BaseException | None]:
    tracemalloc.start()
    error: BaseException | None = None
    try:
        call()  # type: ignore[operator]
    except BaseException as e:  # the refusal is checked by the caller
        error = e
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak, error


def test_a_zip_bomb_with_mismatched_shapes_is_refused_from_its_headers(tmp_path: Path) -> None:
    good = tmp_path / "good.npz"
    explore_arena("lab", 50, seed=1).save(good)
    with zipfile.ZipFile(good) as zf:
        members = {i.filename: zf.read(i) for i in zf.infolist() if i.filename != "after.npy"}
    n_rows = 2_000_000  # 'after' declares 2e6 x 16 float64 = 256 MB; 'before' has 50 rows
    bomb = zip_bomb("after.npy", npy_header((n_rows, 16)), n_rows * 16 * 8, members)
    path = tmp_path / "bomb.npz"
    path.write_bytes(bomb)
    assert path.stat().st_size < 2 << 20
    peak, error = _peak(lambda: Experience.load(path))
    assert isinstance(error, InputError), error
    assert "after" in str(error) and "shape" in str(error)
    assert peak < 32 << 20, f"peak {peak / 1e6:.0f} MB before the refusal"
    count(CAUSE)


@pytest.mark.parametrize("rows", [8000])
def test_a_csv_log_is_read_as_a_stream(tmp_path: Path, rows: int) -> None:
    rng = np.random.default_rng(0)
    ranges = rng.uniform(0.1, 3.0, size=(rows, 16))
    buf = io.StringIO()
    buf.write(",".join([*(f"r{i}" for i in range(16)), "action"]) + "\n")
    for i in range(rows):
        buf.write(",".join(f"{v:.4f}" for v in ranges[i]) + f",{i % 4}\n")
    log = tmp_path / "log.csv"
    log.write_text(buf.getvalue(), encoding="utf-8")
    made: list[Experience] = []
    peak, error = _peak(lambda: made.append(Experience.from_csv(log)))
    assert error is None, error
    (experience,) = made
    out = sum(getattr(experience, k).nbytes for k in
              ("before", "after", "action", "pose_before", "pose_after", "reset", "duration_s"))
    assert experience.n_samples == rows - 1
    assert peak < 3 * out, f"peak {peak / 1e6:.1f} MB for a {out / 1e6:.1f} MB dataset"
    count(CAUSE)
