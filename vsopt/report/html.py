"""The self-contained interactive ``report.html`` of a run (jinja2 templates, plotly.js embedded).

plotly and jinja2 are imported here only, and this module is imported only when an HTML
report is asked for, so runs without one do not pay for them.
"""

from __future__ import annotations

import functools
import time
from pathlib import Path

import jinja2
import numpy as np

from ..analysis.metrics import METRICS
from ..analysis.pipeline import METHODS, AnalysisResult
from ..model.parameters import COORDINATES
from ..model.separator import SeparatorModel
from .output import write_atomic
from .plots import decimation_note, frf_figure, spectrum_figure, time_history, transient_figure
from .scene import BOX_EDGES, Scene, build_scene
from .units import SCALE, SYMBOL
from .writing import to_jsonable

#: Significant digits of the numbers on the page (the files keep full precision).
DIGITS = 5

#: The drawn motion's largest displacement starts at this fraction of the frame's largest dimension.
DEFAULT_SHOW = 0.06


@functools.lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    """The templates of vsopt/report/templates, HTML-escaped, failing on an undefined name."""
    return jinja2.Environment(
        loader=jinja2.PackageLoader("vsopt.report", "templates"),
        autoescape=jinja2.select_autoescape(("html", "j2")),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )


@functools.lru_cache(maxsize=1)
def plotly_js() -> str:
    """plotly.js (minified) from the installed plotly package, to embed: the page needs no network."""
    from plotly.offline import get_plotlyjs

    return get_plotlyjs()


