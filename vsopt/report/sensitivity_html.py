"""The sensitivity report's ``report.html`` on the shared templates: findings, an interactive elasticity
heat map, a sortable table of every local sensitivity and the static figures embedded.

Takes the report's summary dict (``vsopt.sensitivity.report.summary``), not the result, so that the
report package does not import the sensitivity package.
"""

from __future__ import annotations

import base64
import time
from pathlib import Path

import numpy as np

from .html import compact, environment, plotly_js


def elasticity_figure(local: dict, labels: dict) -> dict:
    """Heat map of the elasticities (parameters x outputs), values on hover."""
    outs = list(local["normalized"])
    pars = [p for p, u in local["normalization"].items() if u == "elasticity"]
    E = np.array([[local["normalized"][o][p] for o in outs] for p in pars], dtype=float)
    lim = float(np.nanmax(np.abs(E))) if np.isfinite(E).any() else 1.0
    data = [
        {
            "type": "heatmap",
            "z": E,
            "x": [labels.get(o, o) for o in outs],
            "y": pars,
            "colorscale": "RdBu",
            "reversescale": True,
            "zmin": -lim,
            "zmax": lim,
            "colorbar": {"title": {"text": "d ln y / d ln p"}},
            "hovertemplate": "%{y} on the %{x}: elasticity %{z:.4f}<extra></extra>",
        }
    ]
    lay = {
        "height": 160 + 22 * len(pars),
        "margin": {"l": 80, "r": 20, "t": 50, "b": 140},
        "title": {"text": "local elasticities at the config's design (CasADi AD)", "x": 0.02},
        "yaxis": {"autorange": "reversed"},
    }
    return {"data": data, "layout": lay}


def sensitivity_rows(local: dict, labels: dict) -> tuple[list[str], list[list[str]]]:
    outs = list(local["normalized"])
    header = ["parameter", "normalization"] + [labels.get(o, o) for o in outs]
    rows = [[p, u] + [f"{local['normalized'][o][p]:.4g}" for o in outs] for p, u in local["normalization"].items()]
    return header, rows


def sensitivity_html(s: dict, figures: list[str], folder: Path, labels: dict) -> str:
    t0 = time.perf_counter()
    header, rows = sensitivity_rows(s["local"], labels)
    images = [{"name": f, "data": base64.b64encode((folder / f).read_bytes()).decode()} for f in figures]
    context = {
        "title": f"vsopt sensitivity: {s['name']}",
        "plotly_js": plotly_js(),
        "findings": s["findings"],
        "ranges": ", ".join(f"{n} [{lo:.4g}, {hi:.4g}]" for n, (lo, hi) in s["ranges"].items()),
        "evaluation": s["evaluation"],
        "plots": [
            {
                "id": "elasticities",
                "heading": "Local elasticities",
                "figure": compact(elasticity_figure(s["local"], labels)),
                "note": "hover a cell for its value; drag to zoom.",
            }
        ],
        "table": {"header": header, "rows": rows},
        "images": images,
    }
    context["build_note"] = f"page data built in {time.perf_counter() - t0:.2f} s"
    return environment().get_template("sensitivity.html.j2").render(**context)
