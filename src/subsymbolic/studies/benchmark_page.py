"""A benchmark's short page (``report.md``, ``report.html``) and its figure (``benchmark.png``).

Built from :func:`subsymbolic.studies.benchmark.run_benchmark`'s result with the report layer's
blocks (:class:`~subsymbolic.report.blocks.Report`, :class:`~subsymbolic.report.tables.Table`)
and renderers, the figure saved by :func:`subsymbolic.report.save_figure` (PNG and PDF).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from subsymbolic.io import atomic_write_text
from subsymbolic.report.blocks import Bullets, Heading, Image, Paragraph, Report
from subsymbolic.report.render import render_html, render_markdown
from subsymbolic.report.tables import Table
from subsymbolic.studies.benchmark import BenchmarkSpec

__all__ = ["benchmark_report", "benchmark_rows", "write_benchmark_page"]

FIGURE = "benchmark.png"


def _pct(value: float) -> str:
    return "n/a" if value is None or math.isnan(value) else f"{100 * value:.1f} %"


def _ci_pct(ci: Sequence[float] | None) -> str:
    if ci is None or any(math.isnan(v) for v in ci):
        return ""
    return f" [{100 * ci[0]:.0f}, {100 * ci[1]:.0f}]"


def _num(value: float | None, digits: int = 1) -> str:
    return "n/a" if value is None or math.isnan(value) else f"{value:.{digits}f}"


def _ci_num(ci: Sequence[float] | None, digits: int = 1) -> str:
    if ci is None or any(math.isnan(v) for v in ci):
        return ""
    return f" [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def benchmark_rows(summary: Sequence[Mapping[str, Any]]) -> list[tuple[str, ...]]:
    """Table rows: policy, success, SPL, steps (successful episodes), goal unit reached.

    Examples
    --------
    >>> row = {"policy": "random", "episodes": 4, "successes": 1, "success_rate": 0.25,
    ...        "success_ci": (0.05, 0.7), "spl": None, "spl_ci": None, "mean_steps": 12.0,
    ...        "steps_ci": (12.0, 12.0), "goal_unit_rate": 0.5, "goal_unit_ci": (0.15, 0.85)}
    >>> benchmark_rows([row])[0]
    ('random', '1 of 4: 25.0 % [5, 70]', 'n/a', '12.0 [12.0, 12.0]', '50.0 % [15, 85]')
    """
    return [
        (
            str(r["policy"]),
            f"{r['successes']} of {r['episodes']}: {_pct(r['success_rate'])}"
            f"{_ci_pct(r['success_ci'])}",
            "n/a" if r["spl"] is None else f"{_num(r['spl'], 3)}{_ci_num(r['spl_ci'], 3)}",
            f"{_num(r['mean_steps'])}{_ci_num(r['steps_ci'])}",
            f"{_pct(r['goal_unit_rate'])}{_ci_pct(r['goal_unit_ci'])}",
        )
        for r in summary
    ]


def _figure(summary: Sequence[Mapping[str, Any]], title: str, path: Path) -> Path:
    from matplotlib.figure import Figure

    from subsymbolic.report import save_figure

    names = [str(r["policy"]) for r in summary]
    fig = Figure(figsize=(7.0, 3.2), layout="constrained")
    panels = [("success (environment)", "success_rate", "success_ci"),
              ("goal unit (paper)", "goal_unit_rate", "goal_unit_ci")]
    if any(r["spl"] is not None for r in summary):
        panels.append(("SPL", "spl", "spl_ci"))
    axes = fig.subplots(1, len(panels), sharey=True)
    for ax, (label, key, ci_key) in zip(axes, panels, strict=True):
        values = [float("nan") if r[key] is None else float(r[key]) for r in summary]
        lo = [0.0 if r[ci_key] is None or math.isnan(v) else v - r[ci_key][0]
              for r, v in zip(summary, values, strict=True)]
        hi = [0.0 if r[ci_key] is None or math.isnan(v) else r[ci_key][1] - v
              for r, v in zip(summary, values, strict=True)]
        ax.barh(range(len(names)), [0 if math.isnan(v) else v for v in values],
                xerr=[lo, hi], color="#4c72b0", ecolor="#333", capsize=3)
        ax.set_yticks(range(len(names)), names)
        ax.invert_yaxis()
        ax.set_xlim(0, 1)
        ax.set_xlabel(label)
    fig.suptitle(title, fontsize=10)
    png, _ = save_figure(fig, path)
    return png


def benchmark_report(spec: BenchmarkSpec, result: Mapping[str, Any], out: Path,
                     seconds: float | None = None) -> Report:
    """The page's blocks (draws the figure into ``out``)."""
    summary = result["summary"]
    report = Report(f"Benchmark {spec.name}: {spec.env.env_id}")
    report.add(Heading(report.title, 1))
    facts = [
        f"environment: {spec.env.describe()}" + (f" -- {spec.notes}" if spec.notes else ""),
        f"goal perception: {spec.goal}; success: the environment's own, rule "
        f"{spec.success_rule!r}",
        f"{spec.explore_steps} random actions of exploration; map and training overrides: "
        f"{', '.join(spec.overrides) or 'none (the paper configuration)'}",
        f"{spec.episodes} episodes per policy, the same start states for all; root seed "
        f"{spec.seed}",
        "oracle: " + (result.get("oracle_note") or "breadth-first search over the true state "
                      "(a shortest path; its length is SPL's optimal length)"),
    ]
    if seconds is not None:
        facts.append(f"time: {seconds:.0f} s")
    report.add(Bullets(tuple(facts)))
    report.add(Table(
        ("policy", "success [95 % CI]", "SPL [95 % CI]", "steps of successes [95 % CI]",
         "goal unit reached [95 % CI]"),
        tuple(benchmark_rows(summary)),
        "Success: the environment's own criterion within its step limit (Wilson interval). "
        "SPL: success x optimal / max(taken, optimal) (Anderson et al. 2018), only where the "
        "oracle knows the optimal length (bootstrap interval). Steps: mean of the successful "
        "episodes (bootstrap). Goal unit: the paper's criterion (the map unit of the goal "
        "perception was reached), which under perceptual aliasing is not being there.",
    ))
    png = _figure(summary, f"{spec.name}: {spec.episodes} episodes per policy", out / FIGURE)
    report.add(Image(png.name, "Success, goal unit and SPL per policy, with 95 % intervals."))
    report.add(Paragraph(
        "Reproduce: `subsymbolic benchmark` with the settings above; the episodes are in "
        "episodes.json, the model in model/."))
    return report


def write_benchmark_page(spec: BenchmarkSpec, result: Mapping[str, Any], out: str | Path,
                         seconds: float | None = None) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` (and the figure) into ``out``."""
    root = Path(out)
    report = benchmark_report(spec, result, root, seconds)
    md = atomic_write_text(root / "report.md", render_markdown(report))
    html = atomic_write_text(root / "report.html", render_html(report, root))
    return md, html
