"""The shortest path over an environment's true state, where the environment exposes one.

Minigrid exposes its true state: the grid (``unwrapped.grid``), the agent's cell
(``agent_pos``) and heading (``agent_dir``, 0 east, 1 south, 2 west, 3 north). Its motion is
deterministic: ``left``/``right`` turn in place, ``forward`` enters the cell ahead when it is
empty or can be overlapped (floor, an open door, the goal, lava), and entering the goal ends the
episode with a positive reward. :func:`minigrid_shortest_path` is a breadth-first search over
``(x, y, heading)`` with the used actions; its length is the optimal episode length SPL needs
(Anderson et al. 2018). Lava is left out (entering it ends the episode without the goal); closed
doors, keys and boxes block (the planners' actions are only turning and moving).

Environments without a discrete true state -- MountainCar's and Acrobot's continuous physics, the
sonar robot's continuous pose under noisy motion -- have no oracle here
(:func:`oracle_reason` says why); nothing is faked for them.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from subsymbolic.gym.spec import SONAR_ENV_ID, GymEnv

__all__ = [
    "HEADINGS",
    "cell_kind",
    "has_oracle",
    "minigrid_goal_cell",
    "minigrid_shortest_path",
    "oracle_reason",
]

#: Minigrid's heading vectors (its ``DIR_TO_VEC``): 0 east, 1 south, 2 west, 3 north.
HEADINGS = ((1, 0), (0, 1), (-1, 0), (0, -1))
_MOVES = ("left", "right", "forward")


def _is_minigrid(base: Any) -> bool:
    return all(hasattr(base, a) for a in ("grid", "agent_pos", "agent_dir", "gen_obs"))


def oracle_reason(genv: GymEnv) -> str | None:
    """``None`` where :func:`minigrid_shortest_path` applies, else why there is no oracle."""
    base = genv.unwrapped
    if _is_minigrid(base):
        if not any(name in _MOVES for name in genv.action_names):
            return "none of the used actions moves the agent"
        return None
    if genv.spec.env_id == SONAR_ENV_ID:
        return ("no oracle: the sonar robot's pose is continuous and its motion noisy, so no "
                "shortest action sequence is known")
    return (f"no oracle: {genv.spec.env_id} exposes no discrete true state to search "
            "(continuous physics)")


def has_oracle(genv: GymEnv) -> bool:
    """Whether the environment has a shortest-path oracle."""
    return oracle_reason(genv) is None


def cell_kind(grid: Any, x: int, y: int) -> str:
    """What the agent meets entering cell ``(x, y)`` of a Minigrid grid: ``"free"`` (empty or
    overlappable), ``"goal"``, ``"lava"`` or ``"wall"`` (also off the grid, and what blocks)."""
    if not (0 <= x < grid.width and 0 <= y < grid.height):
        return "wall"
    cell = grid.get(x, y)
    if cell is None:
        return "free"
    kind = str(cell.type)
    if kind in ("goal", "lava"):
        return kind
    return "free" if cell.can_overlap() else "wall"


def minigrid_goal_cell(base: Any) -> tuple[int, int] | None:
    """The cell of the (first) goal tile of a Minigrid layout, or ``None``."""
    grid = base.grid
    for y in range(grid.height):
        for x in range(grid.width):
            cell = grid.get(x, y)
            if cell is not None and cell.type == "goal":
                return x, y
    return None


def minigrid_shortest_path(genv: GymEnv) -> list[int] | None:
    """The fewest used actions (dataset ids) that take Minigrid's agent from its current true
    state into a goal tile; ``[]`` when it is in one, ``None`` when no path exists.

    Examples
    --------
    >>> from subsymbolic.gym.spec import EnvSpec
    >>> env = EnvSpec("MiniGrid-Empty-5x5-v0", wrappers=("minigrid.wrappers:ImgObsWrapper",),
    ...               actions=(0, 1, 2)).make()
    >>> _ = env.reset(0)
    >>> [env.action_names[a] for a in minigrid_shortest_path(env)]
    ['forward', 'forward', 'right', 'forward', 'forward']
    >>> env.close()
    """
    base = genv.unwrapped
    grid = base.grid
    ids = {name: i for i, name in enumerate(genv.action_names) if name in _MOVES}
    x0, y0 = (int(v) for v in np.asarray(base.agent_pos).reshape(-1)[:2])
    start = (x0, y0, int(base.agent_dir))
    if cell_kind(grid, x0, y0) == "goal":
        return []
    previous: dict[tuple[int, int, int], tuple[tuple[int, int, int], int] | None] = {start: None}
    queue = deque([start])
    while queue:
        state = queue.popleft()
        x, y, d = state
        for name, action in ids.items():
            if name == "left":
                nxt = (x, y, (d - 1) % 4)
            elif name == "right":
                nxt = (x, y, (d + 1) % 4)
            else:
                fx, fy = x + HEADINGS[d][0], y + HEADINGS[d][1]
                kind = cell_kind(grid, fx, fy)
                if kind in ("wall", "lava"):
                    continue
                nxt = (fx, fy, d)
                if kind == "goal":
                    path = [action]
                    back = previous[state]
                    while back is not None:
                        state, a = back
                        path.append(a)
                        back = previous[state]
                    return path[::-1]
            if nxt not in previous:
                previous[nxt] = (state, action)
                queue.append(nxt)
    return None
