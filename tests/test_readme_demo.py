"""The README's demo prints what the README shows, from Python and from the CLI alike.

The start and goal of the README's ``plan`` line and of its Python snippet are read from
README.md itself. The demo is the first task the paper's experiment draws; it is not chosen for
its outcome, and these tests do not ask for one: they ask that the README shows the truth (what
the snippet prints) and that the CLI tells the same runs.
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
    start = re.search(rf"^start = {inner}", code, re.M)
    goal = re.search(rf"^goal = {inner}", code, re.M)
    assert start and goal, "README: the start and goal lines of the Python demo"
    return start.group(1), goal.group(1)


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
def test_python_demo_prints_what_readme_shows() -> None:
    code, shown = _python_snippet()
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(README), "exec"), {"__name__": "readme_demo"})
    lines = out.getvalue().splitlines()
    assert [line.split(":")[0] for line in lines] == list(PLANNERS)
    assert lines == shown.strip().splitlines(), "README shows other output than the demo prints"


def _outcome(line: str) -> tuple[str, str, str]:
    """(planner, end reason, actions) of a line of the Python demo's output."""
    m = re.match(r"(\w+): (\S+) after (\d+) actions", line)
    assert m, line
    return m.group(1), m.group(2), m.group(3)


@pytest.mark.slow
def test_cli_demo_tells_the_same_runs(tmp_path: Path) -> None:
    start, goal, _ = _cli_poses()
    data, model = tmp_path / "data.npz", tmp_path / "model"
    invoke_ok(["explore", "--arena", "lab", "--out", str(data)])
    invoke_ok(["train", str(data), "--out", str(model)])
    shown = [_outcome(line) for line in _python_snippet()[1].strip().splitlines()]
    for planner, reason, actions in shown:
        out = invoke_ok(["plan", str(model), "--start", start, "--goal", goal,
                         "--planner", planner])
        assert f"({reason}) after {actions} actions" in out, out
        assert "arrived" in out and "goal unit" in out, out
