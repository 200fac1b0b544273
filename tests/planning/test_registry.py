"""Planners as plug-ins: the registry, a pip-installed example package, an experiment with it."""

from __future__ import annotations

import base64
import hashlib
import os
import subprocess
import sys
import tomllib
import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from planning_helpers import grid_som

from subsymbolic.config import load_config
from subsymbolic.errors import InputError
from subsymbolic.planning import ActionLinks, Planner, make_planner, registry
from subsymbolic.plugins import BUILTIN_PLANNER_NAMES

FIXTURE = Path(__file__).resolve().parents[2] / "examples" / "plugin_planner"  # the example plug-in
REPO_SRC = Path(__file__).resolve().parents[2] / "src"


def build_wheel(project: Path, out_dir: Path) -> Path:
    """A wheel of the fixture project, packed here (no build backend, no network needed)."""
    meta = tomllib.loads((project / "pyproject.toml").read_text())["project"]
    name, version = meta["name"], meta["version"]
    dist = name.replace("-", "_")
    info = f"{dist}-{version}.dist-info"
    eps = meta["entry-points"]
    files: dict[str, bytes] = {}
    for path in sorted((project / "example_planner").rglob("*.py")):
        files[path.relative_to(project).as_posix()] = path.read_bytes()
    files[f"{info}/METADATA"] = (
        f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n"
        f"Summary: {meta['description']}\n"
    ).encode()
    files[f"{info}/WHEEL"] = (
        b"Wheel-Version: 1.0\nGenerator: test_registry\nRoot-Is-Purelib: true\nTag: py3-none-any\n"
    )
    files[f"{info}/entry_points.txt"] = "".join(
        f"[{group}]\n" + "".join(f"{k} = {v}\n" for k, v in items.items()) + "\n"
        for group, items in eps.items()
    ).encode()
    record = []
    for arc, data in files.items():
        digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
        record.append(f"{arc},sha256={digest},{len(data)}")
    record.append(f"{info}/RECORD,,")
    files[f"{info}/RECORD"] = ("\n".join(record) + "\n").encode()
    wheel = out_dir / f"{dist}-{version}-py3-none-any.whl"
    with zipfile.ZipFile(wheel, "w") as zf:
        for arc, data in files.items():
            zf.writestr(arc, data)
    return wheel


@pytest.fixture(scope="module")
def plugin_site(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """The example package pip-installed into a private directory, put on ``sys.path``."""
    root = tmp_path_factory.mktemp("plugin")
    wheel = build_wheel(FIXTURE, root)
    site = root / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index",
         "--disable-pip-version-check", "--target", str(site), str(wheel)],
        check=True,
    )
    sys.path.insert(0, str(site))
    registry.clear_cache()
    try:
        yield site
    finally:
        sys.path.remove(str(site))
        for mod in [m for m in sys.modules if m == "example_planner" or m.startswith("example_p")]:
            del sys.modules[mod]
        registry.clear_cache()


def cli(args: list[str], site: Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), str(REPO_SRC)]))
    return subprocess.run(
        [sys.executable, "-m", "subsymbolic", *args],
        capture_output=True, text=True, env=env, cwd=cwd, timeout=240,
    )


def test_builtins_in_order_and_usable() -> None:
    names = registry.planner_names()
    assert names[:6] == (
        "original", "neighbourhood", "rbf", "counted", "counted_known", "uncounted"
    )
    links = ActionLinks.from_units([0, 1], [0, 0], [1, 2], n_units=4)
    for name in ("original", "neighbourhood", "counted", "counted_known", "uncounted"):
        planner = make_planner(name, grid_som(1, 4), links)
        assert isinstance(planner, Planner) and planner.name == name
        assert planner.plan_units(0, 2, np.random.default_rng(0)).actions == (0, 0)
    with pytest.raises(InputError, match="needs a perception predictor"):
        make_planner("rbf", grid_som(1, 4), links)
    assert all(e.description for e in registry.BUILTIN_PLANNERS)
    assert tuple(e.name for e in registry.BUILTIN_PLANNERS) == BUILTIN_PLANNER_NAMES


def test_unknown_names_are_refused_naming_the_choices() -> None:
    with pytest.raises(InputError, match=r"unknown planner 'astar'.*counted"):
        registry.planner_entry("astar")
    with pytest.raises(InputError, match=r"experiment\.planners.*unknown planner\(s\) 'astar'"):
        load_config(overrides=['experiment.planners=["original", "astar"]'])
    cfg = load_config(overrides=['experiment.planners=["original", "counted", "uncounted"]'])
    assert cfg.experiment.planners == ("original", "counted", "uncounted")


