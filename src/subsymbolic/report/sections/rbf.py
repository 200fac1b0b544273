"""The RBF perception predictors: their training, Figure 6 (the sweep) and Figure 7 (curves)."""

from __future__ import annotations

from subsymbolic.fmt import num
from subsymbolic.report.blocks import FigureJob, Heading, Image, Paragraph, Report
from subsymbolic.report.rbf_figures import plot_curves, plot_sweep
from subsymbolic.report.sections import ReportInputs, rel
from subsymbolic.report.sections.front import TITLE
from subsymbolic.report.tables import Table

__all__ = ["predictors"]


def predictors(inputs: ReportInputs) -> Report:
    """Each action's network (size, samples, stopping, errors) and Figures 6 and 7."""
    part = Report(TITLE)
    part.add(Heading("RBF perception predictors"))
    predictor = inputs.model.predictor
    if predictor is None:
        part.add(Paragraph("The model was trained without RBF networks (`--no-rbf`); the "
                           "RBF planner cannot run and Figures 6 and 7 were not produced."))
        return part
    rows = []
    for r in predictor.report():
        mean_rms = r.get("mean_val_rms", r.get("mean_predictor_val_rms"))
        rows.append((
            str(r["action"]),
            str(r["hidden_units"]),
            f"{r.get('n_train', 'n/a')} / {r.get('n_val', 'n/a')}",
            str(r["stop_iteration"]),
            str(r.get("best_iteration", "n/a")),
            str(r.get("stop_reason", "n/a")),
            num(r["train_rms"], 4),
            num(r["val_rms"], 4),
            num(mean_rms, 4),
        ))
    part.add(Table(
        ("action", "hidden units", "train / val samples", "stop iteration", "kept iteration",
         "stop reason", "train RMS (m)", "val RMS (m)", "mean-predictor val RMS (m)"),
        tuple(rows),
        "RMS over samples and sonars of the kept weights. The mean predictor always answers the "
        "training mean; a network is useful where its validation RMS is below that.",
    ))
    sweep, fig_dir, run_dir = inputs.sweep, inputs.figures_dir, inputs.root
    if sweep is not None:
        out6 = fig_dir / "fig6_rbf_sweep.png"
        part.figures.append(FigureJob("rbf", lambda: plot_sweep(sweep, out6)))
        part.add(Image(rel(out6),
                       "Figure 6: validation RMS error against the number of hidden units, one "
                       "graph per action (from rbf_sweep.csv)."))
    else:
        part.add(Paragraph(
            f"**Figure 6 was not produced:** {run_dir.name}/rbf_sweep.csv is missing. Make it "
            f"with `subsymbolic rbf sweep {run_dir}/model --out {run_dir}/rbf_sweep.png` (the "
            "table is written beside the figure) or `subsymbolic reproduce --out "
            f"{run_dir}` with its default `--sweep`, then write the report again "
            f"(`subsymbolic report {run_dir}`)."
        ))
    out7 = fig_dir / "fig7_rbf_training.png"
    part.figures.append(FigureJob("rbf", lambda: plot_curves(predictor.histories(), out7)))
    part.add(Image(rel(out7),
                   "Figure 7: training and validation RMS error against the delta-rule "
                   "iteration, one graph per action; the kept iteration is marked."))
    return part
