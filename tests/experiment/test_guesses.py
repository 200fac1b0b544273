"""Guessed links against what the robot reached, and the networks' error at dead ends."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from subsymbolic.config import Config, RbfConfig
from subsymbolic.errors import InputError
from subsymbolic.experience import Experience
from subsymbolic.experiment.guesses import dead_end_errors, dead_end_units, hit_rates
from subsymbolic.model import Model
from subsymbolic.perception.som import SelfOrganisingMap
from subsymbolic.planning import ActionLinks
from subsymbolic.world.robot import World


class ShiftPredictor:
    """Predicts the perception before an action as the one after it plus ``0.1 * (action + 1)``."""

    config = RbfConfig()

    def predict(self, action: int, perceptions: np.ndarray) -> np.ndarray:
        return np.asarray(perceptions) + 0.1 * (action + 1)

    def report(self) -> list[dict[str, Any]]:
        return [{"val_rms": 0.5 + a} for a in range(4)]


POSES = [[3.0, 1.0, 0.0], [3.5, 1.0, 0.0], [3.5, 1.0, 0.7], [3.2, 1.4, 1.2]]


def model() -> Model:
    """A 1x4 map; only units 0 and 1 have outgoing links (2 and 3 are dead ends)."""
    rng = np.random.default_rng(0)
    som = SelfOrganisingMap.from_arrays(
        {"weights": rng.uniform(0.2, 3.0, (4, 16)), "grid_shape": np.array([1, 4])}
    )
    links = ActionLinks.from_units([0, 1], [0, 2], [1, 2], 4)
    before = rng.uniform(0.2, 3.0, (8, 16))
    exp = Experience(
        before=before, action=np.arange(8) % 4, after=before + 0.05,
        pose_before=np.zeros((8, 3)), pose_after=np.zeros((8, 3)),
        reset=np.zeros(8, dtype=bool), duration_s=np.ones(8),
    )
    return Model(Config(), exp, som, links, ShiftPredictor())  # type: ignore[arg-type]


def run(planner: str, units: list[int], actions: list[int], guesses: int, hits: int) -> dict:
    return {
        "planner": planner, "task": 1, "run": 1, "guesses": guesses, "guess_link_matches": hits,
        "link_predictions": len(actions), "link_matches": hits, "units": units,
        "actions_taken": actions, "trajectory": POSES[: len(actions) + 1],
    }


def test_hit_rates_sum_the_runs_and_count_the_steps_from_dead_ends() -> None:
    m = model()
    dead = dead_end_units(m)
    assert dead.tolist() == [False, False, True, True]
    rows = [
        run("rbf", [0, 2, 3, 1], [0, 1, 3], guesses=2, hits=1),
        run("rbf", [3, 1], [1], guesses=1, hits=1),
        run("rbf_random", [2, 0], [0], guesses=1, hits=0),
    ]
    rates = hit_rates(rows, dead)
    rbf = rates["rbf"]
    assert (rbf.runs, rbf.guesses, rbf.guess_matches, rbf.links) == (2, 3, 2, 4)
    assert rbf.dead_end_steps == 3  # from 2 and 3 in the first run (not the last unit), 3
    assert rbf.guess_hit_rate == pytest.approx(2 / 3)
    assert rates["rbf_random"].guess_hit_rate == 0.0 and rates["rbf_random"].dead_end_steps == 1
    assert math.isnan(hit_rates([run("x", [0], [], 0, 0)])["x"].guess_hit_rate)


def test_dead_end_errors_score_the_true_transitions() -> None:
    m = model()
    world = World("lab")
    start = world.pose
    rows = [run("rbf", [2, 0, 3, 1], [0, 1, 3], guesses=2, hits=0)]  # dead ends: steps 0, 2
    errors = dead_end_errors(rows, m, world)
    assert np.array_equal(world.pose, start)
    e = errors["rbf"]
    assert e.steps.tolist() == [1, 0, 0, 1]
    sensed = []
    for pose in POSES:
        world.set_pose(pose)
        sensed.append(world.true_perception())
    for a, (i, j) in ((0, (0, 1)), (3, (2, 3))):
        before, after = sensed[i], sensed[j]
        assert e.network_rms[a] == pytest.approx(np.sqrt(np.mean((after + 0.1 * (a + 1)
                                                                  - before) ** 2)))
        target_mean = m.experience.before[m.experience.action == a].mean(axis=0)
        assert e.mean_rms[a] == pytest.approx(np.sqrt(np.mean((target_mean - before) ** 2)))
        assert e.no_change_rms[a] == pytest.approx(np.sqrt(np.mean((after - before) ** 2)))
    assert np.isnan(e.network_rms[1]) and e.validation_rms.tolist() == [0.5, 1.5, 2.5, 3.5]
    assert errors["all"].steps.tolist() == e.steps.tolist()
    assert [r["action"] for r in e.rows()] == ["forward", "backward", "left", "right"]
    assert dead_end_errors(rows, m, world, planners=("other",))["all"].steps.sum() == 0


def test_dead_end_errors_need_the_predictor_and_whole_records() -> None:
    m = model()
    no_rbf = Model(m.config, m.experience, m.som, m.links, None)
    with pytest.raises(InputError, match="predictor"):
        dead_end_errors([], no_rbf, World("lab"))
    broken = run("rbf", [2], [0, 1], guesses=0, hits=0)
    with pytest.raises(InputError, match="2 actions"):
        dead_end_errors([broken], m, World("lab"))