def test_broken_and_clashing_plug_ins_are_listed_not_fatal(tmp_path: Path) -> None:
    site = tmp_path / "site"
    for dist, eps in (("broken", "nowhere = no_such_module:make\n"),
                      ("clash", "counted = example_planner:make\n")):
        info = site / f"{dist}-0.1.dist-info"
        info.mkdir(parents=True)
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
        (info / "entry_points.txt").write_text(f"[subsymbolic.planners]\n{eps}")
    sys.path.insert(0, str(site))
    registry.clear_cache()
    try:
        entries = {e.name: e for e in registry.available_planners()}
        assert "no_such_module" in (entries["nowhere"].error or "")
        assert "nowhere" not in registry.planner_names()
        counted = [e for e in registry.available_planners() if e.name == "counted"]
        assert counted[0].builtin and counted[0].error is None  # the built-in wins
        assert "shadowed by the built-in" in (counted[1].error or "")
        assert registry.planner_entry("counted").builtin
        with pytest.raises(InputError, match=r"cannot be used.*no_such_module"):
            links = ActionLinks.from_units([0], [0], [1], n_units=4)
            make_planner("nowhere", grid_som(1, 4), links)
    finally:
        sys.path.remove(str(site))
        registry.clear_cache()


def test_a_factory_must_return_a_planner(monkeypatch: pytest.MonkeyPatch) -> None:
    from subsymbolic.plugins import CATALOGUE, Plugin

    bad = Plugin("bad", "plug-in test", factory=lambda inputs: object())
    monkeypatch.setattr(CATALOGUE, "_plugins", (bad,))
    with pytest.raises(InputError, match=r"returned object, not a subsymbolic\.planning\.Planner"):
        make_planner("bad", grid_som(1, 4), ActionLinks.from_units([0], [0], [1], n_units=4))


def test_installed_plug_in_is_registered_and_plans(plugin_site: Path) -> None:
    entry = registry.planner_entry("most_seen")
    assert not entry.builtin and "subsymbolic-example-planner 0.1.0" in entry.origin
    assert entry.description.startswith("Shortest chain of links")
    # the link seen twice wins over the one seen once
    links = ActionLinks.from_units([0, 0, 0, 1], [0, 1, 1, 2], [1, 1, 1, 2], n_units=4)
    planner = make_planner("most_seen", grid_som(1, 4), links)
    plan = planner.plan_units(0, 2, np.random.default_rng(0))
    assert plan is not None and plan.actions == (1, 2)
    cfg = load_config(overrides=['experiment.planners=["original", "most_seen"]'])
    assert cfg.experiment.planners == ("original", "most_seen")


@pytest.mark.slow
def test_plug_in_listed_and_run_in_an_experiment_from_the_command_line(
    plugin_site: Path, tmp_path: Path
) -> None:
    listing = cli(["planners"], plugin_site, tmp_path)
    assert listing.returncode == 0, listing.stderr
    assert "most_seen" in listing.stdout and "1 plug-in" in listing.stdout
    from tiny_setup import TINY_OVERRIDES

    sets = [a for o in TINY_OVERRIDES for a in ("--set", o)]
    sets += ["--set", 'experiment.planners=["original", "most_seen"]', "--set", "experiment.runs=1"]
    run = cli(["experiment", str(tmp_path / "run"), "--executor", "serial", *sets],
              plugin_site, tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "4 of 4 in the store" in run.stdout.replace("\n", " ")
    export = cli(["export", str(tmp_path / "run"), "-o", str(tmp_path / "r.csv")],
                 plugin_site, tmp_path)
    assert export.returncode == 0, export.stderr
    rows = (tmp_path / "r.csv").read_text().splitlines()
    assert sum(",most_seen," in r for r in rows) == 2
    # without the plug-in on the path, the same configuration is refused in one line
    gone = subprocess.run(
        [sys.executable, "-m", "subsymbolic", "config", "show", "--set",
         'experiment.planners=["most_seen"]'],
        capture_output=True, text=True, cwd=tmp_path, timeout=120,
        env=dict(os.environ, PYTHONPATH=str(REPO_SRC)),
    )
    assert gone.returncode == 2 and "unknown planner(s) 'most_seen'" in gone.stderr
    assert "Traceback" not in gone.stderr


def test_planners_command_lists_the_built_ins() -> None:
    from cli_helpers import invoke_ok

    out = invoke_ok(["planners"])
    for name in BUILTIN_PLANNER_NAMES:
        assert name in out
    assert "rbf_random" in out and "rbf_oracle" in out
    assert "8 built-in" in out and "subsymbolic.planners" in out
