"""The README's demo completes for every planner, from the CLI and from Python, as shown.

The start and goal of the README's ``plan`` line and of its Python snippet are read from
README.md itself, so a change of the demo (or of a planner) that stops it completing fails here;
the output the README shows under the snippet must be what the snippet prints.
"""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

from cli_helpers import invoke_ok

README = Path(__file__).resolve().parents[1] / "README.md"
PLANNERS = ("original", "neighbourhood", "rbf")


def _text() -> str:
    return README.read_text(encoding="utf-8")


def _python_snippet() -> tuple[str, str]:
    """The ``python`` block of 'The same from Python' and the ``text`` block after it."""
    section = _text().split("## The same from Python", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S)
    shown = re.search(r"```python\n.*?```.*?```text\n(.*?)```", section, re.S)
    assert code and shown, "README: the Python demo and its output block"
    return code.group(1), shown.group(1)


def _cli_poses() -> tuple[str, str, str]:
    match = re.search(r"subsymbolic plan model/ --start (\S+) --goal (\S+) --planner (\w+)",
                      _text())
    assert match, "README: the plan line of the step-by-step demo"
    return match.group(1), match.group(2), match.group(3)


def _python_poses(code: str) -> tuple[str, str]:
    inner = r"\(((?:[^()]|\([^()]*\))*)\)"  # a tuple, np.radians(...) inside allowed
    match = re.search(rf"start, goal = {inner}, {inner}", code)
    assert match, "README: the start, goal line of the Python demo"
    return match.group(1), match.group(2)


def test_cli_and_python_demos_use_the_same_task() -> None:
    start, goal, _ = _cli_poses()
    py_start, py_goal = _python_poses(_python_snippet()[0])

    def pose(text: str) -> list[float]:
        parts = [p.strip() for p in text.split(",")]
        return [float(p.replace("np.radians(", "").rstrip(")")) for p in parts]

    assert pose(start) == pose(py_start)
    assert pose(goal) == pose(py_goal)
    assert "default_rng(0)" in _python_snippet()[0]  # the CLI's default --seed 0: the same run


@pytest.mark.slow
def test_python_demo_completes_for_every_planner_and_prints_what_readme_shows() -> None:
    code, shown = _python_snippet()
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(README), "exec"), {"__name__": "readme_demo"})
    lines = out.getvalue().splitlines()
    assert [line.split()[0] for line in lines] == list(PLANNERS)
    for line in lines:
        assert line.split()[1] == "True", f"README demo incomplete: {line}"
    assert lines == shown.strip().splitlines(), "README shows other output than the demo prints"


@pytest.mark.slow
def test_cli_demo_completes_for_every_planner(tmp_path: Path) -> None:
    start, goal, _ = _cli_poses()
    data, model = tmp_path / "data.npz", tmp_path / "model"
    invoke_ok(["explore", "--arena", "lab", "--steps", "2823", "--seed", "1", "--out", str(data)])
    invoke_ok(["train", str(data), "--out", str(model)])
    for planner in PLANNERS:
        out = invoke_ok(["plan", str(model), "--start", start, "--goal", goal,
                         "--planner", planner])
        assert f"{planner}: complete" in out, out
