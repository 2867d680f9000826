"""An analysis run's results folder: summary.json, the time series, report.md and the figures asked for."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.pipeline import AnalysisResult
from .markdown import analysis_report
from .output import Owner, atomic_directory
from .parallel import render
from .summary import analysis_summary
from .writing import write_csv, write_json

#: What a run can draw: static PNG figures and the interactive report.html.
FIGURE_KINDS = ("png", "html")


def sieve_points_table(result: AnalysisResult) -> tuple[list[str], list[list]]:
    """The per-point sieve metrics of every method the run has (harmonic; simulated with a forced run):
    (header with units, rows); the first column names the method."""
    blocks = [("harmonic", result.sieve_harmonic)] + ([("simulated", result.sieve)] if result.sieve is not None else [])
    header = ["method", *blocks[0][1].point_table()[0]]
    return header, [[method, *row] for method, metrics in blocks for row in metrics.point_table()[1]]


def write_analysis(
    result: AnalysisResult,
    out_dir: str | Path,
    force: bool = False,
    figures: tuple[str, ...] = FIGURE_KINDS,
    model=None,
) -> Path:
    """Write summary.json, timeseries.npz (and each simulation as timeseries_<name>.csv: free, forced,
    transient), sieve_points.csv,
    report.md and the figures asked for; replaces ``out_dir`` whole.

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
        # the figures, the page and the CSV files are independent: drawn and written in parallel (parallel.py)
        files = {}
        for name in ("free", "forced"):  # the same samples as named columns with units, beside the npz
            ts = getattr(result, name)
            if ts is not None:
                files[f"timeseries_{name}.csv"] = _csv_job(tmp / f"timeseries_{name}.csv", ts.table)
        if result.transient is not None:
            run = result.transient.run
            files["timeseries_transient.csv"] = _csv_job(tmp / "timeseries_transient.csv", run.table)
        files["sieve_points.csv"] = _csv_job(tmp / "sieve_points.csv", lambda: sieve_points_table(result))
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
        done = render({**_slowest_first(jobs), **files})
        drawn = _report_order({k: done[k] for k in jobs}, first)
        (tmp / "report.md").write_text(analysis_report(summary, drawn), encoding="utf-8")
    return Path(out_dir)


def _csv_job(path: Path, table):
    """A job writing ``table()`` (header, rows) to ``path``; returns the file's name."""

    def job() -> str:
        write_csv(path, *table())
        return path.name

    return job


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


__all__ = ["FIGURE_KINDS", "write_analysis"]
