"""``subsymbolic rbf sweep`` (Fig. 6) and ``rbf curves`` (Fig. 7)."""

from __future__ import annotations

from typing import Annotated

import typer
from rich.markup import escape

from subsymbolic.cli._common import (
    FigureOutOpt,
    ForceOpt,
    ModelDirArg,
    check_seed,
    command,
    console,
    progress_bar,
    progress_bars,
)
from subsymbolic.errors import InputError
from subsymbolic.presets import SWEEP_SIZES

#: Largest hidden-unit count ``--sizes`` accepts.
MAX_HIDDEN = 100_000

rbf_app = typer.Typer(help="The RBF perception predictors: Figures 6 and 7.", no_args_is_help=True)

#: ``--sizes``'s default: Fig. 6's sizes, the same list ``subsymbolic reproduce`` draws.
DEFAULT_SIZES = ",".join(str(n) for n in SWEEP_SIZES)


def _parse_sizes(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise InputError(f"sizes {text!r} must be comma-separated integers", "--sizes") from None
    if not sizes or any(s < 1 for s in sizes):
        raise InputError(f"sizes {text!r} must be positive integers", "--sizes")
    if any(s > MAX_HIDDEN for s in sizes):
        raise InputError(f"sizes {text!r}: at most {MAX_HIDDEN} hidden units", "--sizes")
    return sizes


def sweep(
    model_dir: ModelDirArg,
    out: FigureOutOpt,
    sizes: Annotated[str, typer.Option(help="Hidden-unit counts to try.")] = DEFAULT_SIZES,
    seed: Annotated[int | None, typer.Option(help="Seed (default: the model's).")] = None,
    force: ForceOpt = False,
) -> None:
    """Fig. 6: validation RMS against the number of hidden units, one panel per action."""
    from subsymbolic.io import write_group
    from subsymbolic.model import Model
    from subsymbolic.outputs import check_output
    from subsymbolic.pipeline import sweep_table
    from subsymbolic.report.rbf_figures import plot_sweep

    size_list = _parse_sizes(sizes)
    check_seed(seed)
    check_output(out, "figure", force=force, beside=(".png", ".pdf", ".csv"))
    model = Model.load(model_dir)
    with progress_bars() as progress:  # piped to a file: one line, with the elapsed time
        table = sweep_table(
            model.experience,
            model.config,
            size_list,
            seed=seed,
            progress=progress_bar(progress, "rbf sweep", len(size_list) * 4),
        )
    with write_group():
        plot_sweep(table, out)
    console.print(f"Fig. 6 written to {escape(str(out))} (PDF and CSV beside it)")


def curves(
    model_dir: ModelDirArg,
    out: FigureOutOpt,
    force: ForceOpt = False,
) -> None:
    """Fig. 7: training and validation RMS against iteration, one panel per action."""
    from subsymbolic.io import write_group
    from subsymbolic.model import Model
    from subsymbolic.outputs import check_output
    from subsymbolic.report.rbf_figures import plot_curves

    check_output(out, "figure", force=force, beside=(".png", ".pdf", ".csv"))
    model = Model.load(model_dir)
    if model.predictor is None:
        raise InputError("this model has no RBF networks (trained with --no-rbf)", model_dir)
    with write_group():
        plot_curves(model.predictor.histories(), out)
    console.print(f"Fig. 7 written to {escape(str(out))} (PDF and CSV beside it)")


def register(app: typer.Typer) -> None:
    """Add the ``rbf`` sub-commands."""
    command(rbf_app, "sweep")(sweep)
    command(rbf_app, "curves")(curves)
    app.add_typer(rbf_app, name="rbf")
