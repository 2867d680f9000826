"""The interactive ``report.html`` of an optimization: baseline and optimum side by side, convergence, design.

Same templates, same 3D view and plots as the analysis page (:mod:`vsopt.report.html`).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..optimize.design import variable_unit
from ..optimize.run import OptimizationResult
from .html import analysis_plots, compact, environment, mode_rows, plotly_js, scene_data
from .output import write_atomic
from .plots import COLORS, grid
from .scene import build_scene
from .units import SCALE
from .verification import verification_sections


def convergence_figure(r: OptimizationResult) -> dict:
    """Objective and primal/dual infeasibility per IPOPT iteration, each path."""
    lay = grid(
        1, 2, gap=0.1, titles=["objective", "primal and dual infeasibility"], x_title="IPOPT iteration", height=420
    )
    lay["xaxis"]["matches"] = None
    lay["xaxis"]["showticklabels"] = True
    lay["xaxis"]["title"] = {"text": "IPOPT iteration"}
    lay["yaxis2"]["type"] = "log"
    data = []
    for k, (name, s) in enumerate(r.solutions.items()):
        h = s.best.history
        it = list(range(len(h["obj"])))
        c = COLORS[k % len(COLORS)]
        data.append(
            {
                "type": "scatter",
                "mode": "lines+markers",
                "x": it,
                "y": h["obj"],
                "name": f"{name}: objective",
                "line": {"color": c},
            }
        )
        for key, dash in (("inf_pr", "solid"), ("inf_du", "dash")):
            data.append(
                {
                    "type": "scatter",
                    "mode": "lines+markers",
                    "x": it,
                    "y": np.maximum(h[key], 1e-16),
                    "xaxis": "x2",
                    "yaxis": "y2",
                    "line": {"color": c, "dash": dash},
                    "name": f"{name}: {'primal' if key == 'inf_pr' else 'dual'} infeasibility",
                }
            )
    lay["title"] = {"text": "convergence of IPOPT (the best start of each path)", "x": 0.02}
    return {"data": data, "layout": lay}


def design_figure(r: OptimizationResult) -> dict:
    """Each design variable's start and optimum as a fraction of its bounds (0 lower, 1 upper)."""
    d, sol = r.design, r.final
    z_opt, z_start = d.to_scaled(sol.values), d.to_scaled(d.start)
    text = [
        f"{n}: {v:.6g} {variable_unit(n)} in [{lo:.6g}, {hi:.6g}]" + (f", active {a} bound" if a else "")
        for n, v, lo, hi, a in zip(d.names, sol.values, d.lower, d.upper, sol.active)
    ]
    start_text = [f"{n} start: {v:.6g} {variable_unit(n)}" for n, v in zip(d.names, d.start)]
    names = list(d.names)
    data = [
        {
            "type": "bar",
            "orientation": "h",
            "y": names,
            "x": z_opt,
            "name": "optimum",
            "hovertext": text,
            "hoverinfo": "text",
            "marker": {"color": ["#d62728" if a else "#1f77b4" for a in sol.active]},
        },
        {
            "type": "scatter",
            "mode": "markers",
            "y": names,
            "x": z_start,
            "name": "start",
            "hovertext": start_text,
            "hoverinfo": "text",
            "marker": {"symbol": "diamond", "size": 10, "color": "black"},
        },
    ]
    lay = {
        "height": 120 + 40 * len(names),
        "margin": {"l": 90, "r": 20, "t": 50, "b": 50},
        "xaxis": {"range": [0, 1], "title": {"text": "position within the bounds (0 lower, 1 upper)"}},
        "title": {"text": "design variables within their bounds (red: an active bound)", "x": 0.02},
        "legend": {"orientation": "h", "y": -0.3},
    }
    return {"data": data, "layout": lay}


