"""Keyword arguments for ``gymnasium.make``, checked before the environment sees them.

``--env-arg key=value`` values arrive as TOML scalars. :func:`check_env_kwargs` refuses, with
one line naming ``--env-arg``:

* Gymnasium's own keywords out of range: ``render_mode`` other than ``None``/``"rgb_array"`` (a
  window cannot be drawn by a command), ``max_episode_steps`` that is not a whole number >= 1,
  ``disable_env_checker`` that is not a boolean;
* a number that is not finite (``nan``, ``inf``), anywhere in a value;
* a keyword the environment's constructor does not take (where its signature is known and
  has no ``**kwargs``), and a value of the wrong type for a parameter annotated (or defaulted)
  as ``bool``, ``int``, ``float`` or ``str`` (optionally ``| None``).

Examples
--------
>>> check_env_kwargs("CartPole-v1", {"sutton_barto_reward": True})
{'sutton_barto_reward': True}
>>> check_env_kwargs("CartPole-v1", {"render_mode": "human"})
Traceback (most recent call last):
...
subsymbolic.errors.InputError: --env-arg: render_mode must be None or 'rgb_array' (a command \
draws no window), got 'human'
"""

from __future__ import annotations

import importlib
import inspect
import math
from collections.abc import Mapping
from typing import Any, Final

from subsymbolic.errors import InputError

__all__ = ["RENDER_MODES", "check_env_kwargs"]

#: The render modes a command may ask for (None: no rendering).
RENDER_MODES: Final = (None, "rgb_array")
#: Keywords of ``gymnasium.make`` itself (not the environment's constructor).
_MAKE_KEYWORDS: Final = ("max_episode_steps", "render_mode", "disable_env_checker", "autoreset")
_TYPES: Final = {"bool": bool, "int": int, "float": float, "str": str}


def _finite(value: Any) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, list | tuple):
        return all(_finite(v) for v in value)
    if isinstance(value, dict):
        return all(_finite(v) for v in value.values())
    return True


def _fits(value: Any, kinds: set[str]) -> bool:
    """Whether ``value`` is of one of the simple annotation kinds (``"float"``, ``"None"``...)."""
    if value is None:
        return "None" in kinds
    if isinstance(value, bool):
        return "bool" in kinds
    if isinstance(value, int):
        return "int" in kinds or "float" in kinds
    if isinstance(value, float):
        return "float" in kinds
    if isinstance(value, str):
        return "str" in kinds
    return False


def _kinds(param: inspect.Parameter) -> set[str] | None:
    """The simple kinds a parameter takes, or None where its annotation is anything else."""
    annotation = param.annotation
    if annotation is inspect.Parameter.empty:
        default = param.default
        if isinstance(default, bool):
            return {"bool"}
        return None
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", "")
    parts = {p.strip() for p in str(text).split("|")}
    if not parts or not parts <= {*_TYPES, "None"}:
        return None
    return parts


def _constructor(env_id: str) -> inspect.Signature | None:
    """The environment's constructor signature, where Gymnasium's registry resolves it."""
    import gymnasium

    try:
        entry = gymnasium.registry[env_id].entry_point if env_id in gymnasium.registry else None
        if isinstance(entry, str):
            module, _, attr = entry.partition(":")
            entry = getattr(importlib.import_module(module), attr)
        if entry is None:
            return None
        return inspect.signature(entry.__init__ if inspect.isclass(entry) else entry)
    except Exception:  # a foreign registry entry: checked by gymnasium.make itself
        return None


def check_env_kwargs(env_id: str, kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """``kwargs`` checked for ``gymnasium.make(env_id, **kwargs)`` (see the module's rules).

    Raises
    ------
    InputError
        Naming ``--env-arg`` and the key.
    """
    out = dict(kwargs)
    for key, value in out.items():
        if not _finite(value):
            raise InputError(f"{key} must be a finite number, got {value!r}", "--env-arg")
    if "render_mode" in out and out["render_mode"] not in RENDER_MODES:
        raise InputError(
            f"render_mode must be None or 'rgb_array' (a command draws no window), got "
            f"{out['render_mode']!r}",
            "--env-arg",
        )
    steps = out.get("max_episode_steps")
    if "max_episode_steps" in out and (
        isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= 10**9
    ):
        raise InputError(
            f"max_episode_steps must be a whole number 1..{10**9}, got {steps!r}", "--env-arg"
        )
    for key in ("disable_env_checker", "autoreset"):
        if key in out and not isinstance(out[key], bool):
            raise InputError(f"{key} must be true or false, got {out[key]!r}", "--env-arg")
    signature = _constructor(env_id)
    if signature is None:
        return out
    params = {n: p for n, p in signature.parameters.items() if n != "self"}
    open_ended = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())
    for key, value in out.items():
        if key in _MAKE_KEYWORDS and key not in params:
            continue
        param = params.get(key)
        if param is None:
            if open_ended:
                continue
            names = ", ".join(n for n, p in params.items()
                              if p.kind is not inspect.Parameter.VAR_POSITIONAL) or "none"
            raise InputError(
                f"{env_id} takes no argument {key!r} (its arguments: {names})", "--env-arg"
            )
        kinds = _kinds(param)
        if kinds is not None and not _fits(value, kinds):
            raise InputError(
                f"{key} must be {' or '.join(sorted(kinds))} for {env_id}, got {value!r}",
                "--env-arg",
            )
    return out
