"""Short text and HTML summaries of results (a notebook's ``repr`` and ``_repr_html_``).

A summary is a title and a few (label, value) rows; every number says which method produced it.
"""

from __future__ import annotations

import html

from .metrics import AGGREGATES, COORDINATE_DISPLAY, display_text

__all__ = ["amplitude_text", "analysis_rows", "rows_html", "rows_text", "sieve_text"]


def amplitude_text(amplitude: dict, coordinates) -> str:
    """``y 1.3025 mm, psi 0.5287 mrad`` for the named coordinates."""
    return ", ".join(f"{c} {COORDINATE_DISPLAY[c].text(amplitude[c], '.5g')}" for c in coordinates)


def sieve_text(metrics: dict) -> str:
    """The sieve aggregates (as :meth:`SieveMetrics.as_dict` or an optimizer's prediction, SI) in one line."""
    return display_text(metrics, AGGREGATES)


def analysis_rows(result) -> list[tuple[str, str]]:
    """The rows of an :class:`~vsopt.analysis.pipeline.AnalysisResult` summary."""
    m = result.loaded.config.model
    amplitude, sieve = result.steady()
    rows = [
        ("model", f"{m.kinematics}, spring frame {m.spring_frame}"),
        (
            "natural frequencies [Hz] (eigen-analysis)",
            ", ".join(f"{f:.5g}" for f in result.modal.natural_frequencies_hz),
        ),
        (f"steady amplitude ({result.steady_method})", amplitude_text(amplitude, result.dominant_coordinates())),
        (f"sieve ({result.steady_method})", sieve_text(sieve.as_dict())),
    ]
    if result.warnings:
        first = result.warnings[0]
        shown = first if len(first) <= 120 else first[:119].rsplit(" ", 1)[0] + " ..."  # whole words, cut marked
        rows.append(("warnings", f"{len(result.warnings)}: {shown}"))
    return rows


def rows_text(title: str, rows: list[tuple[str, str]]) -> str:
    """``title`` and one indented ``label: value`` line per row."""
    return "\n".join([title] + [f"  {label}: {value}" for label, value in rows])


def rows_html(title: str, rows: list[tuple[str, str]]) -> str:
    """A small HTML table (escaped) for a notebook."""
    body = "".join(
        f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>{html.escape(v)}</td></tr>"
        for k, v in rows
    )
    return f"<div><strong>{html.escape(title)}</strong><table>{body}</table></div>"
