"""The RBF perception predictors: their training, Figure 6 (the sweep) and Figure 7 (curves)."""

from __future__ import annotations

from typing import Any

from subsymbolic.experiment.guesses import dead_end_errors, dead_end_units, hit_rates
from subsymbolic.fmt import num, pct
from subsymbolic.report.blocks import FigureJob, Heading, Image, Paragraph, Report
from subsymbolic.report.rbf_figures import plot_curves, plot_sweep
from subsymbolic.report.sections import ReportInputs, rel
from subsymbolic.report.sections.front import TITLE
from subsymbolic.report.tables import Table
from subsymbolic.world import World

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
    part.add(*_guess_blocks(inputs))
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


#: The random-guess control, whose hit rate is the one of guesses that carry no information.
_CONTROL = "rbf_random"


def _guess_blocks(inputs: ReportInputs) -> list[Any]:
    """How often a guessed link led where it said (beside the random control), and the
    networks' error on the runs' transitions out of dead ends beside their validation RMS and
    the baselines (root exploration's results)."""
    results, model = inputs.results, inputs.model
    dead = dead_end_units(model)
    # units the model does not have (results of another model): no dead ends can be told
    mapped = all(0 <= int(u) < dead.size for r in results for u in r.get("units") or ())
    hits = hit_rates(results, dead if mapped else None)
    guessing = [h for h in hits.values() if h.guesses]
    out: list[Any] = [Heading("Are the guesses right where they are used?", 3)]
    if not guessing:
        out.append(Paragraph("No executed action of the root exploration followed a guessed "
                             "link."))
    else:
        out.append(Table(
            ("planner", "guessed actions", "led to the guessed unit", "guess hit rate",
             "all links' hit rate", "actions from dead ends"),
            tuple((h.planner, str(h.guesses), str(h.guess_matches), pct(h.guess_hit_rate),
                   pct(h.link_hit_rate), str(h.dead_end_steps)) for h in guessing),
            "A guessed action: the plan's first step was a guessed link; it hit when the unit "
            "sensed after it is the link's target. The random-guess control "
            f"({_CONTROL}) draws each guessed source unit at random: its hit rate is that of "
            "guesses that carry no information"
            + ("." if _CONTROL in hits else " (it did not run here)."),
        ))
        rbf, control = hits.get("rbf"), hits.get(_CONTROL)
        if rbf is not None and rbf.guesses:
            beside = (f", against {pct(control.guess_hit_rate)} for random guesses"
                      if control is not None and control.guesses else "")
            out.append(Paragraph(
                f"The RBF planner's guessed links led to the predicted unit in "
                f"{pct(rbf.guess_hit_rate)} of {rbf.guesses} guessed actions{beside}."
            ))
    world = _world(inputs) if mapped else None
    errors = dead_end_errors(results, model, world).get("all") if world is not None else None
    if errors is None or not errors.steps.any():
        why = ("No executed action left a dead-end unit" if mapped else
               "The results name units the model's map does not have")
        out.append(Paragraph(f"{why}: the networks' error where guesses are taken is not "
                             "measured."))
        return out
    rows_by_action = {str(r["action"]): r for r in model.predictor.report()}
    out.append(Table(
        ("action", "transitions from dead ends", "network RMS (dead ends)",
         "mean predictor (dead ends)", "no change (dead ends)", "network val RMS",
         "mean val RMS", "no change val RMS", "kNN val RMS"),
        tuple(
            (r["action"], str(r["steps"]), num(r["network_rms"], 3), num(r["mean_rms"], 3),
             num(r["no_change_rms"], 3), num(r["validation_rms"], 3),
             num(rows_by_action.get(r["action"], {}).get("mean_val_rms"), 3),
             num(rows_by_action.get(r["action"], {}).get("no_change_val_rms"), 3),
             num(rows_by_action.get(r["action"], {}).get("knn_val_rms"), 3))
            for r in errors.rows()
        ),
        "The backward networks scored where guesses are taken: every executed action of the "
        "root exploration's runs (all planners) from a unit with no observed outgoing link, "
        "with the noise-free perception before and after it (true poses). Beside it the mean "
        "predictor (mean of the action's exploration targets) and the no-change predictor on "
        "the same transitions, and the validation RMS of the network and of the three "
        "baselines (mean, no change, k-nearest-neighbour). RMS in metres.",
    ))
    return out


def _world(inputs: ReportInputs) -> World | None:
    """The run's world (arena and robot), or None where the arena is not at hand."""
    arena = inputs.arena if inputs.arena is not None else inputs.config.arena
    return World(arena, inputs.config.robot) if arena is not None else None
