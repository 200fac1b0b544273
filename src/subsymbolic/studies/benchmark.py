"""The method on benchmarks nobody here wrote: explore, train, then episodes of every policy.

A benchmark (:class:`BenchmarkSpec`) names a Gymnasium environment as it comes
(:class:`~subsymbolic.gym.EnvSpec`: wrappers, Dict entry, action subset), its goal perception
(:class:`~subsymbolic.gym.GoalSpec`), the planners and the sizes. :func:`run_benchmark`

1. explores the environment at random and trains the model (saved in ``DIR/model``; reused when
   the benchmark is resumed);
2. runs ``episodes`` episodes for every planner, for random actions and -- where the environment
   exposes its true state (Minigrid) -- for an oracle taking a shortest path, all from the same
   start states, in batches of :attr:`BenchmarkSpec.batch` episodes on the executors of
   ``subsymbolic experiment`` (:func:`subsymbolic.experiment.executors.run_all`), each batch a
   :class:`~subsymbolic.experiment.specs.RunSpec` ``(task=1, planner=policy, run=batch)``;
3. writes every finished batch at once to ``DIR/episodes.json`` (atomically), so an interrupted
   benchmark resumes where it stopped, and summarises (:func:`summarise`): the environment's own
   success rate within its step limit (Wilson 95 % interval), SPL (Anderson et al. 2018, where the
   oracle knows the shortest length; bootstrap 95 % interval), the mean steps of the successful
   episodes (bootstrap interval) and the paper's goal-unit criterion beside them.

Seeds, from the one root seed ``seed`` (as :mod:`subsymbolic.seeding` derives them):
exploration ``SeedSequence(seed)``, training the phases of ``seed``, and the episodes rooted at
:func:`episodes_root` -- the first word of ``SeedSequence(seed, spawn_key=(10,))`` --, episode
``e`` resetting with :func:`~subsymbolic.seeding.episode_env_seed` ``(root_e, e)`` for every
policy and each policy drawing from :func:`~subsymbolic.seeding.episode_rng`
``(root_e, e, crc32(name))``, so no policy's numbers depend on which others run.

The page and figure are :mod:`subsymbolic.studies.benchmark_page`'s.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from subsymbolic.errors import InputError
from subsymbolic.gym import (
    EnvSpec,
    GoalSpec,
    default_success_rule,
    explore_env,
    oracle_reason,
    run_env_episode,
    train_env_model,
)
from subsymbolic.seeding import PHASES, STUDY_SPAWN_KEY, episode_env_seed, episode_rng

if TYPE_CHECKING:
    from subsymbolic.experiment.executors import Execution

__all__ = [
    "BENCHMARK_SPAWN_KEY",
    "BUILTIN_BENCHMARKS",
    "BenchmarkSpec",
    "builtin_benchmark",
    "episodes_root",
    "load_episodes",
    "policy_names",
    "run_benchmark",
    "summarise",
]

#: The spawn key of the episodes' root seed (one element, apart from the phases' and studies').
BENCHMARK_SPAWN_KEY = 10
assert BENCHMARK_SPAWN_KEY not in PHASES.values() and BENCHMARK_SPAWN_KEY != STUDY_SPAWN_KEY

#: File of the episodes, written atomically after every finished batch.
EPISODES_FILE = "episodes.json"
#: Format of :data:`EPISODES_FILE`.
EPISODES_FORMAT = "subsymbolic.benchmark/1"

_BOOTSTRAP = 2000


@dataclass(frozen=True)
class BenchmarkSpec:
    """What a benchmark runs.

    Parameters
    ----------
    name
        A short name (the built-ins' names, else the environment id).
    env
        The environment as it comes.
    goal
        The goal perception.
    episodes
        Episodes per policy.
    planners
        Planner names (``rbf`` -- one network per action explored -- is left out where the model
        has no predictor: an action with too few triples, :func:`subsymbolic.gym.rbf_shortfall`).
    explore_steps
        Random actions of the exploration.
    overrides
        Configuration overrides (``section.key=value``) of the training.
    seed
        The root seed.
    success_rule
        How the environment says its goal was reached (:func:`subsymbolic.gym.env_success`).
    batch
        Episodes per stored batch.
    max_actions
        Our step limit per episode (``None``: the environment's, else 200).
    """

    name: str
    env: EnvSpec
    goal: GoalSpec
    episodes: int = 100
    planners: tuple[str, ...] = ("original", "neighbourhood", "rbf", "counted")
    explore_steps: int = 2823
    overrides: tuple[str, ...] = ()
    seed: int = 20031
    success_rule: str = "auto"
    batch: int = 10
    max_actions: int | None = None
    notes: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for what, value, low in (("episodes", self.episodes, 1), ("explore steps",
                                 self.explore_steps, 2), ("batch", self.batch, 1)):
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise InputError(f"{what} must be an integer >= {low}, got {value!r}",
                                 f"--{what.replace(' ', '-')}")
        if not self.planners:
            raise InputError("name at least one planner", "--planners")

    def to_json(self) -> dict[str, Any]:
        """JSON-able form (stored in :data:`EPISODES_FILE`; a resumed run must match it)."""
        return {
            "name": self.name, **self.env.to_metadata(), "goal": str(self.goal),
            "episodes": self.episodes, "planners": list(self.planners),
            "explore_steps": self.explore_steps, "overrides": list(self.overrides),
            "seed": self.seed, "success_rule": self.success_rule, "batch": self.batch,
            "max_actions": self.max_actions,
        }


def _builtin(name: str, env: EnvSpec, goal: str, notes: str, **kw: Any) -> BenchmarkSpec:
    rule = default_success_rule(env.env_id)
    return BenchmarkSpec(name, env, GoalSpec.parse(goal), success_rule=rule, notes=notes, **kw)


_IMG = ("minigrid.wrappers:ImgObsWrapper",)
_MAP15 = ("som.rows=15", "som.cols=15", "som.radius_start=7.5")
#: The built-in benchmarks, by name.
BUILTIN_BENCHMARKS: dict[str, BenchmarkSpec] = {
    b.name: b
    for b in (
        _builtin("fourrooms", EnvSpec("MiniGrid-FourRooms-v0", wrappers=_IMG, actions=(0, 1, 2)),
                 "minigrid", "Minigrid's four rooms (19x19, start, goal and doors drawn anew "
                 "every reset), the 7x7 egocentric view; left, right, forward",
                 explore_steps=10_000, overrides=("som.rows=20", "som.cols=20",
                                                  "som.radius_start=10")),
        _builtin("empty8", EnvSpec("MiniGrid-Empty-8x8-v0", wrappers=_IMG, actions=(0, 1, 2)),
                 "minigrid", "Minigrid's empty 8x8 room (the same start and goal every reset), "
                 "the 7x7 egocentric view; left, right, forward", overrides=_MAP15),
        _builtin("mountaincar", EnvSpec("MountainCar-v0"), "obs:0.5,0.02",
                 "MountainCar: goal perception the flag (position 0.5) still moving right",
                 overrides=_MAP15),
        _builtin("acrobot", EnvSpec("Acrobot-v1"), "obs:-1,0,1,0,0,0",
                 "Acrobot: goal perception both links straight up, at rest", overrides=_MAP15),
        _builtin("sonar", EnvSpec("subsymbolic/SonarRobot-v0", {"time_limit_s": 300.0}),
                 "pose:3.8,1.5,270", "the paper's sonar robot in the lab, starts drawn in the "
                 "task area, the goal pose of the README (0.25 m, 20 deg tolerance), 300 s",
                 planners=("original", "neighbourhood", "rbf", "counted")),
    )
}


def builtin_benchmark(name: str) -> BenchmarkSpec:
    """A built-in benchmark by name (:data:`BUILTIN_BENCHMARKS`)."""
    if name not in BUILTIN_BENCHMARKS:
        raise InputError(f"unknown built-in benchmark {name!r}; choose one of "
                         f"{', '.join(BUILTIN_BENCHMARKS)}", "--builtin")
    return BUILTIN_BENCHMARKS[name]


def episodes_root(seed: int) -> int:
    """The root seed of the episodes: the first word of ``SeedSequence(seed, (10,))``.

    Examples
    --------
    >>> episodes_root(1) == episodes_root(1) != episodes_root(2)
    True
    """
    ss = np.random.SeedSequence(int(seed), spawn_key=(BENCHMARK_SPAWN_KEY,))
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def policy_key(name: str) -> int:
    """The spawn-key element of a policy's Generator: ``crc32(name)``."""
    return zlib.crc32(name.encode("utf-8"))


def policy_names(spec: BenchmarkSpec, has_predictor: bool, oracle: bool) -> tuple[str, ...]:
    """The policies that run: the planners (``rbf`` only with a predictor), random, oracle."""
    planners = tuple(p for p in spec.planners if p != "rbf" or has_predictor)
    return (*planners, "random", *(("oracle",) if oracle else ()))


@dataclass
class _Payload:
    """What every batch needs (sent once to each worker)."""

    spec: BenchmarkSpec
    model: Any
    scaling: Any
    goal: Any  # a fixed goal observation, or the GoalSpec read from each episode
    root: int


def _run_batch(payload: _Payload, run: Any) -> dict[str, Any]:
    """One batch of one policy: episodes ``(run - 1) * batch`` on (a run function of
    :func:`~subsymbolic.experiment.executors.run_all`)."""
    spec, model = payload.spec, payload.model
    name = run.planner
    goal_action = None
    with spec.env.make() as genv:
        if name == "random":
            policy: Any = None
        elif name == "oracle":
            policy = "oracle"
        else:
            policy = model.planner(name)
        if spec.goal.goal_action in genv.action_names:
            goal_action = genv.action_names.index(spec.goal.goal_action)
        limit = spec.max_actions if spec.max_actions is not None else genv.episode_steps
        oracle = oracle_reason(genv) is None
        first = (run.run - 1) * spec.batch
        episodes = []
        for e in range(first, min(first + spec.batch, spec.episodes)):
            ep = run_env_episode(
                genv, model.som, policy, payload.scaling, payload.goal,
                episode_rng(payload.root, e, policy_key(name)),
                env_seed=episode_env_seed(payload.root, e), max_actions=limit,
                reset_options=spec.goal.reset_options(), success_rule=spec.success_rule,
                goal_action=goal_action, with_optimal=oracle,
            )
            episodes.append({"episode": e, **ep.to_dict()})
    return {"key": run.key, "policy": name, "episodes": episodes}


def load_episodes(out: Path, spec: BenchmarkSpec | None = None) -> dict[str, Any]:
    """The stored episodes of ``out`` (empty where none), refusing another benchmark's."""
    from subsymbolic.io import load_json

    path = out / EPISODES_FILE
    if not path.exists():
        return {"format": EPISODES_FORMAT, "spec": None if spec is None else spec.to_json(),
                "batches": {}}
    data = load_json(path)
    if not isinstance(data, dict) or data.get("format") != EPISODES_FORMAT:
        raise InputError("not a benchmark's episodes file", path)
    if spec is not None and data.get("spec") != spec.to_json():
        raise InputError("holds episodes of another benchmark (other settings); give another "
                         "--out, or --force to start again", out)
    if not isinstance(data.get("batches"), dict):
        raise InputError("the episodes file has no batches", path)
    return data


def run_benchmark(
    spec: BenchmarkSpec,
    out: str | Path,
    *,
    execution: Execution | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> dict[str, Any]:
    """Explore, train and run every policy's episodes into ``out``; resumes what is stored.

    The batches run where ``execution`` says
    (:class:`~subsymbolic.experiment.executors.Execution`); default: serially, in this process.

    Returns
    -------
    dict
        The stored episodes (:data:`EPISODES_FILE`'s content) plus ``policies``,
        ``oracle_note`` and ``summary`` (:func:`summarise`).
    """
    from subsymbolic.config import load_config
    from subsymbolic.experiment.executors import Execution, run_all
    from subsymbolic.experiment.specs import RunSpec
    from subsymbolic.gym import dataset_env
    from subsymbolic.io import atomic_write_json
    from subsymbolic.model import Model

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = load_episodes(out, spec)
    model_dir = out / "model"
    with spec.env.make() as genv:
        reason = oracle_reason(genv)
        goal: Any = spec.goal if spec.goal.per_episode else spec.goal.fixed_observation(
            genv, spec.seed)
    stored = (out / EPISODES_FILE).exists()
    atomic_write_json(out / EPISODES_FILE, data)  # the spec first: a model beside it is its own
    if stored and (model_dir / "model.json").exists():
        model = Model.load(model_dir)
    else:
        tell = progress or (lambda *_: None)
        tell("exploring", 0, 1)
        exp = explore_env(spec.env, spec.explore_steps, spec.seed)
        tell("training", 0, 1)
        model = train_env_model(exp, load_config(overrides=list(spec.overrides)), seed=spec.seed)
        model.save(model_dir)
    _, scaling = dataset_env(model.experience)
    policies = policy_names(spec, model.predictor is not None, reason is None)
    n_batches = math.ceil(spec.episodes / spec.batch)
    runs = [RunSpec(1, p, b + 1) for p in policies for b in range(n_batches)]
    batches: dict[str, Any] = data["batches"]
    pending = [r for r in runs if r.key not in batches]
    payload = _Payload(spec, model, scaling, goal, episodes_root(spec.seed))
    done = len(runs) - len(pending)
    if progress is not None:
        progress("episodes", done, len(runs))
    if pending:
        where = Execution("serial") if execution is None else execution
        for run, result in run_all(_run_batch, payload, pending, execution=where):
            batches[run.key] = result
            atomic_write_json(out / EPISODES_FILE, data)
            done += 1
            if progress is not None:
                progress("episodes", done, len(runs))
    data["policies"] = list(policies)
    data["oracle_note"] = reason
    data["summary"] = summarise(
        [ep for key in sorted(batches) for ep in batches[key]["episodes"]
         if batches[key]["policy"] in policies],
        policies, spec.seed)
    return data


def _wilson(k: int, n: int) -> tuple[float, float]:
    from subsymbolic.experiment.stats import wilson_interval

    return wilson_interval(k, n)


def _bootstrap(values: Sequence[float], rng: np.random.Generator) -> tuple[float, float, float]:
    """Mean and percentile-bootstrap 95 % interval (NaNs for no values; the value itself for
    one)."""
    arr = np.asarray(values, dtype=np.float64)
    if arr.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(arr.mean())
    if arr.size == 1 or np.all(arr == arr[0]):
        return mean, mean, mean
    means = arr[rng.integers(arr.size, size=(_BOOTSTRAP, arr.size))].mean(axis=1)
    lo, hi = np.quantile(means, [0.025, 0.975])
    return mean, float(lo), float(hi)


def summarise(
    episodes: Iterable[Mapping[str, Any]], policies: Sequence[str], seed: int = 0
) -> list[dict[str, Any]]:
    """One row per policy: success (the environment's) and goal-unit rates with Wilson
    intervals, SPL and the steps of successful episodes with bootstrap intervals.

    The bootstrap draws from ``SeedSequence(seed, spawn_key=(10, crc32(policy)))``.

    Examples
    --------
    >>> eps = [{"policy": "random", "success": s, "goal_unit_reached": s, "actions": a,
    ...         "spl": None} for s, a in ((True, 10), (False, 100), (True, 20))]
    >>> row = summarise(eps, ["random"])[0]
    >>> row["episodes"], round(row["success_rate"], 3), row["mean_steps"], row["spl"]
    (3, 0.667, 15.0, None)
    """
    by: dict[str, list[Mapping[str, Any]]] = {p: [] for p in policies}
    for ep in episodes:
        if ep["policy"] in by:
            by[str(ep["policy"])].append(ep)
    rows = []
    for policy in policies:
        eps = by[policy]
        n = len(eps)
        k = sum(bool(e["success"]) for e in eps)
        u = sum(bool(e["goal_unit_reached"]) for e in eps)
        rng = np.random.default_rng(
            np.random.SeedSequence(int(seed), spawn_key=(BENCHMARK_SPAWN_KEY, policy_key(policy))))
        steps = _bootstrap([float(e["actions"]) for e in eps if e["success"]], rng)
        spls = [float(e["spl"]) for e in eps if e.get("spl") is not None]
        spl = _bootstrap(spls, rng) if spls and len(spls) == n else None
        rows.append({
            "policy": policy, "episodes": n, "successes": k,
            "success_rate": k / n if n else math.nan, "success_ci": _wilson(k, n),
            "goal_unit_rate": u / n if n else math.nan, "goal_unit_ci": _wilson(u, n),
            "spl": None if spl is None else spl[0],
            "spl_ci": None if spl is None else (spl[1], spl[2]),
            "mean_steps": steps[0], "steps_ci": (steps[1], steps[2]),
            "mean_steps_all": float(np.mean([e["actions"] for e in eps])) if n else math.nan,
        })
    return rows
