"""Any number of discrete actions: the action-links, the predictor (one network per action) and
the RBF planner take the dataset's action count; the sonar robot's four stay the paper's."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.agent import run_task
from subsymbolic.config import Config, RbfConfig, load_config
from subsymbolic.errors import InputError
from subsymbolic.experience import Experience
from subsymbolic.io import load_npz
from subsymbolic.model import Model, train_model
from subsymbolic.planning import RbfPlanner
from subsymbolic.planning.guesses import OracleGuesses
from subsymbolic.prediction.predictor import PerceptionPredictor
from tiny_setup import TINY_OVERRIDES

#: Ring positions of the synthetic world.
RING = 24


def ring_experience(n_actions: int, steps: int = 900, seed: int = 0) -> Experience:
    """A robot on a ring of :data:`RING` places; action ``a`` moves it ``a + 1`` places (the
    last one back by one), and it perceives where it is as two noisy positive readings."""
    rng = np.random.default_rng(seed)
    moves = np.array([a + 1 for a in range(n_actions - 1)] + [-1])
    action = rng.integers(n_actions, size=steps)
    place = np.empty(steps + 1, dtype=np.int64)
    place[0] = 0
    for i, a in enumerate(action):
        place[i + 1] = (place[i] + moves[a]) % RING
    angle = 2 * np.pi * place / RING
    seen = 1.1 + np.column_stack([np.cos(angle), np.sin(angle)])
    seen += rng.normal(0.0, 0.01, seen.shape)
    return Experience(
        before=seen[:-1], action=action, after=seen[1:], pose_before=np.zeros((steps, 3)),
        pose_after=np.zeros((steps, 3)), reset=np.zeros(steps, dtype=bool),
        duration_s=np.ones(steps),
        metadata={"source": "simulation", "n_actions": n_actions,
                  "action_names": [f"step {a}" for a in range(n_actions)]},
    )


def small_config() -> Config:
    return load_config(overrides=[*TINY_OVERRIDES, "rbf.hidden_forward=8"])


@pytest.fixture(scope="module", params=[3, 6])
def ring_model(request: pytest.FixtureRequest) -> Model:
    return train_model(ring_experience(request.param), small_config(), seed=1)


def test_links_and_networks_have_the_datasets_actions(ring_model: Model) -> None:
    n = ring_model.experience.n_actions
    assert ring_model.links.n_actions == n
    assert set(ring_model.links.action.tolist()) | set(ring_model.links.self_action.tolist()) \
        == set(range(n))
    predictor = ring_model.predictor
    assert predictor is not None and predictor.n_actions_ == n and len(predictor.networks_) == n
    assert predictor.split_sizes_.shape == (n, 2)
    # every action's network has the forward size (the rule for another action count than 4)
    rows = ring_model.summary()["rbf"]
    assert [r["hidden_units"] for r in rows] == [8] * n
    assert [r["action"] for r in rows] == [f"step {a}" for a in range(n)]  # the data's names
    assert predictor.predict_all(ring_model.experience.after[0]).shape == (n, 2)


def test_the_rbf_planner_guesses_one_link_per_action_and_plans(ring_model: Model) -> None:
    n = ring_model.experience.n_actions
    planner = ring_model.planner("rbf")
    assert isinstance(planner, RbfPlanner)
    assert planner.guess_sources_.shape == (ring_model.som.n_units, n)
    guessed = planner.links_.action[planner.links_.guessed]
    assert guessed.size and set(guessed.tolist()) <= set(range(n))
    # the last action (the only one that moves back) is guessed too
    assert np.any(planner.guess_sources_[:, n - 1] >= 0)
    rng = np.random.default_rng(0)
    units = np.unique(ring_model.som.bmu(ring_model.experience.before))
    planned = 0
    for start, goal in itertools.pairwise(units):
        for name in ("rbf", "counted", "original"):
            plan = ring_model.planner(name).plan_units(int(start), int(goal), rng)
            if plan is not None and plan.first_action is not None:
                assert 0 <= plan.first_action < n
                planned += 1
    assert planned > 0


def test_a_model_of_another_action_count_round_trips(ring_model: Model, tmp_path: Path) -> None:
    n = ring_model.experience.n_actions
    back = Model.load(ring_model.save(tmp_path / "model"))
    assert back.links.n_actions == n and back.predictor is not None
    assert ring_model.predictor is not None and back.predictor.n_actions_ == n
    assert np.array_equal(back.links.action, ring_model.links.action)
    x = ring_model.experience.after[:5]
    for a in range(n):
        assert np.array_equal(back.predictor.predict(a, x), ring_model.predictor.predict(a, x))
    assert back.summary()["rbf"] == ring_model.summary()["rbf"]


def test_a_predictor_of_another_action_count_is_refused(ring_model: Model,
                                                        tmp_path: Path) -> None:
    n = ring_model.experience.n_actions
    other = train_model(ring_experience(4), small_config(), seed=1).predictor
    assert other is not None and other.n_actions_ == 4
    with pytest.raises(InputError, match=f"4 networks but the action-links have {n} actions"):
        RbfPlanner(ring_model.som, ring_model.links, other)
    path = ring_model.save(tmp_path / "model")
    other.save(path / "rbf.npz")
    with pytest.raises(InputError, match=f"4 networks but the dataset has {n} actions"):
        Model.load(path)


def test_the_sonar_robots_tools_refuse_other_actions(ring_model: Model,
                                                     tiny_model_dir: Path) -> None:
    n = ring_model.experience.n_actions
    with pytest.raises(InputError, match=f"sonar robot's 4 actions; these data have {n}"):
        OracleGuesses(ring_model.som, Model.load(tiny_model_dir).world(), ring_model.experience,
                      n)
    with pytest.raises(InputError, match=f"the model knows {n} actions"):
        run_task(Model.load(tiny_model_dir).world(), ring_model, "original", (1.0, 1.0, 0.0),
                 (2.0, 2.0, 0.0), np.random.default_rng(0))


def test_the_sonar_robots_files_keep_four_networks_of_the_named_sizes(
    tiny_model_dir: Path,
) -> None:
    model = Model.load(tiny_model_dir)
    assert "n_actions" not in model.experience.metadata  # the simulator's datasets say nothing
    assert model.experience.n_actions == 4 and model.links.n_actions == 4
    arrays = load_npz(tiny_model_dir / "rbf.npz")
    assert arrays["split_sizes"].shape == (4, 2) and "net4_centres" not in arrays
    assert model.predictor is not None and model.predictor.n_actions_ == 4
    cfg = model.config.rbf
    assert [r["hidden_units"] for r in model.summary()["rbf"]] == list(cfg.hidden_units())
    assert [r["action"] for r in model.summary()["rbf"]] == list(ACTION_NAMES)


def test_hidden_units_by_action_count() -> None:
    cfg = RbfConfig(hidden_forward=7, hidden_backward=6, hidden_left=5, hidden_right=4)
    assert cfg.hidden_units() == cfg.hidden_units(4) == (7, 6, 5, 4)
    assert cfg.hidden_units(3) == (7, 7, 7) and cfg.hidden_units(6) == (7,) * 6
    with pytest.raises(ValueError, match="at least 1"):
        cfg.hidden_units(0)


def test_the_predictor_takes_its_action_count_and_names_ids_out_of_range() -> None:
    exp = ring_experience(3, steps=300)
    cfg = RbfConfig(hidden_forward=5, max_iterations=20)
    pp = PerceptionPredictor(cfg, random_state=0).fit(exp.before, exp.action, exp.after,
                                                      n_actions=3)
    assert pp.n_actions_ == 3
    with pytest.raises(InputError, match=r"action ids must be 0\.\.1; found 2"):
        PerceptionPredictor(cfg, random_state=0).fit(exp.before, exp.action, exp.after,
                                                     n_actions=2)
    with pytest.raises(InputError, match=r"action id must be 0\.\.2, got 3"):
        pp.predict(3, exp.after[:1])
    with pytest.raises(InputError, match="'action 3' has 0 triples"):
        PerceptionPredictor(cfg, random_state=0).fit(exp.before, exp.action, exp.after,
                                                     n_actions=5)
    back = PerceptionPredictor.from_arrays(pp.to_arrays(), n_features=2)
    assert back.n_actions_ == 3
    assert np.array_equal(back.predict_all(exp.after[0]), pp.predict_all(exp.after[0]))
