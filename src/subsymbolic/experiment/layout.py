"""The run directory's file names: every name once (a leaf of the experiment layer).

:class:`subsymbolic.experiment.rundir.RunDirFiles` builds its paths from these; the store, the
lock and the output policy use them without importing the readers.
"""

from __future__ import annotations

from typing import Final

__all__ = [
    "ARENA_FILE",
    "CONFIG_FILE",
    "DATASET_FILE",
    "EXPLORATIONS_DIR",
    "FIGURES_DIR",
    "GUARD_FILE",
    "LOCK_FILE",
    "MANIFEST_FILE",
    "MODEL_DIR",
    "REPORT_HTML_FILE",
    "REPORT_MD_FILE",
    "RESULTS_FILE",
    "SWEEP_FILE",
    "SWEEP_PARTIAL_FILE",
    "SWEEP_PARTIAL_FORMAT",
    "TASKS_FILE",
    "TIMINGS_FILE",
]

CONFIG_FILE: Final = "config.toml"
ARENA_FILE: Final = "arena.toml"
DATASET_FILE: Final = "dataset.npz"
MODEL_DIR: Final = "model"
SWEEP_FILE: Final = "rbf_sweep.csv"
#: The networks an interrupted Fig. 6 sweep finished (removed once ``rbf_sweep.csv`` is written).
SWEEP_PARTIAL_FILE: Final = "rbf_sweep.partial.json"
SWEEP_PARTIAL_FORMAT: Final = "subsymbolic-sweep-partial-1"
TASKS_FILE: Final = "tasks.json"
RESULTS_FILE: Final = "results.sqlite"
TIMINGS_FILE: Final = "timings.json"
LOCK_FILE: Final = "experiment.lock"
#: The guard file that makes taking the lock atomic (``subsymbolic.experiment.lock``).
GUARD_FILE: Final = f".{LOCK_FILE}.guard"
#: Every file the phases wrote, with its content hash (``subsymbolic.experiment.manifest``).
MANIFEST_FILE: Final = "manifest.json"
FIGURES_DIR: Final = "figures"
#: The other explorations of ``reproduce`` (a study directory: seeds derived from the root seed).
EXPLORATIONS_DIR: Final = "explorations"
REPORT_MD_FILE: Final = "report.md"
REPORT_HTML_FILE: Final = "report.html"
