"""Shared helpers of the dataset tests (test_experience, test_robot_log)."""

from __future__ import annotations

from typing import Any

import numpy as np

from subsymbolic.experience import ARRAY_NAMES, Experience


def make_experience(n: int = 5, s: int = 16, seed: int = 0, **meta: Any) -> Experience:
    rng = np.random.default_rng(seed)
    return Experience(
        before=rng.uniform(0.15, 5.0, (n, s)),
        action=rng.integers(0, 4, n),
        after=rng.uniform(0.15, 5.0, (n, s)),
        pose_before=rng.uniform(0, 3, (n, 3)),
        pose_after=rng.uniform(0, 3, (n, 3)),
        reset=rng.random(n) < 0.2,
        duration_s=rng.uniform(1, 4, n),
        metadata={"source": "simulation", **meta},
    )


def assert_same(a: Experience, b: Experience) -> None:
    for name in ARRAY_NAMES:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype, name
        np.testing.assert_array_equal(x, y, err_msg=name)
