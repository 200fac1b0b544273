"""Step-throughs of stored runs: every step of one run, as GIF, MP4 or a self-contained HTML page.

The plans come from replaying the run (:func:`subsymbolic.report.replay.replay_run`, which
refuses unless the replay repeats the stored record exactly).

:class:`StepThrough` draws the frames: the robot in the arena with its sonar cones (the
noise-free ranges at the pose), the trail so far, the action taken and its number; beside it the
map (its U-matrix) with the perceived unit, the goal unit and the plan's path over the links
(guessed links dashed); the last frame tells why the run ended and whether it arrived
(:func:`subsymbolic.experiment.success.arrived`). The arena and the map are drawn once; each
frame restores their pixels and draws only what changes (blitting): about 30 ms a frame with
its header text, under 10 ms without (the HTML page shows the header as text), so a 100-step
run's frames take one to three seconds. :func:`write_animation` writes them by the file's
suffix.

Examples
--------
>>> # from subsymbolic.report.replay import replay_run
>>> # write_animation(StepThrough(replay_run("runs/paper", 1, "rbf", 1)), "t1-rbf-r01.html")
"""

from __future__ import annotations

import base64
import functools
import html
import io
import json
import math
import os
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.config import Config
from subsymbolic.errors import InputError
from subsymbolic.experiment.runner import RunContext
from subsymbolic.experiment.tasks import Task
from subsymbolic.io import atomic_write_bytes, atomic_write_text
from subsymbolic.planning.planners import Plan
from subsymbolic.report.map_figure import link_segments
from subsymbolic.report.png import encode_png
from subsymbolic.report.render_pool import background_workers, run_in_background
from subsymbolic.report.replay import UNREPEATABLE, RunReplay, replay
from subsymbolic.world.drawing import TRAJECTORY_COLOUR, plot_arena, pose_glyph

__all__ = [
    "ANIMATION_SUFFIXES",
    "PAGE_FORMAT",
    "StepThrough",
    "gif_bytes",
    "html_page",
    "page_key",
    "write_animation",
    "write_step_throughs",
]

#: The files :func:`write_animation` writes, by suffix.
ANIMATION_SUFFIXES: tuple[str, ...] = (".gif", ".mp4", ".html")

#: The version of the step-through pages' drawing (:func:`page_key`): raised when it changes, so
#: that the report draws its pages again.
PAGE_FORMAT = 1
#: Frames per second of the report's step-through pages.
_FPS = 4.0

_KNOWN_COLOUR = "#e07b00"
_GUESS_COLOUR = "#c2185b"
_UNIT_COLOUR = "#1565c0"
_GOAL_COLOUR = "#d62728"
_CONE_COLOUR = "#4a90d9"
_OWN_COLOURS = (_KNOWN_COLOUR, _GUESS_COLOUR, _UNIT_COLOUR, _GOAL_COLOUR, _CONE_COLOUR,
                TRAJECTORY_COLOUR, "#000000", "#ffffff")


def _action_name(action: int) -> str:
    return ACTION_NAMES[action] if 0 <= action < len(ACTION_NAMES) else str(action)


_REASONS = {"goal": "the perception reached the goal unit", "no-plan": "no plan was found",
            "timeout": "the time limit passed"}


