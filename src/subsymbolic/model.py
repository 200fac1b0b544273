"""The trained model: map, action-links and RBF predictors, saved as a directory.

A model directory holds ``model.json`` (format version, configuration, summaries), ``dataset.npz``
(the exploration data it was trained on, so the directory is self-contained), ``som.npz``,
``links.npz`` and ``rbf.npz`` (one network per action -- the sonar robot's four -- and their
training curves). The number of actions is the dataset's (:attr:`Experience.n_actions`). It is
written atomically: a reader, or a process killed while saving, sees the previous model or the new
one, never a mix. Loading validates every file; nothing is unpickled.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from subsymbolic._version import __version__
from subsymbolic.config import Config, PlannerConfig, config_from_dict
from subsymbolic.errors import InputError, check_format_version
from subsymbolic.experience import Experience
from subsymbolic.io import (
    WriteError,
    atomic_directory,
    atomic_save_npz,
    atomic_write_json,
    file_kind,
    load_json,
    load_npz,
)
from subsymbolic.model_files import MAX_READING, ModelFiles
from subsymbolic.perception.som import SelfOrganisingMap
from subsymbolic.planning import ActionLinks, Planner, make_planner
from subsymbolic.planning.registry import planner_entry
from subsymbolic.prediction.predictor import PerceptionPredictor
from subsymbolic.seeding import phase_rng
from subsymbolic.world.robot import World


@dataclass
class Model:
    """Everything the planners learned from one exploration.

    Attributes
    ----------
    config
        The configuration it was trained with.
    experience
        The exploration dataset.
    som
        The trained toroidal map (perceptual space layer).
    links
        The action-links between map units (action space layer).
    predictor
        The RBF perception predictors, one per action of the dataset (``None`` if not trained).
    """

    config: Config
    experience: Experience
    som: SelfOrganisingMap
    links: ActionLinks
    predictor: PerceptionPredictor | None

    def planner(self, name: str, config: PlannerConfig | None = None) -> Planner:
        """Build the planner ``name`` over this model: the paper's "original", "neighbourhood" or
        "rbf", or any name of :func:`subsymbolic.planning.registry.planner_names` (the planners
        beyond the paper such as "counted", and plug-ins). A planner that needs the simulated
        world (``rbf_oracle``) gets a new :meth:`world` of the model's configuration."""
        world = self.world() if planner_entry(name).needs_world else None
        return make_planner(
            name,
            self.som,
            self.links,
            self.predictor,
            config=config or self.config.planner,
            experience=self.experience,
            world=world,
        )

    def world(self, arena: str | os.PathLike[str] | None = None) -> World:
        """A new world of the model's configuration (its robot, and its arena unless ``arena``
        names another), to run tasks in.

        Raises
        ------
        InputError
            The simulated robot of the configuration gives perceptions of another length than
            the map was trained on (a model of a real robot's log with other sensors).
        """
        world = World(self.config.arena if arena is None else arena, self.config.robot)
        trained_on = self.som.n_features_in_
        if world.n_sensors != trained_on:
            modalities = ", ".join(self.config.robot.sensors.modalities)
            raise InputError(
                f"the model's map was trained on perceptions of {trained_on} readings, but the "
                f"simulated robot of its configuration ({modalities}) gives {world.n_sensors}; "
                "plan with the robot the data came from (or --env, for a Gymnasium environment)"
            )
        return world

    def summary(self) -> dict[str, Any]:
        """Numbers worth printing: map errors, link counts, per-action RBF results."""
        X = self.experience.before
        out: dict[str, Any] = {
            "samples": int(self.experience.n_samples),
            "map": f"{self.som.rows}x{self.som.cols}",
            "quantisation_error_m": float(self.som.quantisation_error(X)),
            "topographic_error": float(self.som.topographic_error(X)),
            "links": int(self.links.n_links),
            "self_links": int(self.links.n_self_links),
            "units_with_links": int(np.count_nonzero(self.links.in_degree + self.links.out_degree)),
        }
        if self.predictor is not None:
            names = self.experience.action_names
            out["rbf"] = [{**row, "action": names[row["action_id"]]}
                          for row in self.predictor.report()]
        return out

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the model directory atomically (previous model or new one, never a mix).

        An existing directory is replaced only if it is a model directory this package wrote
        and holds nothing else (:meth:`subsymbolic.model_files.ModelFiles.state`), whoever
        calls (``train``, a run directory's train phase, a study's cell): a file of the user's
        inside it is never deleted, a symbolic link in it never followed.

        Raises
        ------
        InputError
            Naming the directory, if it holds anything this package did not write.
        """
        target = Path(path)
        if file_kind(target) == "directory":
            try:
                ours, foreign = ModelFiles(target).state()
                empty = not any(target.iterdir())
            except OSError as e:
                raise WriteError(e, target) from e
            if foreign or not (ours or empty):
                shown = ", ".join(foreign[:3]) or "model.json is not this program's"
                raise InputError(
                    f"the model directory holds files this program did not write ({shown}); "
                    "it is never replaced: move them away or choose another path",
                    target,
                )
        with atomic_directory(target) as tmp:
            files = ModelFiles(tmp)
            self.experience.save(files.dataset)
            atomic_save_npz(files.som, self.som.to_arrays())
            atomic_save_npz(files.links, self.links.to_arrays())
            if self.predictor is not None:
                atomic_save_npz(files.rbf, self.predictor.to_arrays())
            atomic_write_json(
                files.manifest,
                {
                    "format": ModelFiles.FORMAT,
                    "format_version": ModelFiles.FORMAT_VERSION,
                    "package_version": __version__,
                    "has_rbf": self.predictor is not None,
                    "config": self.config.model_dump(mode="json"),
                    "summary": self.summary(),
                },
            )
        return target

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Model:
        """Load and validate a model directory written by :meth:`save`."""
        root = Path(path)
        files = ModelFiles(root)
        kind = file_kind(root)
        if kind == "missing":
            raise InputError("model directory not found", root)
        if kind != "directory":
            raise InputError("not a directory (a model is a directory)", root)
        meta_path = files.manifest
        inner = ModelFiles(root / "model").manifest
        if file_kind(meta_path) == "missing" and file_kind(inner) == "file":
            raise InputError(
                f"not a model directory (no model.json); it looks like a run directory: its "
                f"model is {root / 'model'}",
                root,
            )
        meta = load_json(meta_path)
        if not isinstance(meta, dict) or meta.get("format") != ModelFiles.FORMAT:
            raise InputError("not a subsymbolic model description", meta_path)
        check_format_version(
            meta.get("format_version"), ModelFiles.FORMAT_VERSION, "model format version", meta_path
        )
        if not isinstance(meta.get("config"), dict):
            raise InputError("missing 'config' section", meta_path)
        if not isinstance(meta.get("has_rbf", True), bool):
            raise InputError("'has_rbf' must be true or false", meta_path)
        config = config_from_dict(meta["config"], meta_path)
        experience = Experience.load(files.dataset)
        som = SelfOrganisingMap.from_arrays(load_npz(files.som), path=files.som)
        if (som.rows, som.cols) != (config.som.rows, config.som.cols):
            raise InputError(
                f"map is {som.rows}x{som.cols} but model.json's configuration says "
                f"{config.som.rows}x{config.som.cols}",
                files.som,
            )
        n_features = som.weights_.shape[1]
        if n_features != experience.n_sensors:
            raise InputError(
                f"map has {n_features} inputs but the dataset has {experience.n_sensors} sensors",
                files.som,
            )
        links = ActionLinks.from_arrays(
            load_npz(files.links), n_units=som.n_units, path=files.links,
            n_actions=experience.n_actions,
        )
        predictor = None
        if meta.get("has_rbf", True):
            rbf_path = files.rbf
            predictor = PerceptionPredictor.from_arrays(
                load_npz(rbf_path), path=rbf_path, n_features=n_features
            )
            if predictor.n_actions_ != experience.n_actions:
                raise InputError(
                    f"the predictor has {predictor.n_actions_} networks but the dataset has "
                    f"{experience.n_actions} actions (one network per action)",
                    rbf_path,
                )
        return cls(config, experience, som, links, predictor)


def distinct_perceptions(experience: Experience) -> np.ndarray:
    """Every perception of the exploration once: each ``before`` plus each ``after`` that is not
    the next triple's ``before`` (the last one, and those followed by a reset)."""
    before, after = experience.before, experience.after
    chained = np.zeros(len(before), dtype=bool)
    chained[:-1] = np.all(after[:-1] == before[1:], axis=1)
    return np.vstack([before, after[~chained]])


