"""Fixtures shared across the test suite: a tiny configuration, dataset and model."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

from subsymbolic.config import Config, load_config
from tiny_setup import TINY_OVERRIDES


@pytest.fixture(scope="session")
def tiny_config() -> Config:
    """The tiny configuration."""
    return load_config(overrides=TINY_OVERRIDES)


@pytest.fixture(scope="session")
def tiny_model_dir(tmp_path_factory: pytest.TempPathFactory, tiny_config: Config) -> Path:
    """A model directory trained on a 500-step lab exploration (read-only for tests)."""
    from subsymbolic.exploration import explore_arena
    from subsymbolic.model import train_model

    experience = explore_arena(
        "lab", tiny_config.exploration.steps, seed=3, config=tiny_config.exploration
    )
    path = tmp_path_factory.mktemp("tiny") / "model"
    train_model(experience, tiny_config).save(path)
    return path
