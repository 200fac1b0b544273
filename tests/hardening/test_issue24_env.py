"""Issue 24, cause 4: Gymnasium environments and their arguments.

``--env-arg`` values are checked against Gymnasium's own keywords and the environment's
constructor before it is made (a render mode that opens a window, a negative step limit, a
non-finite number, a boolean parameter given a number, an argument the constructor does not
take); a library's warnings reach the terminal as escaped ``warning:`` lines; counts and goals
are bounded (``--episodes 10**30``, ``--goal 1e308,...``).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from fuzz_helpers import run_cli
from tally import count

CAUSE = "4 environments and their arguments"


def _lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.strip()]


def _one_line(argv: list[str], *fragments: str) -> str:
    code, out, err = run_cli(argv)
    assert code == 2, (argv, code, out[-400:], err[-400:])
    lines = [line for line in _lines(err) if not line.startswith("warning: ")]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert "\x1b" not in err
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def cart_model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("issue24_env")
    code, _out, err = run_cli(["explore", "--env", "CartPole-v1", "--steps", "300", "--out",
                              str(root / "cp.npz")])
    assert code == 0, err
    sets = [a for k in ("som.rows=4", "som.cols=4", "rbf.hidden_forward=10",
                        "rbf.hidden_backward=10", "rbf.hidden_left=10", "rbf.hidden_right=10")
            for a in ("--set", k)]
    code, _out, err = run_cli(["train", str(root / "cp.npz"), "--out", str(root / "m"), *sets])
    assert code == 0, err
    return root / "m"


@pytest.mark.parametrize(
    "arg",
    ["render_mode=human", "max_episode_steps=-1", "max_episode_steps=0",
     "sutton_barto_reward=nan", "sutton_barto_reward=3", "no_such_argument=1"],
)
def test_env_args_are_checked_before_the_environment_is_made(tmp_path: Path, arg: str) -> None:
    _one_line(["explore", "--env", "CartPole-v1", "--env-arg", arg, "--steps", "5", "--out",
               str(tmp_path / "e.npz")], "--env-arg", arg.split("=")[0])
    assert not (tmp_path / "e.npz").exists()
    count(CAUSE)


@pytest.mark.parametrize("env", ["Taxi-v3", "CartPole-v9"])
def test_library_warnings_and_errors_are_escaped_lines(tmp_path: Path, env: str) -> None:
    # in a process of its own: pytest would catch the warnings before they are shown
    done = subprocess.run(
        [sys.executable, "-m", "subsymbolic", "explore", "--env", env, "--steps", "5", "--out",
         str(tmp_path / "e.npz")],
        capture_output=True, text=True, timeout=120,
    )
    code, out, err = done.returncode, done.stdout, done.stderr
    assert code in (0, 2) and "\x1b" not in err + out and "Traceback" not in err, err
    assert all(line.startswith(("warning: ", "error: ")) for line in _lines(err)), err
    count(CAUSE)


def test_episodes_are_bounded(tmp_path: Path) -> None:
    # refused before anything is loaded (the model need not even exist)
    _one_line(["plan", str(tmp_path / "model"), "--env", "CartPole-v1", "--goal", "0,0,0,0",
               "--episodes", str(10**30)], "--episodes")
    count(CAUSE)


def test_a_goal_beyond_every_reading_is_refused(cart_model: Path) -> None:
    _one_line(["plan", str(cart_model), "--env", "CartPole-v1", "--goal", "1e308,0,0,0",
               "--episodes", "2"], "--goal")
    count(CAUSE)
