"""What moves the failure level: the sensitivity studies found beside the run directory."""

from __future__ import annotations

from subsymbolic.report.blocks import Report
from subsymbolic.report.sections import ReportInputs
from subsymbolic.report.sections.front import TITLE

__all__ = ["studies"]


def studies(inputs: ReportInputs) -> Report:
    """The figure, the sentences on where the paper's level is matched and a link to the
    ``study.html`` of every study of the same arena found beside the run directory
    (:func:`subsymbolic.report.study_report.paper_report_blocks`); without one, nothing (the
    "How to read this" section points to ``subsymbolic study``)."""
    # imported here: study_report needs the study engine, which a report of a run directory
    # without a study never has to load
    from subsymbolic.report.study_report import paper_report_blocks

    part = Report(TITLE)
    part.add(*paper_report_blocks(inputs.root))
    return part