def frequencies_figure(r: OptimizationResult) -> dict:
    """Natural frequencies before and after against the drive and its margin band; hover gives each mode."""
    fe = r.baseline.params.omega / (2 * np.pi)
    margin = r.loaded.config.optimize.limits.frequency_margin
    data = []
    for k, (label, res) in enumerate((("baseline", r.baseline), ("optimized", r.optimized))):
        f = res.modal.natural_frequencies_hz
        names = [
            f"{label} mode {j + 1}: {m.frequency_hz:.3f} Hz ({', '.join(m.dominant)})"
            for j, m in enumerate(res.modal.modes)
        ]
        data.append(
            {
                "type": "scatter",
                "mode": "markers",
                "x": f,
                "y": [label] * len(f),
                "name": label,
                "hovertext": names,
                "hoverinfo": "text",
                "marker": {"size": 12, "color": COLORS[k]},
            }
        )
    data.append(
        {
            "type": "scatter",
            "mode": "lines",
            "x": [fe, fe],
            "y": ["baseline", "optimized"],
            "name": f"drive {fe:.3f} Hz",
            "line": {"color": "black", "width": 2},
        }
    )
    shapes = []
    if margin is not None:
        shapes.append(
            {
                "type": "rect",
                "xref": "x",
                "yref": "paper",
                "x0": (1 - margin) * fe,
                "x1": (1 + margin) * fe,
                "y0": 0,
                "y1": 1,
                "fillcolor": "rgba(214,39,40,0.12)",
                "line": {"width": 0},
            }
        )
    lay = {
        "height": 300,
        "margin": {"l": 90, "r": 20, "t": 50, "b": 50},
        "shapes": shapes,
        "xaxis": {"title": {"text": "natural frequency [Hz]"}},
        "title": {
            "text": "natural frequencies against the drive"
            + (f" and its ±{100 * margin:.0f} % band (shaded)" if margin is not None else ""),
            "x": 0.02,
        },
    }
    return {"data": data, "layout": lay}


def share_view(a: dict, b: dict) -> None:
    """Give the same motion of two scenes one colour range and one enlargement, so that they compare at a glance."""
    for ma, mb in zip(a["motions"], b["motions"]):
        along = [v for v in ma["along"] + mb["along"] if v is not None]
        crange = [min(along), max(along)]
        scale = min(ma["scale"], mb["scale"])  # the enlargement: drawn = rest + scale x true displacement
        for m in (ma, mb):
            m["crange"] = crange
            m["scale"] = scale


def optimization_html(r: OptimizationResult, summary: dict) -> str:
    """The page of ``r``; its checks against a second method are written from ``summary`` (the summary.json
    content, :func:`vsopt.report.optimization.optimization_summary`) in report.md's words."""
    t0 = time.perf_counter()
    views = []
    for sid, label, res in (
        ("baseline", "baseline", r.baseline),
        ("optimized", "optimized (re-simulated)", r.optimized),
    ):
        scene = build_scene(res)
        g = res.steady()[1].as_dict()
        views.append(
            {
                "sid": sid,
                "label": label,
                "scene": scene_data(scene, res),
                "anchor_note": scene.anchor_note,
                "facts": f"along amplitude {g['along_mean'] * SCALE:.4f} mm, spread {g['along_spread']:.4f}, "
                f"transverse ratio <= {g['transverse_ratio_max']:.4f}, ellipticity <= "
                f"{g['ellipticity_max']:.4f}",
                "modes": mode_rows(res),
            }
        )
    share_view(views[0]["scene"], views[1]["scene"])
    solver = [
        f"{name} path: {s.best.status}, {s.best.iterations} iterations, objective {s.best.objective:.6g}"
        for name, s in r.solutions.items()
    ]
    plots = [
        {
            "id": "design",
            "heading": "Design variables",
            "figure": design_figure(r),
            "note": "the optimum and the start of every design variable, scaled to its bounds; hover for the values.",
        },
        {
            "id": "convergence",
            "heading": "Convergence",
            "figure": convergence_figure(r),
            "note": "IPOPT's iterates; a path that did not converge is not reported as optimized.",
        },
        {
            "id": "frequencies",
            "heading": "Natural frequencies",
            "figure": frequencies_figure(r),
            "note": "modal analysis of the baseline and of the optimized design.",
        },
    ]
    plots = [dict(p, figure=compact(p["figure"])) for p in plots]
    for p in analysis_plots(r.optimized):
        if p["id"] in ("frf", "forced_time", "forced_spectrum"):
            plots.append(dict(p, id=f"optimized_{p['id']}", heading=f"Optimized design: {p['heading'].lower()}"))
    context = {
        "title": f"vsopt optimization: {r.loaded.name}",
        "plotly_js": plotly_js(),
        "verified": r.verified,
        "facts": solver
        + ["design: " + ", ".join(f"{k} = {v:.6g} {variable_unit(k)}" for k, v in r.final.design_dict().items())],
        "warnings": list(r.optimized.warnings),
        "views": views,
        "sections": verification_sections(summary),
        "plots": plots,
    }
    context["build_note"] = f"page data built in {time.perf_counter() - t0:.2f} s"
    return environment().get_template("optimization.html.j2").render(**context)


def write_optimization_html(r: OptimizationResult, summary: dict, path: Path) -> str:
    write_atomic(path, optimization_html(r, summary).encode("utf-8"))
    return path.name
