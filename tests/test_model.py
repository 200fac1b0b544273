"""The model directory: training, atomic saving, validated loading."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from subsymbolic.config import Config
from subsymbolic.errors import InputError
from subsymbolic.model import Model, distinct_perceptions


def test_round_trip_keeps_everything(tiny_model_dir: Path) -> None:
    model = Model.load(tiny_model_dir)
    again_dir = tiny_model_dir.parent / "again"
    model.save(again_dir)
    again = Model.load(again_dir)
    np.testing.assert_array_equal(model.som.weights_, again.som.weights_)
    np.testing.assert_array_equal(model.links.source, again.links.source)
    np.testing.assert_array_equal(model.links.target, again.links.target)
    assert model.predictor is not None and again.predictor is not None
    x = model.experience.after[:5]
    for action in range(4):
        np.testing.assert_allclose(
            model.predictor.predict(action, x), again.predictor.predict(action, x)
        )
    assert again.config == model.config


def test_summary_reports_map_links_and_rbf(tiny_model_dir: Path) -> None:
    summary = Model.load(tiny_model_dir).summary()
    assert summary["map"] == "8x8"
    assert summary["quantisation_error_m"] > 0
    assert 0.0 <= summary["topographic_error"] <= 1.0
    assert summary["links"] > 0
    assert [row["action"] for row in summary["rbf"]] == ["forward", "backward", "left", "right"]


def test_distinct_perceptions_counts_each_perception_once(tiny_model_dir: Path) -> None:
    exp = Model.load(tiny_model_dir).experience
    X = distinct_perceptions(exp)
    # one perception per step plus one after every chain break (resets) and the last
    assert len(X) == exp.n_samples + 1 + int(exp.reset[1:].sum())


@pytest.mark.parametrize(
    "missing", ["model.json", "som.npz", "links.npz", "rbf.npz", "dataset.npz"]
)
def test_missing_file_is_named(tiny_model_dir: Path, tmp_path: Path, missing: str) -> None:
    broken = tmp_path / "m"
    shutil.copytree(tiny_model_dir, broken)
    (broken / missing).unlink()
    with pytest.raises(InputError, match=missing.replace(".", r"\.")):
        Model.load(broken)


def test_corrupt_file_is_named(tiny_model_dir: Path, tmp_path: Path) -> None:
    broken = tmp_path / "m"
    shutil.copytree(tiny_model_dir, broken)
    data = (broken / "som.npz").read_bytes()
    (broken / "som.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match=r"som\.npz"):
        Model.load(broken)


@pytest.mark.parametrize("version", [99, True, 1.0, "1"])
def test_wrong_format_version_refused(
    tiny_model_dir: Path, tmp_path: Path, version: object
) -> None:
    """Strict: ``true`` and ``1.0`` equal 1 in Python but are not the integer version 1."""
    broken = tmp_path / "m"
    shutil.copytree(tiny_model_dir, broken)
    meta = json.loads((broken / "model.json").read_text())
    meta["format_version"] = version
    (broken / "model.json").write_text(json.dumps(meta))
    with pytest.raises(InputError, match=r"model\.json.*format version"):
        Model.load(broken)


def test_map_input_size_must_match_dataset(tiny_model_dir: Path, tmp_path: Path) -> None:
    from subsymbolic.exploration import Experience

    broken = tmp_path / "m"
    shutil.copytree(tiny_model_dir, broken)
    exp = Experience.load(broken / "dataset.npz")
    arrays = exp.arrays()
    for name in ("before", "after"):
        arrays[name] = arrays[name][:, :8]
    meta = dict(exp.metadata)
    meta["n_sensors"] = 8
    Experience(**arrays, metadata=meta).save(broken / "dataset.npz")
    with pytest.raises(InputError, match="inputs"):
        Model.load(broken)


def test_save_over_existing_model_is_atomic(tiny_model_dir: Path, tmp_path: Path) -> None:
    target = tmp_path / "m"
    model = Model.load(tiny_model_dir)
    model.save(target)
    model.save(target)  # replacing a complete model leaves a complete model, no leftovers
    Model.load(target)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m"]


def test_the_map_trained_beside_the_networks_is_the_map_trained_alone(
    tiny_model_dir: Path, tiny_config: Config
) -> None:
    # train_model fits the map in a thread while the networks train: the map, the links and
    # the networks must be those of each part trained on its own
    from subsymbolic.model import train_model
    from subsymbolic.perception import SelfOrganisingMap
    from subsymbolic.prediction import PerceptionPredictor
    from subsymbolic.seeding import phase_rng

    model = Model.load(tiny_model_dir)
    exp = model.experience
    told: list[str] = []
    both = train_model(exp, tiny_config, progress=told.append)
    assert told == ["map", "rbf"]
    alone = SelfOrganisingMap.from_config(
        tiny_config.som, random_state=phase_rng(tiny_config.seed, "som")
    ).fit(distinct_perceptions(exp))
    np.testing.assert_array_equal(both.som.weights_, alone.weights_)
    map_only = train_model(exp, tiny_config, with_rbf=False)
    np.testing.assert_array_equal(map_only.som.weights_, alone.weights_)
    for field in ("source", "action", "target", "count"):
        np.testing.assert_array_equal(getattr(map_only.links, field), getattr(both.links, field))
    assert map_only.predictor is None
    networks = PerceptionPredictor.from_config(
        tiny_config.rbf, random_state=phase_rng(tiny_config.seed, "rbf")
    ).fit(exp.before, exp.action, exp.after).networks_
    assert both.predictor is not None
    for net, ref in zip(both.predictor.networks_, networks, strict=True):
        np.testing.assert_array_equal(net.weights_, ref.weights_)
        np.testing.assert_array_equal(net.centres_, ref.centres_)