class StepThrough:
    """The frames of a run's step-through, drawn on one figure reused for every frame.

    Frame ``i`` shows pose ``i`` of the trajectory (0: the start), the unit perceived there and
    the plan made from it, and the action then taken; there is one frame per pose. The arena
    and the map are drawn once; :meth:`use` moves the figure on to another run of the same run
    directory without drawing them again.

    Parameters
    ----------
    replay
        From :func:`subsymbolic.report.replay.replay_run`.
    dpi
        Pixels per inch of the 12 x 6 inch frames (80: 960 x 480 pixels).
    header
        Whether each frame carries its step's header (the step, the action, the plan); the
        HTML page shows it as text above the frame instead (:meth:`captions`), so its frames
        leave it out (drawing text is most of a frame's time).

    Examples
    --------
    >>> # from subsymbolic.report.replay import replay_run
    >>> # frames = list(StepThrough(replay_run("runs/paper", 1, "rbf", 1)).frames())
    """

    def __init__(self, replay: RunReplay, *, dpi: int = 80, header: bool = True) -> None:
        self.replay = replay
        self.dpi = dpi
        self.header = header
        self._rows, self._cols = int(replay.som.rows), int(replay.som.cols)
        self._toroidal = bool(getattr(replay.som, "toroidal", True))
        sonar = replay.config.robot.sonar
        self._radius = float(replay.config.robot.radius_m)
        self._mounts = np.arange(sonar.count) * (2.0 * math.pi / sonar.count)
        self._half_cone = math.radians(sonar.cone_width_deg) / 2.0
        self._run_artists: list[Any] = []
        self._build()
        self.use(replay)

    def use(self, replay: RunReplay) -> None:
        """Step through ``replay`` next: another run of the same run directory (the same arena,
        map and robot), drawn on this figure without drawing the arena and the map again.

        Examples
        --------
        >>> # steps = StepThrough(first); ...; steps.use(second); frames = list(steps.frames())
        """
        self.replay = replay
        self._traj = replay.trajectory
        rec = replay.record
        self._units = [int(u) for u in rec.get("units") or []]
        self._actions = [int(a) for a in rec.get("actions_taken") or []]
        self._goal_unit = int(rec["goal_unit"])
        for artist in self._run_artists:
            artist.remove()
        ax_a, ax_m = self._ax_a, self._ax_m
        before = set(ax_a.get_children())
        pose_glyph(ax_a, replay.task.start, "S", "tab:green", self._arrow, None,
                   (-0.7071, 0.7071))
        pose_glyph(ax_a, replay.task.goal, "G", "tab:red", self._arrow, None, (0.7071, 0.7071))
        self._run_artists = [a for a in ax_a.get_children() if a not in before]
        gr, gc = divmod(self._goal_unit, self._cols)
        self._run_artists += ax_m.plot([gc], [gr], "*", color=_GOAL_COLOUR, ms=14, zorder=5)
        ax_a.set_title(f"{self.title}: arena", fontsize=10, parse_math=False)
        # the run's own static parts, drawn over the arena and the map once: its background
        self._canvas.restore_region(self._base)
        for artist in sorted(self._run_artists, key=lambda a: a.get_zorder()):
            artist.set_animated(True)
            self.figure.draw_artist(artist)
        self.figure.draw_artist(ax_a.title)
        self._background = self._canvas.copy_from_bbox(self.figure.bbox)

    @property
    def n_frames(self) -> int:
        """One frame per pose of the trajectory."""
        return int(self._traj.shape[0])

    def _build(self) -> None:
        replay = self.replay
        fig = Figure(figsize=(12.0, 6.0), dpi=self.dpi)
        self.figure = fig
        self._canvas = FigureCanvasAgg(fig)
        bottom, height = (0.14, 0.67) if self.header else (0.15, 0.77)
        ax_a = fig.add_axes((0.05, bottom, 0.5, height))
        ax_m = fig.add_axes((0.6, bottom, 0.36, height))
        self._ax_a, self._ax_m = ax_a, ax_m
        plot_arena(ax_a, replay.world.arena, legend=False)
        x0, x1 = ax_a.get_xlim()
        y0, y1 = ax_a.get_ylim()
        self._arrow = 0.06 * max(x1 - x0, y1 - y0)
        ax_a.title.set_animated(True)  # the run's name: drawn with the run (:meth:`use`)
        # the map: its U-matrix, and the things that change
        umat = np.asarray(replay.som.u_matrix(), dtype=np.float64).reshape(self._rows, self._cols)
        ax_m.imshow(umat, cmap="Greys", extent=(-0.5, self._cols - 0.5, self._rows - 0.5, -0.5),
                    interpolation="none", interpolation_stage="rgba", alpha=0.6)
        ax_m.set_xlim(-0.5, self._cols - 0.5)
        ax_m.set_ylim(self._rows - 0.5, -0.5)
        ax_m.set_xlabel("map column")
        ax_m.set_ylabel("map row")
        ax_m.set_title(f"map {self._rows}x{self._cols}: perceived unit and plan", fontsize=10)
        ax_m.legend(
            handles=[
                Line2D([], [], marker="o", ls="", mfc="none", mec=_UNIT_COLOUR, mew=2, ms=9,
                       label="perceived unit"),
                Line2D([], [], marker="*", ls="", color=_GOAL_COLOUR, ms=12, label="goal unit"),
                Line2D([], [], color=_KNOWN_COLOUR, lw=2, label="plan: observed link"),
                Line2D([], [], color=_GUESS_COLOUR, lw=2, ls="--", label="plan: guessed link"),
            ],
            loc="upper left", bbox_to_anchor=(-0.1, -0.1), ncols=2, fontsize=8, frameon=False)
        ax_a.legend(
            handles=[
                Line2D([], [], color=TRAJECTORY_COLOUR, lw=1.6, marker=".", label="trail"),
                Line2D([], [], color=_CONE_COLOUR, lw=4, alpha=0.4, label="sonar cones"),
            ],
            loc="upper left", bbox_to_anchor=(0.0, -0.08), ncols=2, fontsize=8, frameon=False)
        # what changes from frame to frame (animated: left out of the background)
        self._cones = PolyCollection([], facecolors=_CONE_COLOUR, edgecolors="none", alpha=0.22,
                                     zorder=4.5, animated=True)
        ax_a.add_collection(self._cones)
        (self._trail,) = ax_a.plot([], [], "-", color=TRAJECTORY_COLOUR, lw=1.6, marker=".",
                                   ms=3, zorder=6, animated=True)
        self._body = Circle((0.0, 0.0), self._radius, fill=False, edgecolor="black", lw=1.4,
                            zorder=8, animated=True)
        ax_a.add_patch(self._body)
        (self._heading,) = ax_a.plot([], [], "-", color="black", lw=1.6, zorder=8,
                                     animated=True)
        self._known = LineCollection([], colors=_KNOWN_COLOUR, linewidths=2.2, zorder=6,
                                     animated=True)
        self._guess = LineCollection([], colors=_GUESS_COLOUR, linewidths=2.2,
                                     linestyles="--", zorder=6, animated=True)
        ax_m.add_collection(self._known)
        ax_m.add_collection(self._guess)
        (self._path_units,) = ax_m.plot([], [], ".", color=_KNOWN_COLOUR, ms=5, zorder=6,
                                        animated=True)
        (self._unit,) = ax_m.plot([], [], "o", mfc="none", mec=_UNIT_COLOUR, mew=2.2, ms=11,
                                  zorder=7, animated=True)
        self._head = fig.text(0.05, 0.95, "", fontsize=13, fontweight="bold", va="center",
                              animated=True)
        self._sub = fig.text(0.05, 0.895, "", fontsize=10, va="center", animated=True)
        self._canvas.draw()
        self._base = self._canvas.copy_from_bbox(fig.bbox)  # the arena and the map alone

    def _cone_polygons(self, i: int) -> list[np.ndarray]:
        world = self.replay.world
        world.set_pose(self._traj[i])
        ranges = np.asarray(world.true_ranges(), dtype=np.float64)
        x, y, h = self._traj[i]
        polys = []
        fan = np.linspace(-self._half_cone, self._half_cone, 7)
        for mount, r in zip(self._mounts, ranges, strict=False):
            angles = h + mount + fan
            reach = self._radius + float(r)
            edge = np.column_stack((x + reach * np.cos(angles), y + reach * np.sin(angles)))
            base = np.array([[x + self._radius * math.cos(h + mount),
                              y + self._radius * math.sin(h + mount)]])
            polys.append(np.vstack((base, edge)))
        return polys

    def _plan_segments(self, plan: Plan | None) -> tuple[list[np.ndarray], list[np.ndarray],
                                                         np.ndarray]:
        if plan is None or not plan.steps:
            return [], [], np.empty((0, 2))
        src = np.array([s.source for s in plan.steps])
        tgt = np.array([s.target for s in plan.steps])
        x, y, dx, dy, _ = link_segments(self._rows, self._cols, src, tgt, self._toroidal)
        known: list[np.ndarray] = []
        guessed: list[np.ndarray] = []
        for k, step in enumerate(plan.steps):
            seg = np.array([[x[k], y[k]], [x[k] + dx[k], y[k] + dy[k]]], dtype=np.float64)
            (guessed if step.guessed else known).append(seg)
        r, c = np.divmod(tgt, self._cols)
        return known, guessed, np.column_stack((c, r)).astype(np.float64)

    def _texts(self, i: int) -> tuple[str, str]:
        rec = self.replay.record
        n = self.n_frames - 1
        plan = self.replay.plans[i] if i < len(self.replay.plans) else None
        unit = self._units[i] if i < len(self._units) else -1
        if i < len(self._actions):
            a = self._actions[i]
            head = f"step {i} of {n}: action {i + 1} is {a} ({_action_name(a)})"
            guess = plan is not None and plan.first_is_guess
            sub = (f"perceived unit {unit}; plan of {plan.length if plan else 0} links to goal "
                   f"unit {self._goal_unit}" + (", its first link a guess" if guess else ""))
            return head, sub
        reason = str(rec.get("reason", "?"))
        state = "complete" if rec.get("complete") else "incomplete"
        where = "arrived" if self.replay.arrived else "did not arrive"
        head = (f"end after {n} action{'' if n == 1 else 's'}: {state}, "
                f"{_REASONS.get(reason, reason)}")
        sub = (f"perceived unit {unit} (goal unit {self._goal_unit}); {where}: ends "
               f"{float(rec['final_distance_m']):.2f} m and "
               f"{abs(float(rec['final_heading_error_deg'])):.0f} deg from the goal pose")
        return head, sub

    def frame(self, i: int) -> np.ndarray:
        """Frame ``i`` as ``(height, width, 3)`` RGB bytes."""
        if not 0 <= i < self.n_frames:
            raise IndexError(f"frame {i} of a step-through of {self.n_frames} frames")
        x, y, h = (float(v) for v in self._traj[i])
        self._cones.set_verts(self._cone_polygons(i))
        self._trail.set_data(self._traj[: i + 1, 0], self._traj[: i + 1, 1])
        self._body.set_center((x, y))
        reach = 1.6 * self._radius
        self._heading.set_data([x, x + reach * math.cos(h)], [y, y + reach * math.sin(h)])
        plan = self.replay.plans[i] if i < len(self.replay.plans) else None
        known, guessed, ends = self._plan_segments(plan)
        self._known.set_segments(known)
        self._guess.set_segments(guessed)
        self._path_units.set_data(ends[:, 0], ends[:, 1])
        if i < len(self._units):
            r, c = divmod(self._units[i], self._cols)
            self._unit.set_data([c], [r])
        else:
            self._unit.set_data([], [])
        head, sub = self._texts(i)
        self._head.set_text(head)
        self._sub.set_text(sub)
        canvas = self._canvas
        canvas.restore_region(self._background)
        changing = [self._cones, self._trail, self._body, self._heading, self._known,
                    self._guess, self._path_units, self._unit]
        for artist in changing + ([self._head, self._sub] if self.header else []):
            self.figure.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    def frames(self) -> Iterator[np.ndarray]:
        """Every frame, in order."""
        for i in range(self.n_frames):
            yield self.frame(i)

    def captions(self) -> list[str]:
        """One line per frame: what its header says."""
        return [" -- ".join(self._texts(i)) for i in range(self.n_frames)]

    @property
    def title(self) -> str:
        """The run's name: task, planner and run."""
        s = self.replay.spec
        return f"Task {s.task}, {s.planner} planner, run {s.run}"


