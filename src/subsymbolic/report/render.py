"""Rendering a report's blocks as Markdown and as one self-contained HTML page.

The HTML embeds every figure as a base64 PNG data URI (linking the full-size PNG and PDF beside
it), so the page needs no other file.
"""

from __future__ import annotations

import base64
import html
import os
from pathlib import Path

from subsymbolic.errors import InputError
from subsymbolic.report.blocks import Bullets, Gallery, Heading, Image, Paragraph, Report
from subsymbolic.report.tables import Table, html_table, markdown_table

__all__ = ["render_html", "render_markdown"]


def render_markdown(report: Report) -> str:
    """The report as Markdown (figures as relative image links).

    Examples
    --------
    >>> r = Report("T", [Heading("T", 1), Table(("a", "b"), (("1", "2"),))])
    >>> print(render_markdown(r))
    # T
    <BLANKLINE>
    | a | b |
    |---|---|
    | 1 | 2 |
    <BLANKLINE>
    """
    out: list[str] = []
    for block in report.blocks:
        if isinstance(block, Heading):
            out.append(f"{'#' * block.level} {block.text}\n")
        elif isinstance(block, Paragraph):
            out.append(block.text + "\n")
        elif isinstance(block, Bullets):
            out.append("\n".join(f"- {item}" for item in block.items) + "\n")
        elif isinstance(block, Table):
            out.append(markdown_table(block))
        elif isinstance(block, Image):
            out.append(f"![{block.caption}]({block.path})\n\n*{block.caption}*\n")
        elif isinstance(block, Gallery):
            out.append("\n".join(f"![{im.caption}]({im.path})" for im in block.images) + "\n")
    return "\n".join(out)


_CSS = """
body { font-family: -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif; max-width: 1100px;
       margin: 2em auto; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { border-bottom: 2px solid #444; padding-bottom: .2em; }
h2 { border-bottom: 1px solid #bbb; padding-bottom: .15em; margin-top: 2em; }
.table { overflow-x: auto; }
table { border-collapse: collapse; margin: .8em 0; font-size: .9em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: right; }
th { background: #f0f0f0; }
td:first-child, th:first-child, td.text, th.text { text-align: left; }
caption { caption-side: bottom; text-align: left; font-size: .85em; color: #555;
          padding-top: .3em; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: .85em; color: #555; }
.full { white-space: nowrap; }
.gallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(520px, 1fr));
           gap: .8em; }
"""


def _html_inline(text: str) -> str:
    parts = html.escape(text).split("**")
    return "".join(f"<strong>{p}</strong>" if i % 2 else p for i, p in enumerate(parts))


def _data_uri(path: Path) -> str:
    try:
        data = path.read_bytes()
    except OSError as e:
        raise InputError(f"cannot read figure ({e})", path) from None
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def render_html(report: Report, base: str | os.PathLike[str]) -> str:
    """The report as one self-contained HTML page; figures (paths relative to ``base``) are
    embedded as base64 PNG data URIs.

    Examples
    --------
    >>> r = Report("T", [Heading("T", 1), Paragraph("a **b** <c>")])
    >>> "<strong>b</strong> &lt;c&gt;" in render_html(r, ".")
    True
    """
    root = Path(base)
    body: list[str] = []

    def figure(im: Image) -> str:
        # the page is self-contained; the links open the full-size files beside it
        png = html.escape(im.path)
        pdf = html.escape(str(Path(im.path).with_suffix(".pdf")))
        links = f' <a href="{png}">PNG</a>'
        if (root / Path(im.path).with_suffix(".pdf")).exists():
            links += f' · <a href="{pdf}">PDF</a>'
        steps = Path(im.path).with_suffix(".html")  # a run's step-through (report.animation)
        if (root / steps).exists():
            links += f' · <a href="{html.escape(str(steps))}">step-through</a>'
        return (f'<figure><a href="{png}"><img src="{_data_uri(root / im.path)}" '
                f'alt="{html.escape(im.caption)}"></a>'
                f'<figcaption>{_html_inline(im.caption)} <span class="full">full size:{links}'
                "</span></figcaption></figure>")

    for block in report.blocks:
        if isinstance(block, Heading):
            body.append(f"<h{block.level}>{_html_inline(block.text)}</h{block.level}>")
        elif isinstance(block, Paragraph):
            body.append(f"<p>{_html_inline(block.text)}</p>")
        elif isinstance(block, Bullets):
            items = "".join(f"<li>{_html_inline(i)}</li>" for i in block.items)
            body.append(f"<ul>{items}</ul>")
        elif isinstance(block, Table):
            # a table wider than the page (Table 1: 16 columns) scrolls in its own box
            body.append(f'<div class="table">{html_table(block, _html_inline)}</div>')
        elif isinstance(block, Image):
            body.append(figure(block))
        elif isinstance(block, Gallery):
            body.append('<div class="gallery">' + "".join(figure(im) for im in block.images)
                        + "</div>")
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{html.escape(report.title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        + "\n".join(body)
        + "\n</body>\n</html>\n"
    )
