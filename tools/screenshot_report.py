"""Screenshot a run directory's report.html in headless Chromium (a development check, not CI).

Usage::

    python tools/screenshot_report.py runs/paper [--out shots/] [--width 1280] [--height N]

Writes ``<out>/report.png``: the whole page at ``--width`` CSS pixels, as tall as the page is
(measured in the browser, through the DevTools protocol on a pipe: :func:`page_height`), or
``--height`` pixels where given; with ``--figures``, one screenshot per figure PNG as the
browser shows it; then prints the files written and the page's height. Look at them with an
image viewer.

Chromium is the Debian ``chromium`` package (``apt-get install chromium``). It runs with a new,
empty profile in a temporary directory and with everything that would reach the network or
update itself turned off (``--disable-background-networking``, ``--disable-component-update``,
``--disable-sync``, ``--disable-quic``, no first-run page), headless, without a sandbox (a
container runs it as root) and without a GPU. The report is self-contained, so the page needs
nothing outside the run directory.
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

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


class _DevTools:
    """Chromium driven through the DevTools protocol on a pipe (``--remote-debugging-pipe``:
    it reads commands from its fd 3 and writes answers to its fd 4, each JSON message ending in
    a NUL byte), one page target, no network and no websocket."""

    def __init__(self, browser: str, profile: str, width: int, timeout_s: float) -> None:
        to_chrome_r, self._to_chrome = os.pipe()
        self._from_chrome, from_chrome_w = os.pipe()

        def fds() -> None:  # in the child: its fds 3 and 4 are the pipes' ends
            import fcntl

            # first out of the way (a pipe's end may itself be fd 3 or 4), then into place
            ends = [fcntl.fcntl(fd, fcntl.F_DUPFD, 10) for fd in (to_chrome_r, from_chrome_w)]
            os.dup2(ends[0], 3)
            os.dup2(ends[1], 4)

        self.proc = subprocess.Popen(
            [browser, *FLAGS, f"--user-data-dir={profile}", "--remote-debugging-pipe",
             f"--window-size={width},1000", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            pass_fds=(3, 4), preexec_fn=fds)
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self._buffer = b""
        self._next_id = 0
        self.timeout_s = timeout_s
        self.session: str | None = None

    def _read_message(self) -> dict[str, Any]:
        import select

        while b"\0" not in self._buffer:
            ready, _, _ = select.select([self._from_chrome], [], [], self.timeout_s)
            if not ready:
                raise RuntimeError(f"chromium did not answer within {self.timeout_s:g} s")
            chunk = os.read(self._from_chrome, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed the DevTools pipe")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return dict(json.loads(message))

    def send(self, method: str, params: dict[str, Any] | None = None, *,
             session: bool = True) -> dict[str, Any]:
        """Send a command and wait for its answer (events meanwhile are dropped)."""
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method,
                                   "params": params or {}}
        if session and self.session is not None:
            message["sessionId"] = self.session
        os.write(self._to_chrome, json.dumps(message).encode() + b"\0")
        while True:
            answer = self._read_message()
            if answer.get("id") == self._next_id:
                if "error" in answer:
                    raise RuntimeError(f"chromium: {method}: {answer['error']}")
                return dict(answer.get("result", {}))

    def wait_for(self, event: str) -> None:
        """Wait for ``event`` of the page's session."""
        while True:
            message = self._read_message()
            if message.get("method") == event and message.get("sessionId") == self.session:
                return

    def open(self, url: str, width: int) -> None:
        """Open ``url`` in a new page ``width`` CSS pixels wide; return once it has loaded."""
        target = self.send("Target.createTarget", {"url": "about:blank"}, session=False)
        attached = self.send("Target.attachToTarget",
                             {"targetId": target["targetId"], "flatten": True}, session=False)
        self.session = str(attached["sessionId"])
        self.send("Emulation.setDeviceMetricsOverride",
                  {"width": width, "height": 1000, "deviceScaleFactor": 1, "mobile": False})
        self.send("Page.enable")
        self.send("Page.navigate", {"url": url})
        self.wait_for("Page.loadEventFired")

    def close(self) -> None:
        """Close the browser (and the pipes)."""
        try:
            self.send("Browser.close", session=False)
        except (RuntimeError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._to_chrome)
        os.close(self._from_chrome)


_HEIGHT_JS = ("Math.ceil(Math.max(document.documentElement.scrollHeight, "
              "document.body ? document.body.scrollHeight : 0))")


def page_height(browser: str, page: Path, width: int, timeout_s: float = 120.0) -> int:
    """The height of ``page`` laid out ``width`` CSS pixels wide, as the browser measures it."""
    with tempfile.TemporaryDirectory(prefix="chromium_profile_") as profile:
        tools = _DevTools(browser, profile, width, timeout_s)
        try:
            tools.open(page.resolve().as_uri(), width)
            value = tools.send("Runtime.evaluate",
                               {"expression": _HEIGHT_JS, "returnByValue": True})
        finally:
            tools.close()
    return int(value["result"]["value"])


def full_page_screenshot(browser: str, page: Path, out: Path, width: int,
                         height: int | None = None, timeout_s: float = 120.0) -> tuple[Path, int]:
    """Render the whole of ``page`` (or its top ``height`` CSS pixels) ``width`` pixels wide
    into the PNG ``out``; return ``out`` and the height drawn."""
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="chromium_profile_") as profile:
        tools = _DevTools(browser, profile, width, timeout_s)
        try:
            tools.open(page.resolve().as_uri(), width)
            if height is None:
                value = tools.send("Runtime.evaluate",
                                   {"expression": _HEIGHT_JS, "returnByValue": True})
                height = int(value["result"]["value"])
            shot = tools.send("Page.captureScreenshot", {
                "format": "png", "captureBeyondViewport": True,
                "clip": {"x": 0, "y": 0, "width": width, "height": height, "scale": 1}})
        finally:
            tools.close()
    out.write_bytes(base64.b64decode(shot["data"]))
    return out, height


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path, help="a run directory with report.html")
    parser.add_argument("--out", type=Path, default=None,
                        help="folder for the screenshots (default: RUN_DIR/screenshots)")
    parser.add_argument("--width", type=int, default=1280, help="window width, CSS pixels")
    parser.add_argument("--height", type=int, default=None,
                        help="height of the page shot, CSS pixels (default: the page's own)")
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
    shot, height = full_page_screenshot(browser, page, out / "report.png", args.width,
                                        args.height)
    print(f"page: {args.width} x {height} CSS pixels")
    written = [shot]
    if args.figures:
        for figure in sorted((args.run_dir / "figures").glob("*.png")):
            written.append(screenshot(browser, figure, out / f"figure_{figure.name}",
                                      args.width, 1000))
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
