"""Screenshot a run directory's report.html in headless Chromium (a development check, not CI).

Usage::

    python tools/screenshot_report.py runs/paper [--out shots/] [--width 1280] [--height 9000]

Writes ``<out>/report.png`` (the page at ``--width`` x ``--height`` CSS pixels: set the height
to about the page's length to see it all) and, with ``--figures``, one screenshot per figure
PNG as the browser shows it, then prints the files written. Look at them with an image viewer.

Chromium is the Debian ``chromium`` package (``apt-get install chromium``). It runs with a new,
empty profile in a temporary directory and with everything that would reach the network or
update itself turned off (``--disable-background-networking``, ``--disable-component-update``,
``--disable-sync``, ``--disable-quic``, no first-run page), headless, without a sandbox (a
container runs it as root) and without a GPU. The report is self-contained, so the page needs
nothing outside the run directory.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

FLAGS: tuple[str, ...] = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)


def find_chromium() -> str | None:
    """The Chromium executable on ``PATH``, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def screenshot(
    browser: str, page: Path, out: Path, width: int, height: int, timeout_s: float = 120.0
) -> Path:
    """Render ``page`` (a local file) into the PNG ``out``; return ``out``."""
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="chromium_profile_") as profile:
        command = [
            browser,
            *FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={width},{height}",
            f"--screenshot={out.resolve()}",
            page.resolve().as_uri(),
        ]
        proc = subprocess.run(command, capture_output=True, text=True, timeout=timeout_s,
                              check=False)
    if proc.returncode != 0 or not out.exists():
        tail = "\n".join((proc.stdout + proc.stderr).splitlines()[-10:])
        raise RuntimeError(f"chromium failed on {page} (exit {proc.returncode}):\n{tail}")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path, help="a run directory with report.html")
    parser.add_argument("--out", type=Path, default=None,
                        help="folder for the screenshots (default: RUN_DIR/screenshots)")
    parser.add_argument("--width", type=int, default=1280, help="window width, CSS pixels")
    parser.add_argument("--height", type=int, default=9000, help="window height, CSS pixels")
    parser.add_argument("--figures", action="store_true",
                        help="also screenshot every figure PNG as the browser shows it")
    args = parser.parse_args(argv)
    page = args.run_dir / "report.html"
    if not page.is_file():
        print(f"error: {page}: no report here; run `subsymbolic report {args.run_dir}` first",
              file=sys.stderr)
        return 2
    browser = find_chromium()
    if browser is None:
        print("error: chromium not found; install it with `apt-get install chromium`",
              file=sys.stderr)
        return 2
    out = args.out or args.run_dir / "screenshots"
    written = [screenshot(browser, page, out / "report.png", args.width, args.height)]
    if args.figures:
        for figure in sorted((args.run_dir / "figures").glob("*.png")):
            written.append(screenshot(browser, figure, out / f"figure_{figure.name}",
                                      args.width, 1000))
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