def rounded(a, digits: int = DIGITS):
    """``a`` rounded to ``digits`` significant digits, as JSON-able lists (non-finite values become null)."""
    a = np.asarray(a, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        mag = np.where(a != 0, 10.0 ** (digits - 1 - np.floor(np.log10(np.abs(a)))), 1.0)
        out = np.where(np.isfinite(a), np.round(a * mag) / mag, np.nan)
    return to_jsonable(out)


def compact(fig):
    """A figure dict with every array rounded for the page."""
    if isinstance(fig, dict):
        return {k: compact(v) for k, v in fig.items()}
    if isinstance(fig, (list, tuple)):
        if fig and all(isinstance(v, (int, float, np.floating)) or v is None for v in fig):
            return [None if v is None else rounded(v) for v in fig]
        return [compact(v) for v in fig]
    if isinstance(fig, np.ndarray):
        return rounded(fig) if fig.dtype.kind == "f" else to_jsonable(fig)
    return to_jsonable(fig)


def point_hover(scene: Scene, k: int) -> list[str]:
    m = scene.motions[k].metrics
    return [
        f"sieve point y = {p[1] * 1e3:.0f} mm, z = {p[2] * 1e3:.0f} mm<br>along amplitude {a * SCALE:.4f} mm<br>"
        f"transverse ratio {tr:.4f}<br>ellipticity {el:.4f}<br>direction error {np.degrees(de):.2f} deg"
        for p, a, tr, el, de in zip(m.points, m.along, m.transverse_ratio, m.ellipticity, m.direction_error)
    ]


def scene_data(scene: Scene, result: AnalysisResult) -> dict:
    """What the page's 3D view animates: rest points, anchors, and per motion its normalized displacements."""
    span = float(np.ptp(scene.points, axis=0).max())
    motions = []
    for k, m in enumerate(scene.motions):
        top = float(np.abs(m.displacement).max()) or 1.0
        entry = {
            "key": m.key,
            "label": m.label,
            "info": m.info,
            "unit": top,
            "d": rounded(m.displacement / top),
            "along": rounded(m.metrics.along * SCALE),
            "hover": point_hover(scene, k),
            "scale": DEFAULT_SHOW * span / top,
            "largest_mm": top * 1e3,
        }
        if m.key.startswith("mode"):
            mode = result.modal.modes[int(m.key[4:]) - 1]
            entry["facts"] = (
                f"undamped {mode.frequency_hz:.4f} Hz, damped {mode.damped_frequency_hz:.4f} Hz, "
                f"damping ratio {mode.damping_ratio:.4f}, dominant coordinates "
                + ", ".join(SYMBOL[c] for c in mode.dominant)
            )
        else:
            g = m.metrics.as_dict()
            entry["facts"] = (
                f"along amplitude {g['along_mean'] * SCALE:.4f} mm (mean), spread {g['along_spread']:.4f}, "
                f"transverse ratio <= {g['transverse_ratio_max']:.4f}, ellipticity <= "
                f"{g['ellipticity_max']:.4f}, direction error <= "
                f"{METRICS['direction_error_max'].text(g['direction_error_max'], '.2f')}"
            )
        motions.append(entry)
    return {
        "rest": rounded(scene.points, 6),
        "anchors": rounded(scene.anchors, 6),
        "edges": BOX_EDGES,
        "box": [scene.box.start, scene.box.stop],
        "attachments": [scene.attachments.start, scene.attachments.stop],
        "sieve": [scene.sieve.start, scene.sieve.stop],
        "motions": motions,
        "span": span,
        "excitation": rounded(scene.excitation),
    }


def analysis_plots(result: AnalysisResult) -> list[dict]:
    """The page's figures in order: id, heading, a note, the figure dict."""
    plots = []
    f = result.frf.frequency_hz
    plots.append(
        {
            "id": "frf",
            "heading": "Frequency response",
            "figure": frf_figure(result),
            "note": f"{METHODS['harmonic']}, {len(f)} frequencies {f[0]:.3g}-{f[-1]:.3g} Hz. "
            "Drag to zoom, double-click to reset; hover a dashed line for its mode.",
        }
    )
    for name, title in (("free", "free vibration (paper fig. 8)"), ("forced", "forced vibration (paper fig. 10)")):
        ts = getattr(result, name)
        if ts is not None:
            plots.append(
                {
                    "id": f"{name}_time",
                    "heading": title[0].upper() + title[1:],
                    "figure": time_history(ts, title),
                    "note": f"{METHODS['simulated']}; {decimation_note(len(ts.t))}.",
                }
            )
            spec = getattr(result, f"{name}_spectrum")
            plots.append(
                {
                    "id": f"{name}_spectrum",
                    "heading": f"Spectrum of the {name} vibration",
                    "figure": spectrum_figure(spec, result, f"{name} vibration spectrum", drive=name == "forced"),
                    "note": f"{METHODS['fft']}; {spec.description()}; hover a dashed line for its mode.",
                }
            )
    if result.transient is not None:
        plots.append(
            {
                "id": "transient",
                "heading": "Transient",
                "figure": transient_figure(result),
                "note": "time simulation with the shaft angle as a state. Thick lines: the envelope, the largest "
                "|q| within one shaft period about each time (at most one period of the lowest natural frequency); "
                f"pale bands: the motion itself, {decimation_note(len(result.transient.run.t))}.",
            }
        )
    return [dict(p, figure=compact(p["figure"])) for p in plots]


def mode_rows(result: AnalysisResult) -> list[dict]:
    return [
        {
            "n": j + 1,
            "f": f"{m.frequency_hz:.4f}",
            "fd": f"{m.damped_frequency_hz:.4f}",
            "zeta": f"{m.damping_ratio:.4f}",
            "dominant": ", ".join(SYMBOL[c] for c in m.dominant),
            "shape": ", ".join(f"{SYMBOL[c]} {v:+.3f}" for c, v in zip(COORDINATES, m.shape)),
        }
        for j, m in enumerate(result.modal.modes)
    ]


def analysis_html(result: AnalysisResult, model: SeparatorModel | None = None) -> str:
    """The analysis page (str): the machine in 3D, the modes, the plots."""
    t0 = time.perf_counter()
    scene = build_scene(result, model)
    p = result.params
    g = result.steady()[1].as_dict()
    context = {
        "title": f"vsopt analysis: {result.loaded.name}",
        "plotly_js": plotly_js(),
        "facts": [
            f"model: {result.loaded.config.model.kinematics} kinematics, "
            f"{result.loaded.config.model.spring_frame} spring frame",
            f"beta = {np.degrees(p.beta):.2f} deg; drive {p.omega / (2 * np.pi):.3f} Hz, force amplitude "
            f"{p.m_d * p.e * p.omega**2:.1f} N",
            f"steady motion ({METHODS[result.steady_method]}): along amplitude {g['along_mean'] * SCALE:.4f} mm, "
            f"spread {g['along_spread']:.4f}, transverse ratio <= {g['transverse_ratio_max']:.4f}",
        ],
        "warnings": list(result.warnings),
        "scene": scene_data(scene, result),
        "anchor_note": scene.anchor_note,
        "modes": mode_rows(result),
        "plots": analysis_plots(result),
    }
    context["build_note"] = f"page data built in {time.perf_counter() - t0:.2f} s"
    return environment().get_template("analysis.html.j2").render(**context)


def write_analysis_html(result: AnalysisResult, path: Path, model: SeparatorModel | None = None) -> str:
    """Write ``report.html`` (atomically) and return its file name."""
    write_atomic(path, analysis_html(result, model).encode("utf-8"))
    return path.name
