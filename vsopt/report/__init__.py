"""Reports: summary JSON, figures, Markdown, and the atomic results folder.

:func:`write_analysis` (:mod:`vsopt.report.analysis`) writes an analysis run's folder; the optimizer's,
the study's and the sensitivity's writers have their own modules, the shared writing utilities theirs
(:mod:`vsopt.report.output`: the results folder; :mod:`vsopt.report.writing`: JSON and CSV files).
"""

from .analysis import FIGURE_KINDS, write_analysis
from .summary import analysis_summary

__all__ = ["FIGURE_KINDS", "analysis_summary", "write_analysis"]
