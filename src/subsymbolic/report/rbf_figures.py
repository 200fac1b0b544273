"""Figures of the RBF perception predictors: the paper's Fig. 6 (sweep) and Fig. 7 (curves).

Every figure is written as PNG and PDF with the same stem, plus the plotted numbers as CSV beside it
(same stem, ``.csv``). Figures are drawn on a :class:`matplotlib.figure.Figure` (no pyplot, so no
global state and no display), rendered into memory and written with
:func:`subsymbolic.io.atomic_write_bytes`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from subsymbolic.actions import ACTION_NAMES, N_ACTIONS
from subsymbolic.errors import InputError
from subsymbolic.io import atomic_write_csv, atomic_write_text, csv_text
from subsymbolic.report.saver import save_figure as save_png_and_pdf

_SUFFIXES = (".png", ".pdf", ".csv")


def _stem(out_path: str | os.PathLike[str]) -> Path:
    """``out_path`` without a ``.png`` / ``.pdf`` / ``.csv`` suffix (other suffixes are kept)."""
    p = Path(out_path)
    if p.suffix.lower() in _SUFFIXES:
        p = p.with_suffix("")
    if not p.name:
        raise InputError("output path has no file name", out_path)
    return p


def _with(stem: Path, suffix: str) -> Path:
    return stem.parent / (stem.name + suffix)


def save_figure(fig: Figure, out_path: str | os.PathLike[str]) -> list[Path]:
    """Write ``fig`` as ``<stem>.png`` (150 dpi) and ``<stem>.pdf``, each atomically.

    Examples
    --------
    >>> import tempfile
    >>> from matplotlib.figure import Figure
    >>> fig = Figure(); _ = fig.add_subplot().plot([0, 1], [1, 0])
    >>> [p.suffix for p in save_figure(fig, Path(tempfile.mkdtemp()) / "line")]
    ['.png', '.pdf']
    """
    # the one figure saver, on the stem this module's names keep (``fig6.v2`` -> ``fig6.v2.png``)
    png, pdf = save_png_and_pdf(fig, _with(_stem(out_path), ".png"))
    return [png, pdf]


def _write_csv(path: Path, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> Path:
    return atomic_write_csv(path, header, rows)


def _grid(n_panels: int) -> tuple[int, int]:
    return (2, 2) if n_panels == 4 else (1, n_panels)


# --------------------------------------------------------------------------------------------
# Fig. 6
# --------------------------------------------------------------------------------------------


def _column(table: Mapping[str, Any], name: str, n: int | None) -> np.ndarray:
    if name not in table:
        raise InputError(f"sweep table has no column {name!r}")
    col = np.asarray(table[name])
    if col.ndim != 1 or (n is not None and len(col) != n):
        raise InputError(f"sweep table column {name!r} must be 1-D with one entry per row")
    return col


def plot_sweep(table: Mapping[str, Any], out_path: str | os.PathLike[str]) -> list[Path]:
    """Fig. 6: validation RMS against the number of hidden units, one panel per action (2x2).

    Parameters
    ----------
    table
        Columns as returned by :func:`subsymbolic.prediction.sweep_hidden_units`; needed are
        ``action``, ``n_hidden`` and ``val_rms``; ``train_rms``, the baselines ``mean_val_rms``,
        ``no_change_val_rms`` and ``knn_val_rms`` (each drawn as a horizontal line per action),
        ``configured`` (the sizes the planners use, marked) and ``skipped`` (rows left out) are
        used when present.
    out_path
        Stem of the output files; ``.png``, ``.pdf`` and ``.csv`` are written.

    Returns
    -------
    list of Path
        The PNG, PDF and CSV files written.

    Examples
    --------
    >>> import tempfile
    >>> t = {"action": [0, 0, 1, 1], "n_hidden": [10, 20, 10, 20], "val_rms": [.9, .8, .7, .6]}
    >>> [p.suffix for p in plot_sweep(t, Path(tempfile.mkdtemp()) / "fig6")]
    ['.png', '.pdf', '.csv']
    """
    action = _column(table, "action", None).astype(np.int64)
    n = len(action)
    if n == 0:
        raise InputError("sweep table is empty")
    n_hidden = _column(table, "n_hidden", n).astype(np.int64)
    val = _column(table, "val_rms", n).astype(np.float64)
    train = _column(table, "train_rms", n).astype(np.float64) if "train_rms" in table else None
    mean = _column(table, "mean_val_rms", n).astype(np.float64) if "mean_val_rms" in table else None
    baselines = [
        (_column(table, key, n).astype(np.float64), label, style)
        for key, label, style in (
            ("no_change_val_rms", "no change: after = before (validation)", "-."),
            ("knn_val_rms", "k-nearest neighbours (validation)", "--"),
        )
        if key in table
    ]
    chosen = _column(table, "configured", n).astype(bool) if "configured" in table else None
    skipped = _column(table, "skipped", n).astype(bool) if "skipped" in table else np.isnan(val)
    if np.any((action < 0) | (action >= N_ACTIONS)):
        raise InputError(f"sweep table column 'action' must hold ids 0..{N_ACTIONS - 1}")

    fig = Figure(figsize=(9.0, 7.4), layout="constrained")
    axes = fig.subplots(2, 2, sharey=True).ravel()
    legend_handles: dict[str, Any] = {}
    for a, ax in enumerate(axes):
        rows = np.flatnonzero((action == a) & ~skipped)
        rows = rows[np.argsort(n_hidden[rows], kind="stable")]
        ax.set_title(f"{ACTION_NAMES[a]}", y=1.0)  # placed, not searched for at every draw
        if len(rows):
            drawn = ax.plot(n_hidden[rows], val[rows], "o-", color="C0", label="validation")
            if train is not None:
                drawn += ax.plot(n_hidden[rows], train[rows], "s--", color="C1", ms=4,
                                 label="training")
            if mean is not None:
                drawn.append(ax.axhline(
                    float(np.nanmean(mean[rows])),
                    color="0.4",
                    ls=":",
                    label="mean predictor (validation)",
                ))
            for column, label, style in baselines:
                drawn.append(ax.axhline(float(np.nanmean(column[rows])), color="0.55", ls=style,
                                        lw=1, label=label))
            if chosen is not None and chosen[rows].any():
                mark = rows[chosen[rows]]
                drawn += ax.plot(n_hidden[mark], val[mark], "*", color="C3", ms=13, zorder=5,
                                 label="size used (configuration)")
            for line in drawn:  # one legend for the four panels, below them, off the curves
                legend_handles.setdefault(str(line.get_label()), line)
        else:
            ax.text(0.5, 0.5, "no networks", ha="center", va="center", transform=ax.transAxes)
        left_out = sorted(int(h) for h in n_hidden[(action == a) & skipped])
        if left_out:
            ax.text(
                0.98,
                0.02,
                f"skipped (too few triples): {left_out}",
                ha="right",
                va="bottom",
                fontsize="x-small",
                transform=ax.transAxes,
            )
        ax.set_xlabel("hidden (RBF) units")
        ax.set_ylabel("RMS error (m)")
        ax.grid(alpha=0.3)
    fig.suptitle("Validation RMS error against the number of hidden units (cf. paper Fig. 6)")
    if legend_handles:
        fig.legend(handles=list(legend_handles.values()), loc="outside lower center",
                   ncol=min(3, len(legend_handles)), fontsize="small", frameon=False)
    written = save_figure(fig, out_path)
    written.append(atomic_write_text(_with(_stem(out_path), ".csv"), sweep_csv_text(table)))
    return written


def sweep_csv_text(table: Mapping[str, Any]) -> str:
    """The sweep table as the CSV text :func:`plot_sweep` writes beside Fig. 6.

    Examples
    --------
    >>> print(sweep_csv_text({"action": [0, 1], "val_rms": [0.5, float("nan")]}), end="")
    action,val_rms
    0,0.5
    1,
    """
    n = len(_column(table, "action", None))
    header = [k for k in table if np.asarray(table[k]).ndim == 1 and len(table[k]) == n]
    columns = [np.asarray(table[k]) for k in header]
    return csv_text(header, ([_sweep_cell(c[i]) for c in columns] for i in range(n)))


def _sweep_cell(value: Any) -> Any:
    """A sweep cell for :func:`~subsymbolic.io.csv_text`; its booleans (``skipped``) keep the
    spelling the sweep's files have always had, ``True`` / ``False``."""
    if isinstance(value, bool | np.bool_):
        return str(bool(value))
    return value


