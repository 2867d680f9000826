"""A study's ``report.html`` on the shared templates: the cases as a sortable table and, for a one-parameter
sweep, every metric against the swept parameter as interactive plots.

Takes the study report's plain table (``vsopt.study.report.case_table``: a header and one dict a case), not
the study run, so that the report package does not import the study package.
"""

from __future__ import annotations

import time

import numpy as np

from ..analysis.metrics import DESIGN_METRICS, METRICS
from .html import compact, environment, plotly_js
from .plots import COLORS, grid

#: Metrics plotted against a swept parameter: (column, title with unit, display factor), from the metric table.
SWEPT = tuple((k, METRICS[k].heading, METRICS[k].scale) for k in DESIGN_METRICS)


def cell(v) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        return f"{v:.6g}"
    return str(v)


def sweep_figure(rows: list[dict], key: str, key_label: str, scale: float) -> dict:
    """The metrics of the finished cases against ``key`` (displayed as value x ``scale``); failed cases marked."""
    ok = sorted((r for r in rows if r["status"] == "ok" and r.get(key) is not None), key=lambda r: r[key])
    bad = [r for r in rows if r["status"] != "ok" and r.get(key) is not None]
    lay = grid(3, 2, titles=[t for _, t, _ in SWEPT], x_title=key_label, height=800)
    data = []
    for k, (col, title, f) in enumerate(SWEPT):
        xa, ya = (f"x{'' if k == 0 else k + 1}", f"y{'' if k == 0 else k + 1}")
        x = [r[key] * scale for r in ok]
        y = [r[col] * f if r.get(col) is not None else None for r in ok]
        data.append(
            {
                "type": "scatter",
                "mode": "lines+markers",
                "x": x,
                "y": y,
                "xaxis": xa,
                "yaxis": ya,
                "name": title,
                "line": {"color": COLORS[k % len(COLORS)]},
                "showlegend": False,
                "hovertext": [f"case {r['id']}" for r in ok],
                "hovertemplate": f"{key_label} %{{x:.4g}}<br>{title} %{{y:.4g}}<br>%{{hovertext}}<extra></extra>",
            }
        )
        if bad:
            lo = min((v for v in y if v is not None), default=0.0)
            data.append(
                {
                    "type": "scatter",
                    "mode": "markers",
                    "x": [r[key] * scale for r in bad],
                    "y": [lo] * len(bad),
                    "xaxis": xa,
                    "yaxis": ya,
                    "name": "failed or infeasible case",
                    "showlegend": k == 0,
                    "marker": {"symbol": "x", "size": 11, "color": "#d62728"},
                    "hovertext": [f"case {r['id']}: {r['status']} {r.get('error', '')}" for r in bad],
                    "hoverinfo": "text",
                }
            )
    lay["title"] = {"text": f"metrics against {key_label}", "x": 0.02}
    return {"data": data, "layout": lay}


def pareto_figure(rows: list[dict], criteria: list[tuple]) -> dict:
    """Every pair of criteria ((column, label, display factor, sense) each); the rows' ``pareto`` flag
    (True non-dominated, False dominated, None not taking part) marks the front."""
    part = [r for r in rows if r.get("pareto") is not None]
    pairs = [(a, b) for i, a in enumerate(criteria) for b in criteria[i + 1 :]]
    ncol = min(3, len(pairs))
    nrow = -(-len(pairs) // ncol)
    lay = grid(nrow, ncol, gap=0.1, height=380 * nrow)
    data = []
    for k, (a, b) in enumerate(pairs):
        sx = "" if k == 0 else str(k + 1)
        xa = lay[f"xaxis{sx}"]
        xa.pop("matches", None)
        xa.update(showticklabels=True, title={"text": f"{a[1]} ({a[3]})", "font": {"size": 11}})
        lay[f"yaxis{sx}"]["title"] = {"text": f"{b[1]} ({b[3]})", "font": {"size": 11}}
        for on, label, marker in (
            (False, "dominated", {"symbol": "circle-open", "size": 9, "color": "#7f7f7f"}),
            (True, "non-dominated", {"symbol": "circle", "size": 10, "color": "#d62728"}),
        ):
            sel = [r for r in part if r["pareto"] is on]
            data.append(
                {
                    "type": "scatter",
                    "mode": "markers",
                    "x": [r[a[0]] * a[2] for r in sel],
                    "y": [r[b[0]] * b[2] for r in sel],
                    "xaxis": f"x{sx}",
                    "yaxis": f"y{sx}",
                    "name": label,
                    "showlegend": k == 0,
                    "legendgroup": label,
                    "marker": marker,
                    "hovertext": [f"case {r['id']} ({label})" for r in sel],
                    "hovertemplate": "%{x:.5g}, %{y:.5g}<br>%{hovertext}<extra></extra>",
                }
            )
    for ax in range(len(pairs), nrow * ncol):
        sx = "" if ax == 0 else str(ax + 1)
        lay[f"xaxis{sx}"]["visible"] = False
        lay[f"yaxis{sx}"]["visible"] = False
    lay["title"] = {"text": "Pareto front: " + ", ".join(f"{c[0]} ({c[3]})" for c in criteria), "x": 0.02}
    return {"data": data, "layout": lay}


def study_html(
    name: str,
    header: list[str],
    rows: list[dict],
    counts: str,
    swept: tuple | None = None,
    pareto: list[tuple] | None = None,
) -> str:
    """The page; ``swept`` is (column, label with unit, display factor) of a one-parameter sweep, else None;
    ``pareto`` the study's criteria as (column, label with unit, display factor, min/max), else None."""
    t0 = time.perf_counter()
    plots = []
    if pareto and any(r.get("pareto") is not None for r in rows):
        plots.append(
            {
                "id": "pareto",
                "heading": "Pareto front",
                "figure": compact(pareto_figure(rows, pareto)),
                "note": "verified cases only; filled red: no other case is at least as good in every criterion and "
                "better in one (over all the criteria at once, not only the two of a panel).",
            }
        )
    if swept is not None:
        plots.append(
            {
                "id": "sweep",
                "heading": "Swept metrics",
                "figure": compact(sweep_figure(rows, *swept)),
                "note": "finished cases only; a failed or infeasible case is a red cross (hover for why).",
            }
        )
    context = {
        "title": f"vsopt study: {name}",
        "plotly_js": plotly_js(),
        "counts": counts,
        "plots": plots,
        "table": {"header": header, "rows": [[cell(r.get(h)) for h in header] for r in rows]},
    }
    context["build_note"] = f"page data built in {time.perf_counter() - t0:.2f} s"
    return environment().get_template("study.html.j2").render(**context)
