"""Issue 24, cause 3: plug-in planners that misbehave are one line naming them, never a crash.

Each plug-in here is a tiny distribution written into a private ``site`` directory (an
``entry_points.txt`` and a module), put on ``sys.path`` for the test. What they do wrong: raise
at import (an ordinary exception, ``SystemExit(7)``, ``KeyboardInterrupt``, a bare
``BaseException``), raise in the factory, raise in ``plan_units`` while the agent runs, and carry
an ESC in the docstring that ``subsymbolic planners`` shows.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from fuzz_helpers import run_cli
from tally import count

from subsymbolic.errors import InputError
from subsymbolic.planning import ActionLinks, make_planner, registry

CAUSE = "3 plug-ins behind one guard"

#: module source by plug-in name; each is its own distribution ``dist_<name>``.
PLUGINS = {
    "at_import": "raise RuntimeError('boom at import')\n",
    "exits_7": "raise SystemExit(7)\n",
    "ctrl_c": "raise KeyboardInterrupt\n",
    "base_exc": "class Odd(BaseException):\n    pass\nraise Odd('odd')\n",
    "in_factory": (
        "def make(inputs):\n"
        "    '''Fails when built.'''\n"
        "    raise SystemExit('factory gave up')\n"
    ),
    "in_plan": (
        "from subsymbolic.planning import Planner\n"
        "class Bad(Planner):\n"
        "    name = 'in_plan'\n"
        "    def __init__(self, inputs):\n"
        "        super().__init__(inputs.som, inputs.links)\n"
        "    def _plan_units(self, start, goal, rng):\n"
        "        raise ZeroDivisionError('plan_units broke')\n"
        "def make(inputs):\n"
        "    '''Fails while planning.'''\n"
        "    return Bad(inputs)\n"
    ),
    "esc_doc": "def make(inputs):\n    '''Red \x1b[31mtext\x1b[0m and a bell \x07.'''\n",
}


@pytest.fixture()
def install(tmp_path: Path) -> Iterator[Callable[..., Path]]:
    """``install(*names)`` puts those plug-ins of :data:`PLUGINS` on ``sys.path`` for one test."""
    site = tmp_path / "site"

    def put(*names: str) -> Path:
        for name in names:
            info = site / f"dist_{name}-0.3.dist-info"
            info.mkdir(parents=True)
            (info / "METADATA").write_text(
                f"Metadata-Version: 2.1\nName: dist_{name}\nVersion: 0.3\n"
            )
            (info / "entry_points.txt").write_text(
                f"[subsymbolic.planners]\n{name} = plug_{name}:make\n"
            )
            (site / f"plug_{name}.py").write_text(PLUGINS[name])
        registry.clear_cache()
        return site

    sys.path.insert(0, str(site))
    try:
        yield put
    finally:
        sys.path.remove(str(site))
        for mod in [m for m in sys.modules if m.startswith("plug_")]:
            del sys.modules[mod]
        registry.clear_cache()


@pytest.mark.parametrize(
    ("name", "shown"),
    [("at_import", "RuntimeError: boom at import"), ("exits_7", "SystemExit: 7"),
     ("ctrl_c", "KeyboardInterrupt"), ("base_exc", "Odd: odd")],
)
def test_import_failures_of_every_kind_are_listed_not_fatal(
    install: Callable[..., Path], name: str, shown: str
) -> None:
    install(name, "esc_doc")
    code, out, err = run_cli(["planners"])
    assert code == 0, out + err
    assert name in out and shown in out.replace("\n", " ")
    assert "Traceback" not in out + err
    count(CAUSE)


def test_descriptions_are_escaped(install: Callable[..., Path]) -> None:
    install("esc_doc")
    code, out, err = run_cli(["planners"])
    assert code == 0, out + err
    assert "\x1b" not in out and "\x07" not in out
    assert "\\x1b[31mtext" in out.replace("\n", "")
    count(CAUSE)


def test_a_failing_factory_is_one_line_naming_the_distribution(
    install: Callable[..., Path], tiny_model_dir: Path
) -> None:
    install("in_factory")
    links = ActionLinks.from_units([0], [0], [1], n_units=4)
    with pytest.raises(InputError, match=r"'in_factory' \(plug-in dist_in_factory 0\.3"):
        make_planner("in_factory", object(), links)  # type: ignore[arg-type]
    code, out, err = run_cli(
        ["plan", str(tiny_model_dir), "--goal", "3.0,1.0,0", "--start", "1,1,0",
         "--planner", "in_factory"]
    )
    assert code == 2, out + err
    line = err.strip()
    assert "\n" not in line and "dist_in_factory 0.3" in line and "factory gave up" in line
    count(CAUSE)


def test_a_planner_failing_while_planning_is_one_line(
    install: Callable[..., Path], tiny_model_dir: Path
) -> None:
    install("in_plan")
    code, out, err = run_cli(
        ["plan", str(tiny_model_dir), "--goal", "3.0,1.0,0", "--start", "1,1,0",
         "--planner", "in_plan"]
    )
    assert code == 2, out + err
    line = err.strip()
    assert "\n" not in line and "Traceback" not in line, line
    assert "'in_plan'" in line and "dist_in_plan" in line and "plan_units broke" in line
    count(CAUSE)
