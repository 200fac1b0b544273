"""``--help`` and ``--version`` load none of the heavy libraries (issue 23: help in <= 0.5 s).

Not timed (``benchmarks/bench_help.py`` measures the latency): each check runs in a fresh
interpreter and reads ``sys.modules`` after the command line has answered.
"""

from __future__ import annotations

import json
import subprocess
import sys

#: Loaded by a command when it runs, never by its help: each costs 0.1-1 s to import.
HEAVY = ("numpy", "numba", "scipy", "matplotlib", "pydantic", "gymnasium")

_EVERY_HELP = """
import contextlib, io, json, sys
import typer.main
from subsymbolic.cli import app

def walk(command, path):
    yield path
    for name, sub in sorted(getattr(command, "commands", {}).items()):
        yield from walk(sub, [*path, name])

root = typer.main.get_command(app)
shown = {}
for args in [["--version"], *([*path, "--help"] for path in walk(root, []))]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        try:
            code = root.main(args, prog_name="subsymbolic", standalone_mode=False)
        except SystemExit as e:
            code = e.code
    shown[" ".join(args)] = [code or 0, len(out.getvalue())]
print(json.dumps({"shown": shown, "heavy": sorted(m for m in HEAVY if m in sys.modules)}))
"""


def _run(code: str) -> dict[str, object]:
    out = subprocess.run(
        [sys.executable, "-c", f"HEAVY = {HEAVY!r}\n{code}"],
        capture_output=True, text=True, check=True,
    )
    return json.loads(out.stdout.splitlines()[-1])


def test_importing_the_command_line_loads_no_heavy_library() -> None:
    result = _run(
        "import json, sys, subsymbolic.cli\n"
        "print(json.dumps({'heavy': sorted(m for m in HEAVY if m in sys.modules)}))"
    )
    assert result["heavy"] == []


def test_every_help_and_the_version_load_no_heavy_library() -> None:
    result = _run(_EVERY_HELP)
    shown = result["shown"]
    assert isinstance(shown, dict)
    assert {"--version", "--help", "plan --help", "rbf sweep --help", "reproduce --help"} <= set(
        shown
    )
    for args, (code, chars) in shown.items():
        assert code == 0, args
        assert chars > 0, f"{args} printed nothing"
    assert result["heavy"] == []


def test_the_package_import_is_light_and_keeps_its_names() -> None:
    result = _run(
        "import json, sys, subsymbolic\n"
        "heavy = sorted(m for m in HEAVY if m in sys.modules)\n"
        "names = [n for n in subsymbolic.__all__ if getattr(subsymbolic, n, None) is None]\n"
        "print(json.dumps({'heavy': heavy, 'missing': names}))"
    )
    assert result["heavy"] == []
    assert result["missing"] == []
