"""The blocks a report is made of: headings, paragraphs, bullets, tables, figures.

A report is first built as a list of these (:mod:`subsymbolic.report.report` for the experiment,
:mod:`subsymbolic.report.study_report` for a study); :mod:`subsymbolic.report.render` turns the
same list into Markdown and into HTML, so the two always say the same.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from subsymbolic.report.tables import Table

__all__ = ["Block", "Bullets", "Gallery", "Heading", "Image", "Paragraph", "Report", "Table"]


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


@dataclass
class Report:
    """The report's content, in order, plus the facts the CLI may print."""

    title: str
    blocks: list[Block] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)

    def add(self, *blocks: Block) -> None:
        """Append blocks."""
        self.blocks.extend(blocks)