def train_model(
    experience: Experience,
    config: Config | None = None,
    *,
    seed: int | None = None,
    with_rbf: bool = True,
    training_curve: bool = True,
    progress: Callable[[str], None] | None = None,
) -> Model:
    """Train the map, build the action-links and train one RBF network per action.

    The actions are the dataset's (:attr:`~subsymbolic.experience.Experience.n_actions`: the
    sonar robot's four, or a Gymnasium environment's), and so are the links' action ids.

    Parameters
    ----------
    experience
        Perception-action-perception triples from :func:`subsymbolic.exploration.explore` or a log.
    config
        Map and RBF settings (defaults: the paper's).
    seed
        Root seed (default ``config.seed``); the map and the networks draw from their own phases.
    with_rbf
        Train the RBF predictors (needed by the RBF planner).
    training_curve
        Record every epoch's training RMS of the networks (Fig. 7's curves); False computes it
        for the kept weights only, a third less RBF training work for the same model otherwise
        (:class:`~subsymbolic.prediction.PerceptionPredictor`).
    progress
        Optional callback told the name of each phase as it starts, in the calling thread:
        ``"map"`` (the map, then the action-links from it), then ``"rbf"`` (the networks). The
        networks train while the map does, in threads of their own; the results do not depend
        on it (every part draws from its own stream).

    Examples
    --------
    >>> # model = train_model(explore_arena("lab", 2823, seed=1)); model.save("model/")
    """
    cfg = config or Config()
    root = cfg.seed if seed is None else int(seed)
    if experience.n_samples < 2:
        raise InputError(f"the dataset has {experience.n_samples} triple(s); at least 2 are needed")
    for name in ("before", "after"):  # the bound the model's readers apply to the map's weights
        values = getattr(experience, name)
        if values.size and float(np.max(np.abs(values))) > MAX_READING:
            row = int(np.argwhere(np.abs(values) > MAX_READING)[0, 0])
            raise InputError(
                f"the dataset's {name!r} readings reach {float(np.max(np.abs(values))):.3g} "
                f"(sample {row}); readings must be within +-{MAX_READING:.0e} (rescale them)"
            )
    som = SelfOrganisingMap.from_config(cfg.som, random_state=phase_rng(root, "som"))

    def map_and_links() -> ActionLinks:
        som.fit(distinct_perceptions(experience))
        return ActionLinks.from_experience(
            experience.before, experience.action, experience.after, som,
            n_actions=experience.n_actions,
        )

    if progress:
        progress("map")
    if not with_rbf:
        return Model(cfg, experience, som, map_and_links(), None)
    # The map and the networks draw from streams of their own and share nothing, so the map
    # (one thread) trains beside the networks (their own threads): the kernels release the GIL.
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="subsymbolic-map") as pool:
        links_future = pool.submit(map_and_links)
        try:
            if progress:
                progress("rbf")
            # a thread per network: their epoch counts are known only once trained, so with a
            # thread per core one core would idle while the other finishes the last network
            predictor = PerceptionPredictor(
                cfg.rbf,
                random_state=phase_rng(root, "rbf"),
                n_jobs=experience.n_actions,
                training_curve=training_curve,
            )
            predictor.fit(experience.before, experience.action, experience.after,
                          n_actions=experience.n_actions)
        except BaseException:
            links_future.cancel()
            raise
        links = links_future.result()
    return Model(cfg, experience, som, links, predictor)
