"""Reports: summary JSON, figures, Markdown, and the atomic results folder."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.pipeline import AnalysisResult
from .figures import analysis_figures
from .markdown import analysis_report
from .process_figures import process_figures
from .output import atomic_directory, write_json
from .summary import analysis_summary


def write_analysis(result: AnalysisResult, out_dir: str | Path) -> Path:
    """Write summary.json, timeseries.npz, figures and report.md; replaces ``out_dir`` whole."""
    summary = analysis_summary(result)
    with atomic_directory(out_dir) as tmp:
        write_json(tmp / "summary.json", summary)
        arrays = dict(result.frf.arrays())
        for name in ("free", "forced"):
            ts = getattr(result, name)
            if ts is not None:
                arrays.update(ts.arrays(name))
        np.savez_compressed(tmp / "timeseries.npz", **arrays)
        figures = analysis_figures(result, tmp)
        if result.material is not None:
            figures.update(process_figures(result, tmp))
        (tmp / "report.md").write_text(analysis_report(summary, figures), encoding="utf-8")
    return Path(out_dir)


__all__ = ["write_analysis", "analysis_summary"]
