"""``subsymbolic arena`` commands and the arena figure."""

from __future__ import annotations

import sys
import types
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from typer.testing import CliRunner

from subsymbolic.cli import app
from subsymbolic.errors import InputError
from subsymbolic.report.saver import save_figure
from subsymbolic.world import load_arena
from subsymbolic.world.drawing import arena_figure, plot_arena

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
runner = CliRunner()


def write_arena(folder: Path, text: str, name: str = "arena.toml") -> Path:
    """Write an arena TOML file and return its path."""
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def _one_line_error(result: object, code: int = 2) -> str:
    assert result.exit_code == code, result.output  # type: ignore[attr-defined]
    lines = [ln for ln in result.output.splitlines() if ln.strip()]  # type: ignore[attr-defined]
    assert len(lines) == 1, result.output  # type: ignore[attr-defined]
    assert "Traceback" not in result.output  # type: ignore[attr-defined]
    return lines[0]


def test_arena_show_writes_png_and_pdf(tmp_path: Path) -> None:
    out = tmp_path / "figs" / "lab.png"
    result = runner.invoke(app, ["arena", "show", "lab", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_bytes().startswith(PNG_MAGIC)
    assert out.with_suffix(".pdf").read_bytes().startswith(b"%PDF")
    assert "lab.png" in result.output


def test_arena_show_from_file(tmp_path: Path) -> None:
    source = load_arena("office").source
    assert source is not None
    path = write_arena(tmp_path, Path(source).read_text(encoding="utf-8"), "copy.toml")
    result = runner.invoke(app, ["arena", "show", str(path), "-o", str(tmp_path / "c.png")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "c.png").exists()


def test_arena_show_unknown_arena(tmp_path: Path) -> None:
    result = runner.invoke(app, ["arena", "show", "atlantis", "--out", str(tmp_path / "a.png")])
    line = _one_line_error(result)
    assert "unknown arena 'atlantis'" in line
    assert not (tmp_path / "a.png").exists()


def test_arena_show_malformed_file(tmp_path: Path) -> None:
    path = write_arena(tmp_path, "[[walls]]\npoints = 3\n")
    result = runner.invoke(app, ["arena", "show", str(path), "--out", str(tmp_path / "a.png")])
    line = _one_line_error(result)
    assert str(path) in line and "invalid arena" in line


def test_arena_show_bad_output_suffix(tmp_path: Path) -> None:
    result = runner.invoke(app, ["arena", "show", "lab", "--out", str(tmp_path / "a.jpg")])
    assert ".png or .pdf" in _one_line_error(result)


def test_arena_show_with_dataset(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """--dataset draws ``Experience.load(path).pose_before`` (exploration module stubbed)."""
    loaded: list[Path] = []
    poses = np.column_stack([np.linspace(3, 4, 50), np.linspace(0.5, 1.5, 50), np.zeros(50)])

    class FakeExperience:
        pose_before = poses

        @classmethod
        def load(cls, path: Path) -> FakeExperience:
            loaded.append(Path(path))
            if not Path(path).exists():
                raise InputError("file not found", path)
            return cls()

    fake = types.ModuleType("subsymbolic.exploration")
    fake.Experience = FakeExperience  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "subsymbolic.exploration", fake)
    data = tmp_path / "data.npz"
    data.write_bytes(b"stub")
    out = tmp_path / "traj.png"
    result = runner.invoke(app, ["arena", "show", "lab", "--out", str(out), "--dataset", str(data)])
    assert result.exit_code == 0, result.output
    assert loaded == [data] and out.exists()
    # the trajectory changes the picture
    plain = tmp_path / "plain.png"
    runner.invoke(app, ["arena", "show", "lab", "--out", str(plain)])
    assert plain.read_bytes() != out.read_bytes()
    missing = runner.invoke(
        app, ["arena", "show", "lab", "--out", str(out), "--dataset", str(tmp_path / "no.npz")]
    )
    assert "file not found" in _one_line_error(missing)


def test_arena_list() -> None:
    result = runner.invoke(app, ["arena", "list"])
    assert result.exit_code == 0, result.output
    assert "lab" in result.output and "office" in result.output


def test_plot_arena_draws_everything() -> None:
    arena = load_arena("lab")
    fig = Figure()
    ax = fig.add_subplot()
    traj = np.array([[3.0, 1.0, 0.0], [3.5, 1.0, 0.0], [3.5, 1.4, 1.0]])
    tasks = [((3.0, 1.0, 0.0), (3.8, 1.5, 1.57)), ((2.8, 0.6, 3.0), (4.0, 1.8, -1.0))]
    out = plot_arena(ax, arena, trajectory=traj, tasks=tasks, robot_radius_m=0.2)
    assert out is ax
    labels = {t.get_text() for t in ax.texts}
    assert labels == {"S1", "G1", "S2", "G2"}
    legend_box = ax.get_legend()
    assert legend_box is not None
    legend = [t.get_text() for t in legend_box.get_texts()]
    assert {"walls", "objects", "task area", "exploration region", "trajectory"} <= set(legend)
    traj_line = next(ln for ln in ax.lines if ln.get_label() == "trajectory")
    np.testing.assert_array_equal(traj_line.get_xydata(), traj[:, :2])
    # 4 objects + task area + region + 4 robot discs + 4 arrows
    assert len(ax.patches) == 4 + 2 + 4 + 4
    assert ax.get_aspect() == 1.0
    with pytest.raises(ValueError, match="trajectory"):
        plot_arena(fig.add_subplot(), arena, trajectory=np.zeros(5))


def test_save_figure_is_atomic_and_deterministic(tmp_path: Path) -> None:
    fig = arena_figure(load_arena("office"))
    png, pdf = save_figure(fig, tmp_path / "office.pdf")
    assert png == tmp_path / "office.png" and pdf == tmp_path / "office.pdf"
    first = pdf.read_bytes()
    save_figure(fig, tmp_path / "office")
    assert pdf.read_bytes() == first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["office.pdf", "office.png"]
    with pytest.raises(InputError, match=r"\.png or \.pdf"):
        save_figure(fig, tmp_path / "office.svg")