def html_page(frames_png: Sequence[bytes], captions: Sequence[str], title: str, *,
              fps: float = 4.0, key: str = "") -> str:
    """One self-contained page: the frames as PNG data URIs, a slider and play/pause.

    No external script or style. The page honours ``?frame=N``: it moves the slider to frame
    ``N`` (as a reader would: the slider's ``input`` event shows the frame), and the shown frame's
    number is the image's ``data-frame`` attribute. ``key`` (:func:`page_key`) is kept in a
    ``<meta name="subsymbolic-step-through">`` tag, so that a page already written for the same
    run need not be drawn again.

    Examples
    --------
    >>> page = html_page([b"\\x89PNG"], ["start"], "demo")
    >>> page.startswith("<!DOCTYPE html>"), 'type="range"' in page, "<script src" in page
    (True, True, False)
    """
    if len(frames_png) != len(captions) or not frames_png:
        raise ValueError("one caption per frame, at least one frame")
    uris = ["data:image/png;base64," + base64.b64encode(f).decode("ascii") for f in frames_png]
    data = json.dumps({"frames": uris, "captions": list(captions)}).replace("</", "<\\/")
    last = len(frames_png) - 1
    delay = max(1, round(1000.0 / fps))
    t = html.escape(title)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="subsymbolic-step-through" content="{html.escape(key)}">
