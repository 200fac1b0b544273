"""Are the guesses right where they are used? Guessed links against what the robot reached.

Two questions about a planner's guessed actions, answered from the stored results and the model:

1. **How often does a guessed link lead where it says?** The agent records, for every executed
   action whose link was a guess (``guesses``: the first step of the plan was a guessed link),
   whether the unit sensed after the action is the link's target (``guess_link_matches``); the
   same for every executed link (``link_predictions``, ``link_matches``). Their ratio is the hit
   rate of the guesses; the ``rbf_random`` control gives the rate of guesses that carry no
   information.
2. **How good are the networks where guesses are taken?** A guess is taken at a *dead end*: a
   unit with no observed outgoing link (the known links give no way on). From the runs'
   true trajectories, every action executed from a dead-end unit gives one true transition:
   the noise-free perception before the action (at the stored pose before it) and after it. On
   those transitions the backward network of the action is scored (predicting the perception
   before from the one after), beside the mean predictor (the mean of the action's exploration
   targets, all of its triples) and the "no change" predictor (before = after); the networks'
   validation RMS is the comparison off the runs.

Every executed action from a dead-end unit is a guess for the planners whose only known links
are the observed ones (``rbf`` and its controls, ``neighbourhood``): no known link leaves the unit.

Examples
--------
>>> rows = [{"planner": "rbf", "guesses": 4, "guess_link_matches": 1, "link_predictions": 9,
...          "link_matches": 5, "units": [0, 1], "actions_taken": [0],
...          "trajectory": [[0, 0, 0]] * 2}]
>>> hit_rates(rows)["rbf"].guess_hit_rate
0.25
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from subsymbolic.actions import ACTION_NAMES, N_ACTIONS
from subsymbolic.errors import InputError
from subsymbolic.prediction.rbf_math import rms

if TYPE_CHECKING:
    from subsymbolic.model import Model
    from subsymbolic.world.robot import World

__all__ = [
    "DeadEndErrors",
    "GuessHits",
    "dead_end_errors",
    "dead_end_units",
    "hit_rates",
]


@dataclass(frozen=True)
class GuessHits:
    """One planner's executed links and guesses, and how many led where they said.

    Attributes
    ----------
    planner
        The planner's name.
    runs
        Runs counted.
    guesses, guess_matches
        Executed guessed actions, and those after which the robot sensed the guessed target.
    links, link_matches
        All executed actions (each followed a link of a plan), and those that reached its target.
    dead_end_steps
        Executed actions taken from a dead-end unit (see the module docstring).
    """

    planner: str
    runs: int
    guesses: int
    guess_matches: int
    links: int
    link_matches: int
    dead_end_steps: int

    @property
    def guess_hit_rate(self) -> float:
        """``guess_matches / guesses`` (NaN without guesses)."""
        return self.guess_matches / self.guesses if self.guesses else math.nan

    @property
    def link_hit_rate(self) -> float:
        """``link_matches / links`` (NaN without actions)."""
        return self.link_matches / self.links if self.links else math.nan


def dead_end_units(model: Model) -> np.ndarray:
    """Boolean mask over the map's units: no observed (non-self) link leaves the unit."""
    out: np.ndarray = np.asarray(model.links.out_degree) == 0
    return out


def _steps(row: Mapping[str, Any]) -> tuple[list[int], list[int], list[Sequence[float]]]:
    units = [int(u) for u in row.get("units") or []]
    actions = [int(a) for a in row.get("actions_taken") or []]
    trajectory = list(row.get("trajectory") or [])
    if actions and not units:  # a run stored before units were recorded: nothing to tell
        return [], [], []
    if actions and (len(units) < len(actions) or len(trajectory) < len(actions) + 1):
        raise InputError(
            f"run {row.get('task')}/{row.get('planner')}/{row.get('run')}: {len(actions)} actions "
            f"but {len(units)} units and {len(trajectory)} poses recorded"
        )
    return units, actions, trajectory


