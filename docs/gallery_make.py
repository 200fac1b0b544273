"""Remake the figure gallery's images in ``docs/_static/gallery/`` from a quick run.

Runs ``subsymbolic reproduce --quick`` and ``subsymbolic arena show lab`` in a temporary
directory, then stores the figures that ``docs/gallery.md`` shows as 256-colour PNGs of at most
150 KB each (scaled down where the palette alone is not enough), so the repository holds no large
binaries and the documentation build itself runs nothing. Run it after a change to a figure::

    python docs/gallery_make.py            # about 20-30 s on 2 cores
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image

#: The largest file the gallery keeps, in bytes.
MAX_BYTES = 150_000
#: Gallery name -> the figure of the quick run (relative to the run directory) it is made from.
FIGURES: dict[str, str] = {
    "arena.png": "arena.png",
    "tasks.png": "run/figures/tasks.png",
    "map.png": "run/figures/map.png",
    "fig6_rbf_sweep.png": "run/figures/fig6_rbf_sweep.png",
    "fig7_rbf_training.png": "run/figures/fig7_rbf_training.png",
    "fig8_failure.png": "run/figures/fig8_failure.png",
    "fig9_actions.png": "run/figures/fig9_actions.png",
    "diagnostics.png": "run/figures/diagnostics.png",
    "run_t1_rbf.png": "run/figures/run_t1_rbf.png",
}


def make_runs(work: Path) -> None:
    """Write the quick run to ``work/run`` and the lab arena's picture to ``work/arena.png``."""
    cli = [sys.executable, "-m", "subsymbolic"]
    subprocess.run([*cli, "reproduce", "--quick", "--out", str(work / "run")], check=True)
    subprocess.run([*cli, "arena", "show", "lab", "--out", str(work / "arena.png")], check=True)


def shrink(source: Path, target: Path, max_bytes: int = MAX_BYTES) -> int:
    """Save ``source`` as a palette PNG of at most ``max_bytes`` at ``target``; return its size.

    The image is quantised to 256 colours (matplotlib's figures use few) and, while still too
    large, scaled down by a tenth at a time.
    """
    image = Image.open(source).convert("RGB")
    while True:
        image.quantize(256, method=Image.Quantize.MEDIANCUT).save(target, optimize=True)
        size = target.stat().st_size
        if size <= max_bytes:
            return size
        smaller = (int(image.width * 0.9), int(image.height * 0.9))
        image = image.resize(smaller, Image.Resampling.LANCZOS)


def main(argv: list[str] | None = None) -> None:
    """Make the quick run and store the gallery's images."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_out = Path(__file__).resolve().parent / "_static" / "gallery"
    parser.add_argument("--out", type=Path, default=default_out, help="gallery image folder")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="gallery-"))
    try:
        make_runs(work)
        for name, source in FIGURES.items():
            size = shrink(work / source, args.out / name)
            print(f"{args.out / name}: {size / 1000:.0f} KB")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
