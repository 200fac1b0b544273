"""A study's design: conditions (configuration overrides), the ``--vary`` grammar, and seeds.

A *condition* is a named set of configuration overrides (``{"som.rows": 15, "som.cols": 15}``);
:func:`parse_vary` reads one ``--vary`` factor, :func:`grid` crosses factors into conditions, and
:func:`study_seeds` derives the seeds of a study's cells from one root seed.

Seeds
-----
Each seed is the root seed of one cell's pipeline (``Config.seed``). :func:`study_seeds` derives
``n`` of them from the study's root seed: the first *is* the root seed (so a condition that
changes nothing gives exactly ``subsymbolic reproduce``'s run of that seed), and seed ``i >= 1``
is the first 32-bit word of ``SeedSequence(root, spawn_key=(STUDY_SPAWN_KEY, i))``. That key is
two elements long, so it never meets the one-element phase keys of :mod:`subsymbolic.seeding` nor
the three-element run keys.

Examples
--------
>>> conds = grid([parse_vary("som.rows,som.cols=10,10;15,15")])
>>> [c.name for c in conds]
['som.rows=10, som.cols=10', 'som.rows=15, som.cols=15']
"""

from __future__ import annotations

import itertools
import json
import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Final, cast

from subsymbolic.errors import InputError, check_digits
from subsymbolic.seeding import study_seed

__all__ = [
    "MAX_CELLS",
    "Condition",
    "Factor",
    "apply_condition",
    "grid",
    "parse_vary",
    "slug",
    "study_seeds",
]

#: The most cells (conditions x seeds) one study may have.
MAX_CELLS: Final = 10_000


# -- seeds ----------------------------------------------------------------------------------------


def study_seeds(root_seed: int, n: int) -> list[int]:
    """``n`` distinct root seeds for a study's cells, derived from ``root_seed``.

    The first is ``root_seed`` itself; then :func:`subsymbolic.seeding.study_seed` ``(root_seed,
    i)`` for ``i = 1, 2, ...`` (the first 32-bit word of ``SeedSequence(root_seed,
    spawn_key=(STUDY_SPAWN_KEY, i))``), repeats skipped.

    Examples
    --------
    >>> s = study_seeds(20031, 3)
    >>> s[0], len(set(s)), s == study_seeds(20031, 3)
    (20031, 3, True)
    """
    if isinstance(root_seed, bool) or not isinstance(root_seed, int) or root_seed < 0:
        raise InputError(
            f"the root seed must be a non-negative integer, got {root_seed!r}", "--seed"
        )
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_CELLS:
        raise InputError(f"the number of seeds must be 1..{MAX_CELLS}, got {n!r}", "--seeds")
    seeds = [int(root_seed)]
    i = 1
    while len(seeds) < n:
        value = study_seed(root_seed, i)
        if value not in seeds:
            seeds.append(value)
        i += 1
    return seeds


# -- conditions -----------------------------------------------------------------------------------


def _plain_value(value: Any, where: str) -> Any:
    """A JSON-able copy of an override value (TOML scalars and lists)."""
    if isinstance(value, bool | int | float | str) or value is None:
        if isinstance(value, float) and not math.isfinite(value):
            raise InputError(f"{where}: value {value!r} is not finite")
        return value
    if isinstance(value, list | tuple):
        return [_plain_value(v, where) for v in value]
    raise InputError(f"{where}: value {value!r} is not a number, string, boolean or list")


def _check_key(key: str, where: str) -> str:
    if not isinstance(key, str) or not key or any(not p.isidentifier() for p in key.split(".")):
        raise InputError(f"{where}: {key!r} is not a configuration key like som.rows")
    if key == "seed":
        raise InputError(f"{where}: the seed is not a condition; give the seeds with --seeds")
    return key


def _value_text(value: Any) -> str:
    if isinstance(value, str):
        return value
    return json.dumps(value)


