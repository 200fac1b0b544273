"""The scripts of ``examples/`` run as a user runs them, at their small sizes, and do their job."""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path
from types import ModuleType

from subsymbolic import Experience, Model, RunDirectory
from subsymbolic.presets import QUICK_OVERRIDES

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
REASONS = r"goal|no-plan|timeout"  # RunRecord.reason: why a run ended


def run_example(
    script: Path, args: list[str], cwd: Path, extra_path: Path | None = None
) -> subprocess.CompletedProcess[str]:
    """``python SCRIPT ARGS`` in ``cwd`` (a user's shell: the installed package, Agg figures)."""
    env = dict(os.environ, MPLBACKEND="Agg")
    if extra_path is not None:
        env["PYTHONPATH"] = os.pathsep.join(
            p for p in (str(extra_path), env.get("PYTHONPATH", "")) if p
        )
    return subprocess.run(
        [sys.executable, str(script), *args],
        capture_output=True, text=True, cwd=cwd, env=env, timeout=180, check=False,
    )


def load_script(path: Path) -> ModuleType:
    """Import an example script as a module (its ``main`` does not run)."""
    spec = importlib.util.spec_from_file_location(path.stem, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_sample_log_is_the_fixture_and_imports() -> None:
    sample = EXAMPLES / "magellan_log.csv"
    fixture = ROOT / "tests" / "fixtures" / "exploration" / "magellan_log.csv"
    assert sample.read_bytes() == fixture.read_bytes()
    experience = Experience.from_csv(sample)
    assert len(experience) > 0
    assert experience.metadata["source"] == "csv"


def test_reproduce_quick(tmp_path: Path) -> None:
    script = EXAMPLES / "reproduce_quick.py"
    # the example's settings are those of `subsymbolic reproduce --quick`
    assert load_script(script).QUICK == list(QUICK_OVERRIDES)
    out = tmp_path / "quick"
    done = run_example(script, ["--out", str(out)], cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    run_dir = RunDirectory(out)
    cfg = run_dir.config.experiment
    total = cfg.tasks * cfg.runs * len(cfg.planners)
    assert f"{total} runs made now, {total} in {out}" in done.stdout
    assert run_dir.count() == total
    for planner in cfg.planners:
        line = re.search(rf"^{planner}: (\d+) of (\d+) runs reached the goal$", done.stdout, re.M)
        assert line is not None, done.stdout
        assert int(line[2]) == cfg.tasks * cfg.runs and int(line[1]) <= int(line[2])
    html = run_dir.report_html_path.read_text(encoding="utf-8")
    assert f"report: {run_dir.report_html_path}" in done.stdout
    assert "smoke" in html.lower()  # the quick configuration's report says it is a smoke run
    assert (run_dir.figures_dir / "fig8_failure.png").stat().st_size > 0


def test_user_arena(tmp_path: Path) -> None:
    script = EXAMPLES / "user_arena" / "explore_and_plan.py"
    out = tmp_path / "model"
    done = run_example(script, ["--out", str(out), "--tasks", "2"], cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "arena two_rooms: Two rooms joined by a doorway" in done.stdout
    assert "explored: 1200 perception-action-perception triples" in done.stdout
    model = Model.load(out)  # the saved model is a model directory the CLI can read
    assert Path(model.config.arena).name == "two_rooms.toml"
    assert (model.som.rows, model.som.cols) == (12, 12) and model.predictor is not None
    assert f"{model.links.n_links} action-links" in done.stdout
    tasks = re.findall(r"^task \d: start ([\d.]+),([\d.]+),\d+, goal ([\d.]+),([\d.]+),\d+$",
                       done.stdout, re.M)
    assert len(tasks) == 2
    for xs, ys, xg, yg in tasks:  # inside the arena's task area, x 2.9-4.6 m, y 0.4-1.6 m
        assert all(2.9 <= float(x) <= 4.6 for x in (xs, xg))
        assert all(0.4 <= float(y) <= 1.6 for y in (ys, yg))
    outcomes = re.findall(
        rf"^  (original|neighbourhood|rbf): complete=(True|False) reason=({REASONS}) "
        r"actions=\d+$", done.stdout, re.M,
    )
    assert [o[0] for o in outcomes] == ["original", "neighbourhood", "rbf"] * 2, done.stdout
    assert all((complete == "True") == (reason == "goal") for _, complete, reason in outcomes)


def plugin_site(tmp_path: Path) -> Path:
    """The example plug-in laid out as ``pip install --target`` lays it out (no build needed):
    its package, and a dist-info whose entry points are those of its ``pyproject.toml``."""
    project = EXAMPLES / "plugin_planner"
    meta = tomllib.loads((project / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    site = tmp_path / "site"
    shutil.copytree(project / "example_planner", site / "example_planner")
    info = site / f"{meta['name'].replace('-', '_')}-{meta['version']}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        f"Metadata-Version: 2.1\nName: {meta['name']}\nVersion: {meta['version']}\n"
    )
    eps = meta["entry-points"]["subsymbolic.planners"]
    (info / "entry_points.txt").write_text(
        "[subsymbolic.planners]\n" + "".join(f"{k} = {v}\n" for k, v in eps.items())
    )
    return site


def test_plugin_planner(tmp_path: Path) -> None:
    script = EXAMPLES / "plugin_planner" / "use_plugin.py"
    installed = importlib.metadata.entry_points(group="subsymbolic.planners").names
    if "most_seen" not in installed:  # not installed here: the script says how to install it
        missing = run_example(script, ["--tasks", "1"], cwd=tmp_path)
        assert missing.returncode == 1
        assert "unknown planner 'most_seen'" in missing.stderr
        assert "pip install ./examples/plugin_planner" in missing.stderr
    done = run_example(script, ["--tasks", "3"], cwd=tmp_path, extra_path=plugin_site(tmp_path))
    assert done.returncode == 0, done.stderr
    assert "plug-in planner 'most_seen' (MostSeenPlanner) loaded" in done.stdout
    tasks = re.findall(
        rf"^task \d: most_seen ({REASONS}) after \d+ actions; original ({REASONS}) after \d+ "
        r"actions$", done.stdout, re.M,
    )
    assert len(tasks) == 3, done.stdout
