"""The closed loop of the application phase: perceive, plan, execute the first action, repeat.

The paper (section 4.1, "Experimental Method"): the robot is first placed at the goal to obtain the
goal perception, then lifted to the start; it plans from its current perception to the goal
perception, executes the first motor action of the plan, and plans again, until its perception falls
in the goal's map unit (complete) or it cannot plan or 5 minutes have passed (incomplete).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, fields
from enum import StrEnum
from typing import Any

import numpy as np

from subsymbolic.actions import N_ACTIONS
from subsymbolic.angles import heading_difference_deg
from subsymbolic.errors import InputError
from subsymbolic.model import Model
from subsymbolic.planning.planners import Plan, Planner
from subsymbolic.plugins import foreign_origin, plugin_guard
from subsymbolic.protocols import PerceptionMap, RobotWorld


class EndReason(StrEnum):
    """Why a run ended (the one owner: the results store and the report take it from here).

    The members are strings (the values stored in the results store's ``reason`` column), in
    the report's table order.

    Examples
    --------
    >>> [str(r) for r in EndReason]
    ['goal', 'no-plan', 'timeout']
    >>> EndReason("no-plan") is EndReason.NO_PLAN, EndReason.GOAL == "goal"
    (True, True)
    """

    #: The perception reached the goal's map unit (a complete run).
    GOAL = "goal"
    #: The planner found no plan.
    NO_PLAN = "no-plan"
    #: The time limit passed first.
    TIMEOUT = "timeout"


#: The kinds of value a run field holds (``field(metadata={"kind": ...})`` of :class:`RunRecord`):
#: the results store's SQL columns and the export's column types are derived from them.
FIELD_KINDS: tuple[str, ...] = ("str", "bool", "int", "float", "int_list", "trajectory")


def _meta(kind: str, *, optional: bool = False) -> dict[str, Any]:
    """The metadata of a :class:`RunRecord` field of ``kind``; ``optional`` marks a field that
    runs recorded later (a stored run may lack it: a nullable column of the results store)."""
    if kind not in FIELD_KINDS:  # pragma: no cover - a programming error, caught at import
        raise ValueError(f"unknown field kind {kind!r}")
    return {"kind": kind, "optional": optional}


@dataclass
class RunRecord:
    """What one run of one planner on one task did: the one run schema.

    Every field's ``metadata["kind"]`` (one of :data:`FIELD_KINDS`) is what the results store's
    columns, its validation and the CSV/Parquet exports derive from
    (:mod:`subsymbolic.experiment.schema`); ``metadata["optional"]`` marks a field that stores
    made before runs recorded it may lack.

    ``complete`` is true when the robot's perception reached the goal's map unit. ``reason`` is
    an :class:`EndReason` value. ``final_distance_m`` and ``final_heading_error_deg`` compare the
    true final pose with the goal pose: a complete run that ends far from the goal pose reached a
    perceptually aliased place.

    The guess counts (one plan per executed action; the last plan of a no-plan run is ``None``):

    ``guesses``
        Executed actions whose own link was a guess (a neighbourhood path that did not start at
        the robot's unit, or a guessed RBF link leaving it).
    ``guess_plans``
        Executed actions whose plan used a guess anywhere (so ``guesses <= guess_plans``).
    ``missing_paths``
        Plans made when the observed links held no path between the exact units (the planner
        had to guess, or gave up).
    ``link_predictions``, ``link_matches``
        Executed actions, and those after which the robot's perception fell on the unit the
        plan's first link leads to (link reliability); ``guess_link_matches`` counts the
        matches among the ``guesses``.
    ``units``
        The best matching unit of every perception, one per pose of ``trajectory``.
    """

    planner: str = field(metadata=_meta("str"))
    complete: bool = field(metadata=_meta("bool"))
    reason: str = field(metadata=_meta("str"))
    actions: int = field(metadata=_meta("int"))
    sim_time_s: float = field(metadata=_meta("float"))
    final_distance_m: float = field(metadata=_meta("float"))
    final_heading_error_deg: float = field(metadata=_meta("float"))
    guesses: int = field(metadata=_meta("int"))
    plans: int = field(metadata=_meta("int"))
    max_radius: int = field(metadata=_meta("int"))
    goal_unit: int = field(metadata=_meta("int", optional=True))
    start_unit: int = field(metadata=_meta("int", optional=True))
    wall_s: float = field(default=0.0, metadata=_meta("float"))
    trajectory: list[list[float]] = field(default_factory=list, metadata=_meta("trajectory"))
    actions_taken: list[int] = field(default_factory=list, metadata=_meta("int_list"))
    radii: list[int] = field(default_factory=list, metadata=_meta("int_list"))
    reflexes: int = field(default=0, metadata=_meta("int", optional=True))
    guess_plans: int = field(default=0, metadata=_meta("int", optional=True))
    missing_paths: int = field(default=0, metadata=_meta("int", optional=True))
    link_predictions: int = field(default=0, metadata=_meta("int", optional=True))
    link_matches: int = field(default=0, metadata=_meta("int", optional=True))
    guess_link_matches: int = field(default=0, metadata=_meta("int", optional=True))
    units: list[int] = field(default_factory=list, metadata=_meta("int_list", optional=True))

    def to_dict(self) -> dict[str, Any]:
        """A plain JSON-able dict (the results store's row).

        The same dict as :func:`dataclasses.asdict` gives, made without its recursive deep
        copy: the list fields are copied (the trajectory's poses too), so changing the dict
        leaves the record as it was.

        Examples
        --------
        >>> record = RunRecord("rbf", True, "goal", 1, 2.5, 0.1, 3.0, 0, 1, 0, 7, 4,
        ...                    trajectory=[[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]], actions_taken=[0])
        >>> record.to_dict() == asdict(record)
        True
        """
        out = {name: getattr(self, name) for name in _FIELD_NAMES}
        for name in _LIST_FIELD_NAMES:
            value = out[name]
            if type(value) is not list:
                return asdict(self)  # not a plain list: leave it to asdict
            if name == "trajectory":
                if not all(type(p) is list for p in value):
                    return asdict(self)
                out[name] = [p.copy() for p in value]
            else:
                out[name] = value.copy()
        return out


#: :class:`RunRecord`'s field names, in order, and those of its list fields.
_FIELD_NAMES: tuple[str, ...] = tuple(f.name for f in fields(RunRecord))
_LIST_FIELD_NAMES: tuple[str, ...] = tuple(
    f.name for f in fields(RunRecord) if f.metadata["kind"] in ("int_list", "trajectory")
)


def run_task(
    world: RobotWorld,
    model: Model,
    planner: str | Planner,
    start_pose: Sequence[float],
    goal_pose: Sequence[float],
    rng: np.random.Generator,
    *,
    time_limit_s: float | None = None,
) -> RunRecord:
    """Run one task with a trained model, under the model's configuration (its time limit).

    Parameters
    ----------
    world
        The robot's world (e.g. ``model.world()``).
    model
        The trained model: its map tells when the goal unit is reached.
    planner
        A planner's name (``"rbf"``; any name :func:`subsymbolic.plugins.planner_names` lists)
        or a :class:`~subsymbolic.planning.planners.Planner`.
    start_pose, goal_pose
        ``(x_m, y_m, heading_rad)``.
    rng
        The run's Generator.
    time_limit_s
        Simulated seconds allowed; default the configuration's ``experiment.time_limit_s``
        (the paper's 5 minutes).

    Returns
    -------
    RunRecord

    Raises
    ------
    InputError
        The model's actions are not the sonar robot's four (a Gymnasium environment's model
        runs in its environment: :func:`subsymbolic.gym.run_env_episode`).

    Examples
    --------
    >>> # record = run_task(model.world(), model, "rbf", start, goal, np.random.default_rng(0))
    """
    if model.experience.n_actions != N_ACTIONS:
        raise InputError(
            f"the model knows {model.experience.n_actions} actions, but the robot's world "
            f"executes its {N_ACTIONS} (forward, backward, left, right); run it in the "
            "environment it was explored in (--env)"
        )
    the_planner = model.planner(planner) if isinstance(planner, str) else planner
    limit = model.config.experiment.time_limit_s if time_limit_s is None else time_limit_s
    return run_episode(
        world, model.som, the_planner, start_pose, goal_pose, rng, time_limit_s=limit
    )


def run_episode(
    world: RobotWorld,
    som: PerceptionMap,
    planner: Planner,
    start_pose: Sequence[float],
    goal_pose: Sequence[float],
    rng: np.random.Generator,
    *,
    time_limit_s: float,
    on_step: Callable[[int, Plan | None], None] | None = None,
) -> RunRecord:
    """Run one task: record the goal perception, then perceive, plan and act until done.

    The loop itself, over any map and planner (:func:`run_task` is the same with a trained
    model's parts and configuration).

    Parameters
    ----------
    world
        The robot's world (:class:`subsymbolic.world.World`).
    som
        The trained map used to tell when the goal unit is reached.
    planner
        A :class:`~subsymbolic.planning.planners.Planner`: ``name`` and
        ``plan(start_perception, goal_perception, rng)``.
    start_pose, goal_pose
        ``(x_m, y_m, heading_rad)``.
    rng
        The run's Generator: sensor and motion noise and the planner's tie-breaking.
    time_limit_s
        Simulated seconds after which the run is incomplete (paper: 5 minutes).
    on_step
        Called with ``(unit, plan)`` after every plan, before its first action is executed:
        the perception's unit and the plan made from it (``None`` where the planner found
        none). It draws nothing from ``rng``, so a run with it is the run without it (a
        step-through replays a stored run this way: :mod:`subsymbolic.report.animation`).

    Returns
    -------
    RunRecord

    Examples
    --------
    >>> # record = run_episode(world, model.som, model.planner("rbf"), start, goal, rng,
    >>> #                      time_limit_s=300.0)
    """
    t0 = time.perf_counter()
    world.set_pose(goal_pose)
    goal_perception = world.sense(rng)
    goal_unit = int(som.bmu(goal_perception))
    world.set_pose(start_pose)

    sim_time_s = 0.0
    actions: list[int] = []
    radii: list[int] = []
    guesses = plans = reflexes = guess_plans = missing_paths = 0
    link_matches = guess_link_matches = 0
    trajectory = [[float(v) for v in world.pose]]
    units: list[int] = []
    start_unit = -1
    expected = -1  # the unit the last executed link leads to
    expected_guess = False
    reason = "goal"
    # The planner's own plan() maps both perceptions to their units with its map; where that map
    # is ``som`` and plan() is the base class's, the units are the ones found here, so the plan
    # is asked for by unit (the goal's unit is found once, not at every step).
    by_unit = type(planner).plan is Planner.plan and getattr(planner, "som", None) is som
    goal_shape = np.shape(goal_perception)
    while True:
        perception = world.sense(rng)
        unit = int(som.bmu(perception))
        units.append(unit)
        if start_unit < 0:
            start_unit = unit
        if expected >= 0 and unit == expected:
            link_matches += 1
            guess_link_matches += int(expected_guess)
        if unit == goal_unit and sim_time_s <= time_limit_s:
            reason = "goal"
            break
        if sim_time_s >= time_limit_s:
            reason = "timeout"
            break
        try:
            if by_unit and np.shape(perception) == goal_shape and len(goal_shape) == 1:
                plan = planner.plan_units(unit, goal_unit, rng)
            else:
                plan = planner.plan(perception, goal_perception, rng)
        except (Exception, SystemExit) as e:
            origin = foreign_origin(planner)
            if origin is None:
                raise
            with plugin_guard(str(getattr(planner, "name", "?")), origin, "planning"):
                raise e from None
        plans += 1
        if on_step is not None:
            on_step(unit, plan)
        if plan is None or not plan.known_path:
            missing_paths += 1
        if plan is None or plan.first_action is None:
            reason = "no-plan"
            break
        radii.append(int(plan.radius))
        expected_guess = plan.first_is_guess
        guesses += int(expected_guess)
        guess_plans += int(plan.used_guess)
        expected = int(plan.steps[0].target)
        action = int(plan.first_action)
        outcome = world.step(action, rng)
        sim_time_s += float(outcome.duration_s)
        reflexes += int(bool(outcome.reflex))
        actions.append(action)
        pose = outcome.pose
        if type(pose) is np.ndarray and pose.dtype == np.float64:
            trajectory.append(pose.tolist())  # the same Python floats, made at once
        else:
            trajectory.append([float(v) for v in pose])

    final = world.pose
    gx, gy, gh = (float(v) for v in goal_pose)
    return RunRecord(
        planner=planner.name,
        complete=reason == "goal",
        reason=reason,
        actions=len(actions),
        sim_time_s=sim_time_s,
        final_distance_m=float(math.hypot(final[0] - gx, final[1] - gy)),
        final_heading_error_deg=heading_difference_deg(float(final[2]), gh),
        plans=plans,
        guesses=guesses,
        max_radius=max(radii, default=0),
        goal_unit=goal_unit,
        start_unit=start_unit,
        trajectory=trajectory,
        actions_taken=actions,
        radii=radii,
        reflexes=reflexes,
        wall_s=time.perf_counter() - t0,
        guess_plans=guess_plans,
        missing_paths=missing_paths,
        link_predictions=len(actions),
        link_matches=link_matches,
        guess_link_matches=guess_link_matches,
        units=units,
    )