def hit_rates(
    results: Iterable[Mapping[str, Any]], dead_ends: np.ndarray | None = None
) -> dict[str, GuessHits]:
    """Per planner: guessed and all executed links, and how many reached their targets.

    Parameters
    ----------
    results
        Stored run results (``planner``, ``guesses``, ``guess_link_matches``,
        ``link_predictions``, ``link_matches``, ``units``, ``actions_taken``).
    dead_ends
        Optional mask from :func:`dead_end_units`; without it ``dead_end_steps`` is 0.

    Returns
    -------
    dict of str to GuessHits
        In the order the planners first appear.
    """
    totals: dict[str, list[int]] = {}
    for row in results:
        t = totals.setdefault(str(row["planner"]), [0] * 6)
        units, actions, _ = _steps(row)
        t[0] += 1
        # the counts are optional columns: a run stored before they existed counts as 0
        t[1] += int(row.get("guesses") or 0)
        t[2] += int(row.get("guess_link_matches") or 0)
        t[3] += int(row.get("link_predictions") or 0)
        t[4] += int(row.get("link_matches") or 0)
        if dead_ends is not None:
            t[5] += sum(bool(dead_ends[u]) for u in units[: len(actions)])
    return {p: GuessHits(p, *t) for p, t in totals.items()}


@dataclass(frozen=True)
class DeadEndErrors:
    """The backward networks scored on the runs' true transitions out of dead-end units.

    Attributes
    ----------
    planner
        Whose runs' transitions (``"all"``: every planner's given).
    steps
        Transitions per action, shape ``(4,)``.
    network_rms, mean_rms, no_change_rms
        RMS per action (NaN without transitions): the network of the action, the mean of the
        action's exploration targets, the perception after the action.
    validation_rms
        The networks' validation RMS (from the predictor), for comparison.
    """

    planner: str
    steps: np.ndarray
    network_rms: np.ndarray
    mean_rms: np.ndarray
    no_change_rms: np.ndarray
    validation_rms: np.ndarray

    def rows(self) -> list[dict[str, Any]]:
        """One row per action, for tables."""
        return [
            {
                "planner": self.planner,
                "action": ACTION_NAMES[a],
                "steps": int(self.steps[a]),
                "network_rms": float(self.network_rms[a]),
                "mean_rms": float(self.mean_rms[a]),
                "no_change_rms": float(self.no_change_rms[a]),
                "validation_rms": float(self.validation_rms[a]),
            }
            for a in range(N_ACTIONS)
        ]


def dead_end_errors(
    results: Iterable[Mapping[str, Any]],
    model: Model,
    world: World,
    planners: Sequence[str] | None = None,
) -> dict[str, DeadEndErrors]:
    """Per planner (and ``"all"``), the networks' error on the runs' transitions from dead ends.

    Parameters
    ----------
    results
        Stored run results with ``units``, ``actions_taken`` and ``trajectory`` (true poses).
    model
        The model the runs planned with (its links tell the dead ends; its predictor is scored).
    world
        The world the runs were made in; its pose is restored afterwards.
    planners
        Whose runs to use (default: every planner in ``results``).

    Raises
    ------
    InputError
        The model has no predictor, or a result's steps and poses disagree in number.
    """
    predictor = model.predictor
    if predictor is None:
        raise InputError("the model has no RBF predictor to score")
    dead = dead_end_units(model)
    exp = model.experience
    backward = predictor.config is None or predictor.config.direction == "backward"
    targets = exp.before if backward else exp.after
    mean_target = np.stack([targets[exp.action == a].mean(axis=0) for a in range(N_ACTIONS)])
    validation = np.array([r["val_rms"] for r in predictor.report()])
    saved = world.pose
    pairs: dict[str, list[list[tuple[np.ndarray, np.ndarray]]]] = {}
    try:
        for row in results:
            name = str(row["planner"])
            if planners is not None and name not in planners:
                continue
            units, actions, trajectory = _steps(row)
            per_action = pairs.setdefault(name, [[] for _ in range(N_ACTIONS)])
            for i, a in enumerate(actions):
                if not dead[units[i]]:
                    continue
                world.set_pose(trajectory[i])
                before = world.true_perception()
                world.set_pose(trajectory[i + 1])
                after = world.true_perception()
                per_action[a].append((before, after))
    finally:
        world.set_pose(saved)
    pooled = [[p for lists in pairs.values() for p in lists[a]] for a in range(N_ACTIONS)]
    out = {}
    for name, per_action in [*pairs.items(), ("all", pooled)]:
        steps = np.array([len(p) for p in per_action], dtype=np.int64)
        net, mean, same = (np.full(N_ACTIONS, math.nan) for _ in range(3))
        for a, transitions in enumerate(per_action):
            if not transitions:
                continue
            before = np.stack([b for b, _ in transitions])
            after = np.stack([p for _, p in transitions])
            source, target = (after, before) if backward else (before, after)
            net[a] = rms(np.asarray(predictor.predict(a, source)), target)
            mean[a] = rms(np.broadcast_to(mean_target[a], target.shape), target)
            same[a] = rms(source, target)
        out[name] = DeadEndErrors(name, steps, net, mean, same, validation)
    return out