@dataclass(frozen=True)
class Condition:
    """A named set of configuration overrides: one column of a study.

    Parameters
    ----------
    name
        A label, unique within the study.
    overrides
        Dotted configuration keys and their values (``{"som.rows": 15}``), applied to the study's
        base configuration. A mapping is accepted and stored as a tuple of pairs.
    levels
        Optional coordinates of the condition in the study's design, ``(factor, level)`` pairs
        such as ``(("som.rows, som.cols", "15, 15"),)``; tables and the figure group by them. With
        none, the figure puts the conditions side by side by name.

    Examples
    --------
    >>> c = Condition("big map", {"som.rows": 40, "som.cols": 40})
    >>> c.overrides
    (('som.rows', 40), ('som.cols', 40))
    """

    name: str
    overrides: tuple[tuple[str, Any], ...] | Mapping[str, Any] = ()
    levels: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise InputError(f"a study condition needs a non-empty name, got {self.name!r}")
        pairs = (
            list(self.overrides.items())
            if isinstance(self.overrides, Mapping)
            else list(self.overrides)
        )
        where = f"condition {self.name!r}"
        clean: list[tuple[str, Any]] = []
        for item in pairs:
            if not isinstance(item, tuple | list) or len(item) != 2:
                raise InputError(f"{where}: overrides must be (key, value) pairs, got {item!r}")
            key = _check_key(item[0], where)
            if key in (k for k, _ in clean):
                raise InputError(f"{where}: key {key!r} is set twice")
            clean.append((key, _plain_value(item[1], where)))
        object.__setattr__(self, "overrides", tuple(clean))
        levels = tuple((str(f), str(v)) for f, v in self.levels)
        object.__setattr__(self, "levels", levels)

    def pairs(self) -> tuple[tuple[str, Any], ...]:
        """The overrides as ``(key, value)`` pairs, in order."""
        return cast(tuple[tuple[str, Any], ...], self.overrides)

    def as_dict(self) -> dict[str, Any]:
        """The overrides as a dict."""
        return dict(self.pairs())

    def to_json(self) -> dict[str, Any]:
        """A JSON-able description (as stored in ``study.json``)."""
        return {
            "name": self.name,
            "overrides": [[k, v] for k, v in self.pairs()],
            "levels": [list(lv) for lv in self.levels],
        }

    @classmethod
    def from_json(cls, data: Any) -> Condition:
        """Read :meth:`to_json`'s form back."""
        if not isinstance(data, dict):
            raise InputError("a condition must be a JSON object")
        overrides = data.get("overrides", [])
        levels = data.get("levels", [])
        if not isinstance(overrides, list) or not isinstance(levels, list):
            raise InputError("a condition's overrides and levels must be lists")
        return cls(
            str(data.get("name", "")),
            tuple((p[0], p[1]) for p in overrides if isinstance(p, list) and len(p) == 2),
            tuple((lv[0], lv[1]) for lv in levels if isinstance(lv, list) and len(lv) == 2),
        )


@dataclass(frozen=True)
class Factor:
    """One varied setting: one or more keys that change together, and their levels.

    Examples
    --------
    >>> f = Factor(("som.rows", "som.cols"), ((10, 10), (15, 15)))
    >>> f.label, f.level_label(1)
    ('som.rows, som.cols', '15, 15')
    """

    keys: tuple[str, ...]
    levels: tuple[tuple[Any, ...], ...]

    def __post_init__(self) -> None:
        where = f"--vary {','.join(self.keys)}"
        if not self.keys:
            raise InputError(f"{where}: no key given")
        for key in self.keys:
            _check_key(key, where)
        if len(set(self.keys)) != len(self.keys):
            raise InputError(f"{where}: a key is named twice")
        if not self.levels:
            raise InputError(f"{where}: no values given")
        clean = []
        for level in self.levels:
            if len(level) != len(self.keys):
                raise InputError(
                    f"{where}: a level has {len(level)} values for {len(self.keys)} keys"
                )
            clean.append(tuple(_plain_value(v, where) for v in level))
        texts = [json.dumps(lv) for lv in clean]
        if len(set(texts)) != len(texts):
            raise InputError(f"{where}: a value is given twice")
        object.__setattr__(self, "levels", tuple(clean))

    @property
    def label(self) -> str:
        """The keys, as a column or axis label."""
        return ", ".join(self.keys)

    def level_label(self, i: int) -> str:
        """Level ``i``'s values, as text."""
        return ", ".join(_value_text(v) for v in self.levels[i])


def _parse_value(text: str) -> Any:
    """A value as TOML (``15``, ``0.5``, ``true``, ``"x"``, ``[1, 2]``), else the bare word."""
    raw = check_digits(text.strip(), "the value", "--vary")  # before TOML's int()
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw
    except RecursionError:
        raise InputError(f"the value {raw[:24]!r}... is nested too deeply", "--vary") from None


