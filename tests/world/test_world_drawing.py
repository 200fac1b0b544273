"""The world's own drawing (subsymbolic.world.drawing): no import of the report layer."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
from matplotlib.figure import Figure

from subsymbolic.world import load_arena
from subsymbolic.world.drawing import arena_figure, label_offsets, plot_arena


def test_rendering_the_env_does_not_import_the_report_layer() -> None:
    """world/ sits below report/: the env's picture must not reach up for it."""
    code = (
        "import sys\n"
        "from subsymbolic.world.env import SonarRobotEnv\n"
        "env = SonarRobotEnv('lab', render_mode='rgb_array')\n"
        "env.reset(seed=0, options={'goal': (3.5, 1.0, 0.0)})\n"
        "image = env.render()\n"
        "assert image.ndim == 3 and image.shape[2] == 3 and image.std() > 0\n"
        "print(sorted(m for m in sys.modules if m.startswith('subsymbolic.report')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_plot_arena_draws_walls_objects_tasks_and_trajectory() -> None:
    arena = load_arena("lab")
    fig = Figure()
    ax = plot_arena(
        fig.add_subplot(),
        arena,
        trajectory=np.array([[3.0, 1.0], [3.2, 1.1], [3.4, 1.0]]),
        tasks=[((3.0, 1.0, 0.0), (3.8, 1.5, 1.57))],
        robot_radius_m=0.2,
    )
    texts = sorted(t.get_text() for t in ax.texts)
    assert texts == ["G1", "S1"]
    labels = {line.get_label() for line in ax.lines}
    assert {"walls", "trajectory"} <= labels
    assert len(ax.patches) >= 2 + len(arena.objects)  # region, task area, every object
    assert ax.get_title() == "lab"
    assert len(arena_figure(arena).axes) == 1


def test_label_offsets_move_a_label_away_from_a_close_neighbour() -> None:
    directions = label_offsets(np.array([[0.0, 0.0], [0.1, 0.1]]), scale_m=0.2)
    assert directions[0] != (0.7071067811865476, 0.7071067811865475)  # not towards the other
    assert all(abs(np.hypot(*d) - 1.0) < 1e-12 for d in directions)
