"""Reports: summary JSON, figures, Markdown, and the atomic results folder."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.pipeline import AnalysisResult
from .markdown import analysis_report
from .output import Owner, atomic_directory, write_json
from .parallel import render
from .summary import analysis_summary

#: What a run can draw: static PNG figures and the interactive report.html.
FIGURE_KINDS = ("png", "html")


def write_analysis(result: AnalysisResult, out_dir: str | Path, force: bool = False,
                   figures: tuple[str, ...] = FIGURE_KINDS, model=None) -> Path:
    """Write summary.json, timeseries.npz, report.md and the figures asked for; replaces ``out_dir`` whole.

    Only a folder vsopt wrote for this config is replaced (unless ``force``): see :mod:`vsopt.report.output`.

    ``figures`` holds any of :data:`FIGURE_KINDS`: ``"png"`` the static figures (linked from report.md),
    ``"html"`` the interactive report.html; ``model`` (the run's SeparatorModel) saves rebuilding it for the 3D view.
    """
    unknown = set(figures) - set(FIGURE_KINDS)
    if unknown:
        raise ValueError(f"unknown figure kinds {sorted(unknown)}; expected any of {FIGURE_KINDS}")
    summary = analysis_summary(result)
    with atomic_directory(out_dir, Owner.of_config("run", result.loaded), force) as tmp:
        write_json(tmp / "summary.json", summary)
        arrays = dict(result.frf.arrays())
        for name in ("free", "forced"):
            ts = getattr(result, name)
            if ts is not None:
                arrays.update(ts.arrays(name))
        if result.transient is not None:
            arrays.update(transient_t=result.transient.run.t, transient_x=result.transient.run.x)
        np.savez_compressed(tmp / "timeseries.npz", **arrays)
        jobs, first = {}, ()
        if "png" in figures:  # matplotlib only when drawing
            from .figures import FIGURE_ORDER as first
            from .figures import analysis_figure_jobs

            jobs.update(analysis_figure_jobs(result, tmp, model))
            if result.material is not None:
                from .process_figures import process_figure_jobs

                jobs.update(process_figure_jobs(result, tmp))
        if "html" in figures:
            from .html import write_analysis_html  # plotly and jinja2 only when a page is written

            jobs["html"] = lambda: write_analysis_html(result, tmp / "report.html", model)
        done = render(_slowest_first(jobs))
        drawn = _report_order({k: done[k] for k in jobs}, first)
        (tmp / "report.md").write_text(analysis_report(summary, drawn), encoding="utf-8")
    return Path(out_dir)


def _slowest_first(jobs: dict) -> dict:
    """The interactive page after the two largest figures (it takes about as long as one of them)."""
    keys = list(jobs)
    if "html" in keys:
        keys.remove("html")
        keys.insert(min(2, len(keys)), "html")
    return {k: jobs[k] for k in keys}


def _report_order(drawn: dict, first: tuple[str, ...]) -> dict:
    """The figures in report.md's order: ``first`` (the analysis figures' own), then the rest as given
    (the process figures, then the page)."""
    head = [k for k in first if k in drawn]
    return {k: drawn[k] for k in head + [k for k in drawn if k not in head]}


__all__ = ["FIGURE_KINDS", "analysis_summary", "write_analysis"]