# --------------------------------------------------------------------------------------------
# Fig. 7
# --------------------------------------------------------------------------------------------


def _histories(histories: Any) -> list[dict[str, Any]]:
    if hasattr(histories, "histories") and callable(histories.histories):
        histories = histories.histories()
    if isinstance(histories, Mapping) or not isinstance(histories, Sequence):
        raise InputError("histories must be a sequence of per-action mappings")
    if not 1 <= len(histories) <= N_ACTIONS:
        raise InputError(f"histories must hold 1..{N_ACTIONS} curves, got {len(histories)}")
    out = []
    for a, h in enumerate(histories):
        if not isinstance(h, Mapping):
            raise InputError(f"history {a} is not a mapping")
        for key in ("train_rms", "val_rms"):
            if key not in h:
                raise InputError(f"history {a} has no {key!r}")
        train = np.asarray(h["train_rms"], dtype=np.float64)
        val = np.asarray(h["val_rms"], dtype=np.float64)
        if train.ndim != 1 or train.shape != val.shape or len(train) == 0:
            raise InputError(f"history {a}: train_rms and val_rms must be 1-D of equal length")
        best = h.get("best_iteration")
        if best is None:
            best = int(np.nanargmin(val))
        if not 0 <= int(best) < len(val):
            raise InputError(f"history {a}: best_iteration {best} outside 0..{len(val) - 1}")
        name = str(h.get("action", ACTION_NAMES[a] if len(histories) == N_ACTIONS else a))
        mean = h.get("mean_val_rms")
        out.append({"action": name, "train_rms": train, "val_rms": val, "best": int(best),
                    "mean": None if mean is None else float(mean)})
    return out


