"""Named configurations beside the paper's: the quick smoke run, and how to tell a smoke run.

A preset is a list of ``--set`` overrides of :class:`subsymbolic.config.Config`; this module is the
one owner of them (the CLI's ``--quick``, the study and hypothesis engines and the report's smoke
banner all ask here), and of the plain numbers beside them (Fig. 6's sweep sizes, the explorations
of ``reproduce``, the seeds of ``study``). It imports :mod:`subsymbolic.config` (pydantic) only
inside its functions, so the command line's options take their defaults from here without it.

Examples
--------
>>> from subsymbolic.config import Config, load_config
>>> smoke_run_kind(Config()), smoke_run_kind(load_config(overrides=list(QUICK_OVERRIDES)))
(None, 'quick')
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Final, Literal

if TYPE_CHECKING:
    from subsymbolic.config import Config

#: Overrides of ``reproduce --quick``: a small smoke version of the whole experiment.
QUICK_OVERRIDES: Final[tuple[str, ...]] = (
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
)

#: Hidden-unit sizes of Fig. 6 (the paper report's; 250 and 200 are the sizes it chose): the one
#: list that ``subsymbolic reproduce`` (the run directory's ``rbf_sweep.csv``) and
#: ``subsymbolic rbf sweep`` both draw.
SWEEP_SIZES: Final[tuple[int, ...]] = (10, 25, 50, 100, 150, 200, 250, 300)
#: The sizes of a ``--quick`` run (a small smoke version).
QUICK_SWEEP_SIZES: Final[tuple[int, ...]] = (5, 10, 20, 40)

#: Explorations of ``reproduce`` by default: the root seed's and four more derived from it (one
#: exploration never decides a claim).
EXPLORATIONS: Final = 5
#: Explorations of ``reproduce --quick``.
QUICK_EXPLORATIONS: Final = 2

#: ``study --quick`` without ``--vary``: the map size, small.
QUICK_STUDY_VARY: Final[tuple[str, ...]] = ("som.rows,som.cols=8;12",)
#: Seeds per condition of ``study`` without ``--seeds`` (``--quick``: :data:`QUICK_STUDY_SEEDS`).
STUDY_SEEDS: Final = 3
QUICK_STUDY_SEEDS: Final = 2

#: Seeds per condition of ``hypothesis`` without ``--seeds`` (one seed never decides a claim);
#: ``--quick``, a smoke run, makes one.
HYPOTHESIS_SEEDS: Final = 3
QUICK_HYPOTHESIS_SEEDS: Final = 1

SmokeKind = Literal["quick", "reduced"]


def quick_config() -> Config:
    """The configuration of ``--quick`` (the paper's defaults with :data:`QUICK_OVERRIDES`)."""
    from subsymbolic.config import load_config

    return load_config(overrides=list(QUICK_OVERRIDES))


def smoke_run_kind(config: Config) -> SmokeKind | None:
    """``"quick"`` for ``reproduce --quick``'s configuration, ``"reduced"`` for another run
    smaller than the paper's (fewer tasks, runs, exploration steps or map units), else None."""
    from subsymbolic.config import Config

    if config.fingerprint() == quick_config().fingerprint():
        return "quick"
    paper = Config()
    smaller = (
        config.experiment.tasks < paper.experiment.tasks
        or config.experiment.runs < paper.experiment.runs
        or config.exploration.steps < paper.exploration.steps
        or config.som.rows * config.som.cols < paper.som.rows * paper.som.cols
    )
    return "reduced" if smaller else None