def parse_vary(text: str) -> Factor:
    """Parse one ``--vary`` option.

    ``KEY=V1,V2,...`` varies one key. ``KEY1,KEY2=A1,A2;B1,B2`` varies several keys together
    (paired): levels are separated by ``;`` and each has one value per key, or one value for all
    keys (``som.rows,som.cols=10;15``). With one key, ``;`` may separate levels too (for values
    that contain commas, such as lists). Values are read as TOML, else as bare words.

    Raises
    ------
    InputError
        Naming ``--vary`` and what is wrong.

    Examples
    --------
    >>> parse_vary("som.rows=10,15").levels
    ((10,), (15,))
    >>> parse_vary("som.rows,som.cols=10,10;15,15").levels
    ((10, 10), (15, 15))
    >>> parse_vary("som.rows,som.cols=10;15").levels
    ((10, 10), (15, 15))
    """
    example = "e.g. --vary som.rows=10,15 or --vary 'som.rows,som.cols=10,10;15,15'"
    if "=" not in text:
        raise InputError(f"{text!r} is not KEY=VALUES ({example})", "--vary")
    keys_text, values_text = text.split("=", 1)
    keys = tuple(k.strip() for k in keys_text.split(","))
    if not all(keys):
        raise InputError(f"{text!r} has an empty key ({example})", "--vary")
    for key in keys:
        if any(not p.isidentifier() for p in key.split(".")):
            raise InputError(
                f"{text!r}: {key!r} is not a configuration key like som.rows", "--vary"
            )
    if not values_text.strip():
        raise InputError(f"{text!r} gives no values ({example})", "--vary")
    if len(keys) == 1:
        parts = values_text.split(";") if ";" in values_text else values_text.split(",")
        if any(not p.strip() for p in parts):
            raise InputError(f"{text!r} has an empty value ({example})", "--vary")
        levels = tuple((_parse_value(p),) for p in parts)
    else:
        groups = values_text.split(";")
        levels_list = []
        for group in groups:
            values = [v.strip() for v in group.split(",")]
            if any(not v for v in values):
                raise InputError(f"{text!r} has an empty value ({example})", "--vary")
            if len(values) == 1:
                values = values * len(keys)
            if len(values) != len(keys):
                raise InputError(
                    f"{text!r}: level {group.strip()!r} has {len(values)} values for "
                    f"{len(keys)} keys (separate levels with ';', one value per key or one for "
                    f"all: {example})",
                    "--vary",
                )
            levels_list.append(tuple(_parse_value(v) for v in values))
        levels = tuple(levels_list)
    try:
        return Factor(keys, levels)
    except InputError as e:
        raise InputError(f"{text!r}: {e.message.split(': ', 1)[-1]}", "--vary") from None


def grid(factors: Sequence[Factor]) -> list[Condition]:
    """Every combination of the factors' levels, as conditions (the last factor varies fastest).

    No factor gives one condition, ``"base"``, that overrides nothing.

    Examples
    --------
    >>> cs = grid([parse_vary("som.rows=10,15"), parse_vary("exploration.steps=900,2823")])
    >>> len(cs), cs[1].name
    (4, 'som.rows=10, exploration.steps=2823')
    """
    if not factors:
        return [Condition("base")]
    size = math.prod(len(f.levels) for f in factors)  # known before one condition is built
    if size > MAX_CELLS:
        raise InputError(
            f"the factors give {size} conditions ({' x '.join(str(len(f.levels)) for f in factors)}"
            f"), more than the {MAX_CELLS} cells a study may have; vary fewer keys or levels",
            "--vary",
        )
    seen: set[str] = set()
    for f in factors:
        for key in f.keys:
            if key in seen:
                raise InputError(f"key {key!r} is varied twice", "--vary")
            seen.add(key)
    conditions = []
    for idx in itertools.product(*(range(len(f.levels)) for f in factors)):
        overrides: list[tuple[str, Any]] = []
        levels: list[tuple[str, str]] = []
        for f, i in zip(factors, idx, strict=True):
            overrides += list(zip(f.keys, f.levels[i], strict=True))
            levels.append((f.label, f.level_label(i)))
        name = ", ".join(f"{k}={_value_text(v)}" for k, v in overrides)
        conditions.append(Condition(name, tuple(overrides), tuple(levels)))
    return conditions


# -- configurations -------------------------------------------------------------------------------


def apply_condition(base: dict[str, Any], condition: Condition) -> dict[str, Any]:
    """``base`` (a configuration tree) with the condition's overrides set; keys must exist."""
    tree = json.loads(json.dumps(base))
    where = f"condition {condition.name!r}"
    for key, value in condition.pairs():
        node = tree
        parts = key.split(".")
        for depth, part in enumerate(parts):
            if not isinstance(node, dict) or part not in node:
                known = ", ".join(sorted(node)) if isinstance(node, dict) else ""
                section = ".".join(parts[:depth]) or "the configuration"
                raise InputError(
                    f"{where}: unknown configuration key {key!r} ({section} has: {known})"
                )
            if depth == len(parts) - 1:
                if isinstance(node[part], dict):
                    raise InputError(f"{where}: {key!r} is a section, not a value")
                node[part] = value
            else:
                node = node[part]
    return tree


def slug(text: str, limit: int = 60) -> str:
    """``text`` as a folder name: runs of other characters than letters, digits, ``._-`` as
    one ``-``, at most ``limit`` characters.

    Examples
    --------
    >>> slug("som.rows=15, som.cols=15")
    'som.rows-15-som.cols-15'
    """
    name = re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip("-.")
    return name[:limit].rstrip("-.") or "base"


