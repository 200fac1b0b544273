"""``subsymbolic reproduce``: the paper's experiment over several explorations.

One exploration never decides a claim: the paper explored once, and another exploration of the
same arena can change which orderings hold. A :class:`Reproduction` therefore runs the paper's
whole protocol for the root seed in the run directory itself (its report, figures and the Fig. 6
sweep, exactly as a single run) and for ``explorations - 1`` more seeds derived from it
(:func:`~subsymbolic.studies.design.study_seeds`), each a run directory of its own under
``explorations/`` -- a study of one condition, run by the study engine on the same executors,
resumably, without sweeps or figures of their own (so without the RBF networks' training
curves, which only Fig. 7 draws). The root report then judges every claim pooled over all
explorations and counts in how many of them it holds.

Examples
--------
>>> from subsymbolic.config import Config
>>> import tempfile
>>> r = Reproduction(tempfile.mkdtemp(), Config(), explorations=5)
>>> r.seeds[0] == Config().seed, len(r.seeds)
(True, 5)
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Final

from subsymbolic.config import Config
from subsymbolic.errors import InputError
from subsymbolic.experiment.executors import Execution
from subsymbolic.pipeline import PhaseProgress, RunDirectory
from subsymbolic.presets import EXPLORATIONS, SWEEP_SIZES
from subsymbolic.studies.design import grid, study_seeds
from subsymbolic.studies.study import Study

__all__ = ["MAX_EXPLORATIONS", "Reproduction"]

#: The most explorations one reproduction makes.
MAX_EXPLORATIONS: Final = 1000

Progress = Callable[[int, int], None]


class Reproduction:
    """The paper's protocol at the root seed (``path``) and at ``explorations - 1`` more seeds.

    Parameters
    ----------
    path
        The run directory of the root seed; the others go to ``path/explorations/``.
    config
        The configuration (its ``seed`` is the root seed); ``None`` takes the run directory's.
    explorations
        How many explorations in all (1: the single run of the paper).
    extend
        As for :class:`~subsymbolic.pipeline.RunDirectory`: grow to a larger experiment of the
        same settings (the other explorations are grown the same way).
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        config: Config | None = None,
        *,
        explorations: int = EXPLORATIONS,
        extend: bool = False,
    ) -> None:
        if isinstance(explorations, bool) or not isinstance(explorations, int) or not (
            1 <= explorations <= MAX_EXPLORATIONS
        ):
            raise InputError(
                f"the number of explorations must be 1..{MAX_EXPLORATIONS}, got {explorations!r}",
                "--seeds",
            )
        self.run_directory = RunDirectory(path, config, extend=extend)
        self.config = self.run_directory.config
        self.seeds: tuple[int, ...] = tuple(study_seeds(self.config.seed, explorations))
        self.extend = extend

    @property
    def path(self) -> Path:
        """The root seed's run directory."""
        return self.run_directory.path

    def others(self) -> Study | None:
        """The study of the explorations beyond the root seed's (None with one exploration)."""
        if len(self.seeds) == 1:
            return None
        return Study(
            self.run_directory.explorations_dir,
            self.config,
            grid([]),
            self.seeds[1:],
            extend=self.extend,
        )

    def run(
        self,
        *,
        sweep_sizes: Sequence[int] | None = SWEEP_SIZES,
        report: bool = True,
        execution: Execution | None = None,
        progress: PhaseProgress | None = None,
        explorations_progress: Progress | None = None,
    ) -> int:
        """Every phase of the root seed's run directory, the other explorations beside its sweep
        (:meth:`~subsymbolic.pipeline.RunDirectory.reproduce`'s ``beside``), then the report
        (which pools them), all where ``execution`` says
        (:class:`~subsymbolic.experiment.executors.Execution`); returns the runs and cells made
        now."""
        others = self.others()
        return self.run_directory.reproduce(
            sweep_sizes=sweep_sizes,
            report=report,
            execution=execution,
            progress=progress,
            # while the root's sweep trains (in a thread of its own): the explorations share
            # nothing with it, and fill the cores its last networks leave idle
            beside=None if others is None else (
                # no Fig. 7 of their own: their networks' training curves are not recorded
                lambda: others.run(
                    execution=execution, progress=explorations_progress, training_curves=False
                )
            ),
        )
