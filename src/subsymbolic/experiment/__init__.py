"""The experiment layer: run identities, executors, the results store and the paper's statistics.

* :mod:`~subsymbolic.experiment.specs` — :class:`RunSpec` and the order of runs.
* :mod:`~subsymbolic.experiment.executors` — :func:`run_all` (serial, local processes, Dask).
* :mod:`~subsymbolic.experiment.store` — :class:`ResultsStore` (SQLite) and the run-directory lock.
* :mod:`~subsymbolic.experiment.stats` — Tables 1 and 2, t-tests, Fisher tests, aliasing.
"""

from subsymbolic.experiment.executors import RunFailedError, run_all, run_pending
from subsymbolic.experiment.specs import RunSpec, experiment_specs, pending_specs
from subsymbolic.experiment.stats import (
    PAPER_ACTIONS,
    PAPER_FAILURE_RATE,
    actions_table,
    aliasing_summary,
    failure_table,
    fisher_tests,
    welch_tests,
    wilson_interval,
)
from subsymbolic.experiment.store import (
    DuplicateRunError,
    ResultsStore,
    RunDirLock,
    acquire_lock,
)

__all__ = [
    "PAPER_ACTIONS",
    "PAPER_FAILURE_RATE",
    "DuplicateRunError",
    "ResultsStore",
    "RunDirLock",
    "RunFailedError",
    "RunSpec",
    "acquire_lock",
    "actions_table",
    "aliasing_summary",
    "experiment_specs",
    "failure_table",
    "fisher_tests",
    "pending_specs",
    "run_all",
    "run_pending",
    "welch_tests",
    "wilson_interval",
]