def plot_curves(histories: Any, out_path: str | os.PathLike[str]) -> list[Path]:
    """Fig. 7: training and validation RMS against the training iteration, one panel per action.

    Parameters
    ----------
    histories
        A fitted :class:`~subsymbolic.prediction.PerceptionPredictor`, or a sequence (one per
        action, in action-id order) of mappings with ``train_rms`` and ``val_rms`` arrays (entry
        ``e`` = error after epoch ``e``, entry 0 before training) and optionally
        ``best_iteration`` (the kept epoch; default: the lowest validation error), ``action`` and
        ``mean_val_rms`` (the mean predictor's validation RMS, drawn as a line).
    out_path
        As for :func:`plot_sweep`.

    Returns
    -------
    list of Path
        As for :func:`plot_sweep`.

    Examples
    --------
    >>> import tempfile
    >>> h = [{"train_rms": [1.0, 0.5, 0.4], "val_rms": [1.0, 0.6, 0.7]}]
    >>> [p.suffix for p in plot_curves(h, Path(tempfile.mkdtemp()) / "fig7")]
    ['.png', '.pdf', '.csv']
    """
    curves = _histories(histories)
    rows_n, cols_n = _grid(len(curves))
    fig = Figure(figsize=(4.5 * cols_n, 4.1 * rows_n), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows_n, cols_n)).ravel()
    csv_rows: list[list[Any]] = []
    for c, ax in zip(curves, axes, strict=True):
        it = np.arange(len(c["val_rms"]))
        best = c["best"]
        if np.isfinite(c["train_rms"]).all():  # NaN: trained without the curve
            ax.plot(it, c["train_rms"], color="C1", label="training")
        else:
            ax.plot([], [], color="C1", label="training: not recorded")
        ax.plot(it, c["val_rms"], color="C0", label="validation")
        ax.axvline(best, color="0.3", ls="--", lw=1)
        ax.plot(
            [best],
            [c["val_rms"][best]],
            "o",
            color="C3",
            label=f"kept: iteration {best}, {c['val_rms'][best]:.3f} m",
        )
        if c["mean"] is not None:
            ax.axhline(c["mean"], color="0.4", ls=":", label=f"mean predictor: {c['mean']:.3f} m")
        ax.set_title(c["action"], y=1.0)  # placed, not searched for at every draw
        ax.set_xlabel("training iteration (delta-rule epoch)")
        ax.set_ylabel("RMS error (m)")
        ax.grid(alpha=0.3)
        # below the panel: inside it, the legend would sit on the curves or the kept line
        ax.legend(fontsize="x-small", loc="upper center", bbox_to_anchor=(0.5, -0.2), ncols=2,
                  frameon=False)
        for e in it:
            csv_rows.append(
                [
                    c["action"],
                    int(e),
                    float(c["train_rms"][e]),
                    float(c["val_rms"][e]),
                    int(e == best),
                ]
            )
    fig.suptitle("Training and validation RMS error during training (cf. paper Fig. 7)")
    written = save_figure(fig, out_path)
    header = ["action", "iteration", "train_rms", "val_rms", "kept"]
    written.append(_write_csv(_with(_stem(out_path), ".csv"), header, csv_rows))
    return written
