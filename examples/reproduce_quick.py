"""Reproduce the paper's experiment from Python, at smoke-run size (seconds, not minutes).

    python examples/reproduce_quick.py --out runs/quick

does what ``subsymbolic reproduce --quick --no-sweep --out runs/quick`` does: explore the lab at
random, train the map, the action-links and the RBF networks, draw the tasks, run every task with
each of the paper's three planners and write the report (``report.html``, ``report.md`` and
``figures/``). Run again on the same directory it resumes: finished phases and runs are kept.
The numbers of a run this small say nothing about the method; leave out ``QUICK`` (the paper's
configuration, ``Config()``) for the real experiment, which takes about half a minute on 2 cores.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

from subsymbolic import RunDirectory, load_config

#: The settings of ``subsymbolic reproduce --quick``, as ``--set`` overrides of the paper's.
QUICK = [
    "exploration.steps=900",
    "som.rows=12",
    "som.cols=12",
    "som.epochs=20",
    "som.learning_rate_step=0.05",
    "som.radius_start=6",
    "rbf.hidden_forward=30",
    "rbf.hidden_backward=30",
    "rbf.hidden_left=25",
    "rbf.hidden_right=25",
    "rbf.max_iterations=400",
    "experiment.tasks=2",
    "experiment.runs=3",
    "experiment.time_limit_s=120",
]


def main(argv: list[str] | None = None) -> None:
    """Run the quick experiment into ``--out`` and print each planner's outcome."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/quick"), help="run directory")
    args = parser.parse_args(argv)

    config = load_config(overrides=QUICK)
    run_dir = RunDirectory(args.out, config)
    made = run_dir.reproduce(sweep_sizes=None)  # None: without the Fig. 6 sweep (its own phase)

    results = run_dir.results()
    runs = Counter(r["planner"] for r in results)
    complete = Counter(r["planner"] for r in results if r["complete"])
    print(f"{made} runs made now, {len(results)} in {args.out}")
    for planner in config.experiment.planners:
        print(f"{planner}: {complete[planner]} of {runs[planner]} runs reached the goal")
    print(f"report: {run_dir.report_html_path}")


if __name__ == "__main__":
    main()
