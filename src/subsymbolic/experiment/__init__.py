"""The experiment layer: run identities, executors, the results store and the paper's statistics.

* :mod:`~subsymbolic.experiment.specs` — :class:`RunSpec` and the order of runs.
* :mod:`~subsymbolic.experiment.tasks` — the experiment's tasks (drawn, or given as poses).
* :mod:`~subsymbolic.experiment.runner` — one run in a worker: :class:`RunContext`.
* :mod:`~subsymbolic.experiment.executors` — :func:`run_all` (serial, local processes, Dask),
  where runs run: :class:`Execution`.
* :mod:`~subsymbolic.experiment.schema` — the run schema, from :class:`RunRecord`.
* :mod:`~subsymbolic.experiment.store` — :class:`ResultsStore` (SQLite).
* :mod:`~subsymbolic.experiment.lock` — the run directory's lock.
* :mod:`~subsymbolic.experiment.rundir` — every run-directory file name and reader.
* :mod:`~subsymbolic.experiment.export` — the store as CSV or Parquet.
* :mod:`~subsymbolic.experiment.stats` — Tables 1 and 2, intervals, t-tests, Fisher tests, aliasing.
* :mod:`~subsymbolic.experiment.success` — the two readings of success (goal unit, arrived).
* :mod:`~subsymbolic.experiment.claims` — the paper's claims judged by one rule
  (:mod:`~subsymbolic.experiment.judge`, :mod:`~subsymbolic.experiment.claim_kinds`,
  :mod:`~subsymbolic.experiment.significance`).
* :mod:`~subsymbolic.experiment.diagnostics` — why runs fail.
* :mod:`~subsymbolic.experiment.study` — ``subsymbolic study``: conditions x seeds.
* :mod:`~subsymbolic.experiment.hypothesis` — the paper's hypothesis: arena x perception.
"""

from subsymbolic.experiment.executors import Execution, RunFailedError, run_all, run_pending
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
    "Execution",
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
