"""The blocks a report is made of: headings, paragraphs, bullets, tables, figures.

A report is first built as a list of these (:mod:`subsymbolic.report.report` for the experiment,
:mod:`subsymbolic.report.study_report` for a study); :mod:`subsymbolic.report.render` turns the
same list into Markdown and into HTML, so the two always say the same.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from subsymbolic.report.tables import Table

__all__ = ["Block", "Bullets", "FigureJob", "Gallery", "Heading", "Image", "Paragraph", "Report",
           "Table"]


@dataclass(frozen=True)
class Heading:
    """A section heading (level 1 is the title)."""

    text: str
    level: int = 2


@dataclass(frozen=True)
class Paragraph:
    """Plain text; ``**bold**`` is the only markup, rendered in both formats."""

    text: str


@dataclass(frozen=True)
class Bullets:
    """A bulleted list of plain-text items."""

    items: tuple[str, ...]


@dataclass(frozen=True)
class Image:
    """A figure: a PNG file (relative to the report's directory) and its caption."""

    path: str
    caption: str


@dataclass(frozen=True)
class Gallery:
    """Several small figures side by side."""

    images: tuple[Image, ...]


Block = Heading | Paragraph | Bullets | Table | Image | Gallery


@dataclass(frozen=True)
class FigureJob:
    """Figures a report shows, still to be drawn: ``draw()`` draws them and writes their files.

    ``step`` names the job (in progress messages, and for the order figures are drawn in).
    """

    step: str
    draw: Callable[[], object]


@dataclass
class Report:
    """The report's content, in order, and the figures to draw for its images.

    Building a report writes nothing: its :class:`Image` blocks name the PNG files that its
    ``figures`` jobs write when they are run.
    """

    title: str
    blocks: list[Block] = field(default_factory=list)
    figures: list[FigureJob] = field(default_factory=list)

    def add(self, *blocks: Block) -> None:
        """Append blocks."""
        self.blocks.extend(blocks)

    def extend(self, other: Report) -> None:
        """Append the blocks and the figure jobs of ``other``."""
        self.blocks.extend(other.blocks)
        self.figures.extend(other.figures)