<title>{t}: step-through</title>
<style>
body {{ font-family: sans-serif; margin: 1em; }}
#frame {{ max-width: 100%; border: 1px solid #ccc; }}
.controls {{ display: flex; gap: 1em; align-items: center; margin: 0.5em 0; }}
#slider {{ flex: 1; }}
#caption {{ font-size: 0.95em; min-height: 2.4em; }}
</style></head>
<body>
<h1>{t}: step-through</h1>
<div class="controls"><button id="play" type="button">play</button>
<input id="slider" type="range" min="0" max="{last}" value="0" step="1" aria-label="step">
<span id="counter">0 / {last}</span></div>
<p id="caption"></p>
<img id="frame" alt="the run at the chosen step" data-frame="0" src="{uris[0]}">
<script id="data" type="application/json">{data}</script>
<script>
(function () {{
  var data = JSON.parse(document.getElementById("data").textContent);
  var slider = document.getElementById("slider"), img = document.getElementById("frame");
  var caption = document.getElementById("caption"), counter = document.getElementById("counter");
  var button = document.getElementById("play"), timer = null;
  function show(i) {{
    img.src = data.frames[i]; img.setAttribute("data-frame", String(i));
    caption.textContent = data.captions[i]; counter.textContent = i + " / {last}";
  }}
  slider.addEventListener("input", function () {{ show(Number(slider.value)); }});
  function stop() {{ clearInterval(timer); timer = null; button.textContent = "play"; }}
  button.addEventListener("click", function () {{
    if (timer !== null) {{ stop(); return; }}
    if (Number(slider.value) >= {last}) {{ slider.value = 0; show(0); }}
    button.textContent = "pause";
    timer = setInterval(function () {{
      var i = Number(slider.value) + 1;
      if (i > {last}) {{ stop(); return; }}
      slider.value = i; show(i);
    }}, {delay});
  }});
  var asked = new URLSearchParams(window.location.search).get("frame");
  if (asked !== null && /^[0-9]+$/.test(asked)) {{
    slider.value = Math.min(Number(asked), {last});
    slider.dispatchEvent(new Event("input"));
  }} else {{ show(0); }}
}})();
</script>
</body></html>
"""


def write_animation(steps: StepThrough, out: str | os.PathLike[str], *,
                    fps: float = 4.0) -> Path:
    """Write a step-through as ``.gif``, ``.mp4`` (needs ``imageio-ffmpeg``, the ``video``
    extra) or ``.html`` (:func:`html_page`), by the suffix of ``out``; returns ``out``.

    Raises
    ------
    InputError
        For another suffix, or an MP4 without ``imageio-ffmpeg``.

    Examples
    --------
    >>> # write_animation(StepThrough(replay), "run.gif", fps=4)
    """
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix not in ANIMATION_SUFFIXES:
        raise InputError(f"an animation is one of {', '.join(ANIMATION_SUFFIXES)}, "
                         f"not {path.suffix or 'a file without a suffix'}", path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".html":
        if steps.header:  # the page shows the header as text: frames without it
            steps = StepThrough(steps.replay, dpi=steps.dpi, header=False)
        pngs = [encode_png(f, None, steps.dpi) for f in steps.frames()]
        atomic_write_text(path, html_page(pngs, steps.captions(), steps.title, fps=fps,
                                          key=page_key(steps.replay.record, steps.dpi, fps)))
        return path
    frames = np.stack(list(steps.frames()))
    if suffix == ".gif":
        atomic_write_bytes(path, gif_bytes(frames, fps))
        return path
    try:
        import imageio.v3 as iio
        import imageio_ffmpeg  # noqa: F401  (the writer's own import fails less clearly)
    except ImportError:
        raise InputError("an MP4 needs imageio-ffmpeg: pip install 'subsymbolic[video]'",
                         path) from None
    partial = path.with_name(f".{path.name}.partial.mp4")
    try:  # written beside it, then renamed: a failed write leaves no half file
        iio.imwrite(partial, frames, plugin="FFMPEG", extension=".mp4", fps=fps,
                    codec="libx264", macro_block_size=16)
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)
    return path


def gif_bytes(frames: np.ndarray, fps: float) -> bytes:
    """``(n, height, width, 3)`` frames as a looping GIF, ``fps`` frames a second.

    One palette for every frame, made once from a sample of them and the step-through's own
    colours (quantising each frame on its own is most of a GIF's time, and flickers).

    Examples
    --------
    >>> data = gif_bytes(np.zeros((3, 4, 5, 3), dtype=np.uint8), 4.0)
    >>> data[:6]
    b'GIF89a'
    """
    from PIL import Image

    n = int(frames.shape[0])
    sample = frames[:: max(1, n // 8)]
    own = np.array([[int(c[k:k + 2], 16) for k in (1, 3, 5)] for c in _OWN_COLOURS]
                   + [[g, g, g] for g in range(0, 256, 8)], dtype=np.uint8)  # and greys
    strip = np.broadcast_to(np.repeat(own, 4, axis=0)[None], (4, 4 * len(own), 3))
    pad = np.full((4, frames.shape[2], 3), 255, dtype=np.uint8)
    pad[:, : strip.shape[1]] = strip[:, : frames.shape[2]]
    palette = Image.fromarray(np.concatenate([*sample, pad], axis=0)).quantize(
        colors=255, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE)
              for f in frames]
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                   duration=max(20, round(1000.0 / fps)), loop=0)
    return buf.getvalue()


def write_step_throughs(config: Config, tasks: Sequence[Task], model: Any, arena: Any,
                        runs: Sequence[tuple[Mapping[str, Any], Path]], *,
                        dpi: int = 64) -> None:
    """Write the HTML step-through of each ``(stored run, page path)``: the report's example runs.

    Inside :func:`~subsymbolic.report.render_pool.background_rendering` the runs are shared
    among the renderers, each drawing its share on one reused figure. A page already written
    for the same run (:func:`page_key`) is not drawn again. A run whose replay does not repeat
    the stored record gets no page (an old page of that name is removed): a step-through of
    another run would mislead.

    Examples
    --------
    >>> # write_step_throughs(config, tasks, model, arena, [(row, Path("figures/run_t1_rbf.html"))])
    """
    items = list(runs)
    shares = max(1, min(background_workers(), len(items)))
    for k in range(shares):
        share = items[k::shares]
        if share:
            run_in_background(
                functools.partial(_write_pages, config, tasks, model, arena, share, dpi),
                f"{share[0][1].name} and {len(share) - 1} more", figures=len(share))


def page_key(record: Mapping[str, Any], dpi: int, fps: float) -> str:
    """What a step-through page shows, as a hash: the stored run (all but its wall time), the
    frames' resolution and speed, and :data:`PAGE_FORMAT`.

    Examples
    --------
    >>> a, b = ({"task": 1, "wall_s": s} for s in (1.0, 2.0))
    >>> page_key(a, 64, 4.0) == page_key(b, 64, 4.0)
    True
    """
    import hashlib

    shown = {k: v for k, v in record.items() if k not in UNREPEATABLE and k != "committed_utc"}
    text = json.dumps([PAGE_FORMAT, dpi, fps, shown], sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]


def _page_is_current(page: Path, key: str) -> bool:
    """Whether ``page`` is a step-through already written with ``key`` (its head says so)."""
    try:
        with open(page, "rb") as fh:
            head = fh.read(512)
    except OSError:
        return False
    return f'name="subsymbolic-step-through" content="{key}"'.encode() in head


def _write_pages(config: Config, tasks: Sequence[Task], model: Any, arena: Any,
                 share: Sequence[tuple[Mapping[str, Any], Path]], dpi: int) -> None:
    todo = [(row, page) for row, page in share
            if not _page_is_current(page, page_key(row, dpi, _FPS))]
    if not todo:  # every page is the one this run would give: nothing is drawn again
        return
    context = RunContext(config, model, tuple(tasks), arena=arena)
    steps: StepThrough | None = None  # one figure for them all: the arena and map drawn once
    for row, page in todo:
        try:
            again = replay(context, row)
        except InputError:
            page.unlink(missing_ok=True)
            continue
        if steps is None:
            steps = StepThrough(again, dpi=dpi, header=False)
        else:
            steps.use(again)
        write_animation(steps, page, fps=_FPS)
