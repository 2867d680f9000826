"""Interactive (plotly.js) figures of an analysis run, as plain JSON-able dicts; plotting only, no numerics.

The figures are written as plotly's figure schema ({"data": [...], "layout": {...}}) without
the plotly Python package, so that building them costs no validation time; the page
embeds plotly.js and draws them.
"""

from __future__ import annotations

import numpy as np

from ..analysis.pipeline import SIGNIFICANT, AnalysisResult, Spectrum
from ..analysis.simulate import TimeSeries
from ..model.parameters import COORDINATES
from .units import DISPLAY_UNIT, SCALE, SPECTRUM_F_MAX, SYMBOL

#: Samples kept per curve of a time history on the page (the files keep every sample).
PAGE_SAMPLES = 2000

COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
NATURAL = {"color": "#888", "dash": "dash", "width": 1}
DRIVE = {"color": "black", "width": 1.5}


def decimate(t: np.ndarray, y: np.ndarray, samples: int = PAGE_SAMPLES) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each bucket's minimum and maximum (``samples // 2`` buckets): (t, lower, upper) per bucket.

    Keeps every peak and the envelope of an oscillation far faster than the buckets;
    records that fit are returned whole (lower = upper = y).
    """
    n = len(t)
    if n <= samples:
        return t, y, y
    k = samples // 2
    edges = np.linspace(0, n, k + 1).astype(int)
    lo = np.minimum.reduceat(y, edges[:-1], axis=0)
    hi = np.maximum.reduceat(y, edges[:-1], axis=0)
    return t[edges[:-1]], lo, hi


def min_max_line(t: np.ndarray, y: np.ndarray, samples: int = PAGE_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """A line through each bucket's minimum and maximum in time order (one curve, ``samples`` points)."""
    n = len(t)
    if n <= samples:
        return t, y
    edges = np.linspace(0, n, samples // 2 + 1).astype(int)
    y = np.asarray(y)
    starts = edges[:-1]
    bucket = np.repeat(np.arange(starts.size), np.diff(edges))
    lo, hi = np.minimum.reduceat(y, starts), np.maximum.reduceat(y, starts)
    # the first sample of each bucket at its minimum (maximum), as argmin (argmax) takes it; NaN first, as they do
    i = _first_in_bucket((y == lo[bucket]) | np.isnan(y), bucket, starts)
    j = _first_in_bucket((y == hi[bucket]) | np.isnan(y), bucket, starts)
    first, second = np.minimum(i, j), np.maximum(i, j)
    idx = np.column_stack([first, second]).ravel()
    return np.asarray(t)[idx], y[idx]


def _first_in_bucket(hit: np.ndarray, bucket: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Index of the first True of ``hit`` in each bucket (every bucket has one)."""
    where = np.flatnonzero(hit)
    return where[np.searchsorted(bucket[where], np.arange(starts.size))]


def decimation_note(n: int, samples: int = PAGE_SAMPLES) -> str:
    if n <= samples:
        return f"all {n} samples drawn"
    return (
        f"decimated for the page: {samples} of {n} samples a curve (each of {samples // 2} buckets' minimum and "
        "maximum, so peaks and envelopes are kept); every sample is in timeseries.npz"
    )


def grid(rows: int, cols: int, gap: float = 0.08, titles=None, x_title: str = "", height: int = 650) -> dict:
    """A layout with rows x cols axes (row-major names xaxis, xaxis2, ...), x shared down each column."""
    layout = {
        "height": height,
        "margin": {"l": 70, "r": 20, "t": 60, "b": 50},
        "hovermode": "closest",
        "legend": {"orientation": "h", "y": -0.12},
        "annotations": [],
    }
    w = (1 - gap * (cols - 1)) / cols
    h = (1 - gap * (rows - 1)) / rows
    for r in range(rows):
        for c in range(cols):
            k = r * cols + c + 1
            sx = "" if k == 1 else str(k)
            bottom = cols * (rows - 1) + c + 1
            x = [c * (w + gap), c * (w + gap) + w]
            y = [1 - r * (h + gap) - h, 1 - r * (h + gap)]
            xa = {"domain": x, "anchor": f"y{sx}", "showgrid": True, "exponentformat": "e"}
            if k != bottom:
                xa.update(matches=f"x{'' if bottom == 1 else bottom}", showticklabels=False)
            elif x_title:
                xa["title"] = {"text": x_title}
            layout[f"xaxis{sx}"] = xa
            # "e" not SI prefixes: "200n" on an axis in mm would read as nanometres of millimetres
            layout[f"yaxis{sx}"] = {"domain": y, "anchor": f"x{sx}", "showgrid": True, "exponentformat": "e"}
            if titles is not None:
                layout["annotations"].append(
                    {
                        "text": titles[k - 1],
                        "x": sum(x) / 2,
                        "y": y[1],
                        "xref": "paper",
                        "yref": "paper",
                        "showarrow": False,
                        "yanchor": "bottom",
                    }
                )
    return layout


def axis_ref(k: int) -> tuple[str, str]:
    s = "" if k == 1 else str(k)
    return f"x{s}", f"y{s}"


def markers(freqs, names, y_lo: float, y_hi: float, k: int, style: dict, group: str, show: bool) -> dict:
    """Vertical lines at ``freqs`` as one trace (hover names each), spanning [y_lo, y_hi] of axes k."""
    xs, ys, text = [], [], []
    for f, name in zip(freqs, names):
        xs += [f, f, None]
        ys += [y_lo, y_hi, None]
        text += [name, name, None]
    xa, ya = axis_ref(k)
    return {
        "type": "scatter",
        "mode": "lines",
        "x": xs,
        "y": ys,
        "xaxis": xa,
        "yaxis": ya,
        "line": style,
        "name": group,
        "legendgroup": group,
        "showlegend": show,
        "hovertext": text,
        "hoverinfo": "text",
    }


def mode_names(r: AnalysisResult) -> list[str]:
    return [f"mode {j + 1}: {m.frequency_hz:.3f} Hz ({', '.join(m.dominant)})" for j, m in enumerate(r.modal.modes)]


def six_panel_layout(title: str, x_title: str) -> dict:
    titles = [f"{SYMBOL[c]} [{DISPLAY_UNIT[c]}]" for c in COORDINATES]
    # translations left, rotations right: panel order row-major is x, psi, y, theta, z, phi
    order = [titles[i] for i in (0, 3, 1, 4, 2, 5)]
    lay = grid(3, 2, titles=order, x_title=x_title)
    lay["title"] = {"text": title, "x": 0.02}
    lay["showlegend"] = False
    return lay


PANEL = {c: k for k, c in zip((1, 3, 5, 2, 4, 6), COORDINATES)}  # coordinate -> axes number in six_panel_layout


def time_history(ts: TimeSeries, title: str) -> dict:
    data = []
    for i, c in enumerate(COORDINATES):
        t, y = min_max_line(ts.t, ts.q[:, i] * SCALE)
        xa, ya = axis_ref(PANEL[c])
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "x": t,
                "y": y,
                "xaxis": xa,
                "yaxis": ya,
                "name": SYMBOL[c],
                "line": {"width": 1, "color": COLORS[i]},
                "hovertemplate": f"t %{{x:.4f}} s<br>{SYMBOL[c]} %{{y:.4g}} {DISPLAY_UNIT[c]}<extra></extra>",
            }
        )
    return {"data": data, "layout": six_panel_layout(title, "time [s]")}


def spectrum_figure(
    spec: Spectrum, r: AnalysisResult, title: str, f_max: float = SPECTRUM_F_MAX, drive: bool = True
) -> dict:
    """Six amplitude spectra, the natural frequencies (dashed) and, where it acts, the drive marked (hover names)."""
    keep = spec.frequency_hz <= f_max
    f = spec.frequency_hz[keep]
    fe = r.params.omega / (2 * np.pi)
    data = []
    for i, c in enumerate(COORDINATES):
        y = spec.amplitude[keep, i] * SCALE
        xa, ya = axis_ref(PANEL[c])
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "x": f,
                "y": y,
                "xaxis": xa,
                "yaxis": ya,
                "name": SYMBOL[c],
                "line": {"width": 1, "color": COLORS[i]},
                "hovertemplate": f"%{{x:.3f}} Hz<br>%{{y:.4g}} {DISPLAY_UNIT[c]}<extra></extra>",
            }
        )
        top = float(np.max(y)) if len(y) else 1.0
        data.append(
            markers(
                r.modal.natural_frequencies_hz,
                mode_names(r),
                0,
                top,
                PANEL[c],
                NATURAL,
                "natural frequencies (undamped)",
                i == 0,
            )
        )
        if drive:
            data.append(markers([fe], [f"drive {fe:.3f} Hz"], 0, top, PANEL[c], DRIVE, "drive", i == 0))
    lay = six_panel_layout(title, "frequency [Hz]")
    lay["showlegend"] = True
    return {"data": data, "layout": lay}


def moving_coordinates(amplitude: np.ndarray, length: float) -> list[int]:
    """Coordinates whose response reaches :data:`SIGNIFICANT` of the largest (rotations times ``length``)."""
    size = np.max(amplitude, axis=0) * np.array([1, 1, 1, length, length, length])
    top = size.max()
    return [i for i in range(len(COORDINATES)) if top > 0 and size[i] >= SIGNIFICANT * top]


def frf_figure(r: AnalysisResult) -> dict:
    """Magnitude and phase lag of the harmonic solution; coordinates that do not move are named, not drawn."""
    fr = r.frf
    f = fr.frequency_hz
    moving = moving_coordinates(fr.amplitude, max(r.params.y1, r.params.z1))
    still = [SYMBOL[COORDINATES[i]] for i in range(6) if i not in moving]
    lay = grid(
        2,
        2,
        titles=[
            "translations: amplitude [mm]",
            "rotations: amplitude [mrad]",
            "translations: phase lag behind the force [deg]",
            "rotations: phase lag behind the force [deg]",
        ],
        x_title="excitation frequency [Hz]",
        height=700,
    )
    lay["yaxis"]["type"] = lay["yaxis2"]["type"] = "log"
    data = []
    fe = r.params.omega / (2 * np.pi)
    shown = False  # the marker legend entries, once
    for panel in (0, 1):
        cols = [i for i in moving if (i >= 3) == bool(panel)]
        if not cols:
            continue
        amp = fr.amplitude[:, cols] * SCALE
        lo, hi = float(np.min(amp[amp > 0])) if np.any(amp > 0) else 1e-9, float(np.max(amp))
        for i in cols:
            c = COORDINATES[i]
            xa, ya = axis_ref(panel + 1)
            data.append(
                {
                    "type": "scatter",
                    "mode": "lines",
                    "x": f,
                    "y": fr.amplitude[:, i] * SCALE,
                    "xaxis": xa,
                    "yaxis": ya,
                    "name": SYMBOL[c],
                    "legendgroup": c,
                    "line": {"color": COLORS[i], "width": 1.2},
                    "hovertemplate": f"%{{x:.3f}} Hz<br>{SYMBOL[c]} %{{y:.4g}} {DISPLAY_UNIT[c]}<extra></extra>",
                }
            )
            if fr.phase_lag_deg is not None:
                xa, ya = axis_ref(panel + 3)
                data.append(
                    {
                        "type": "scatter",
                        "mode": "lines",
                        "x": f,
                        "y": fr.phase_lag_deg[:, i],
                        "xaxis": xa,
                        "yaxis": ya,
                        "name": SYMBOL[c],
                        "legendgroup": c,
                        "showlegend": False,
                        "line": {"color": COLORS[i], "width": 1.2},
                        "hovertemplate": f"%{{x:.3f}} Hz<br>{SYMBOL[c]} lags %{{y:.1f}} deg<extra></extra>",
                    }
                )
        data.append(
            markers(
                r.modal.natural_frequencies_hz,
                mode_names(r),
                lo,
                hi,
                panel + 1,
                NATURAL,
                "natural frequencies (undamped)",
                not shown,
            )
        )
        data.append(markers([fe], [f"drive {fe:.3f} Hz"], lo, hi, panel + 1, DRIVE, "drive", not shown))
        shown = True
        if fr.phase_lag_deg is not None:
            ph = fr.phase_lag_deg[:, cols]
            data.append(
                markers(
                    r.modal.natural_frequencies_hz,
                    mode_names(r),
                    float(ph.min()),
                    float(ph.max()),
                    panel + 3,
                    NATURAL,
                    "natural frequencies (undamped)",
                    False,
                )
            )
            data.append(
                markers(
                    [fe], [f"drive {fe:.3f} Hz"], float(ph.min()), float(ph.max()), panel + 3, DRIVE, "drive", False
                )
            )
    note = (
        f"<br><sub>no response in {', '.join(still)} (below {SIGNIFICANT:g} of the largest): not drawn</sub>"
        if still
        else ""
    )
    lay["title"] = {"text": f"frequency response, unbalance drive F = m<sub>d</sub> e ω²{note}", "x": 0.02}
    return {"data": data, "layout": lay}


def running_envelope(t: np.ndarray, y: np.ndarray, window: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Largest |y| within ``window[k]`` (s) centred on each time ``at[k]`` (y may have several columns)."""
    lo = np.searchsorted(t, at - window / 2)
    hi = np.maximum(np.searchsorted(t, at + window / 2, side="right"), lo + 1)
    return np.array([np.abs(y[a:b]).max(axis=0) for a, b in zip(lo, hi)])


def transient_figure(r: AnalysisResult) -> dict:
    """The transient's motion (each bucket's min-max band) and its envelope, the foundation force, the shaft speed.

    The envelope is the largest |q| within one shaft period about each time, at most one period of the
    lowest natural frequency (where the shaft has slowed beyond it, the frame rings at its own modes).
    """
    tr = r.transient
    run = tr.run
    lay = grid(
        4,
        1,
        gap=0.05,
        titles=["translations [mm]", "rotations [mrad]", "force on the foundation [N]", "shaft speed [Hz]"],
        x_title="time [s]",
        height=900,
    )
    data = []
    at = decimate(run.t, run.t)[0]
    speed = np.interp(at, run.t, np.abs(run.speed))
    longest = 1.0 / max(float(np.min(r.modal.natural_frequencies_hz)), 1e-9)
    window = np.minimum(2 * np.pi / np.maximum(speed, 1e-12), longest)
    env = running_envelope(run.t, run.q * SCALE, window, at)
    for i, c in enumerate(COORDINATES):
        t, lo, hi = decimate(run.t, run.q[:, i] * SCALE)
        xa, ya = axis_ref(1 if i < 3 else 2)
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "x": at,
                "y": env[:, i],
                "xaxis": xa,
                "yaxis": ya,
                "name": f"{SYMBOL[c]} envelope",
                "line": {"color": COLORS[i], "width": 2},
                "hovertemplate": f"t %{{x:.3f}} s<br>|{SYMBOL[c]}| up to %{{y:.4g}} {DISPLAY_UNIT[c]}<extra></extra>",
            }
        )
        band = {
            "x": np.concatenate([t, t[::-1]]),
            "y": np.concatenate([hi, lo[::-1]]),
            "xaxis": xa,
            "yaxis": ya,
            "type": "scatter",
            "mode": "lines",
            "fill": "toself",
            "name": f"{SYMBOL[c]} (motion)",
            "line": {"color": COLORS[i], "width": 0.6},
            "hoverinfo": "skip",
            "opacity": 0.35,
        }
        data.append(band)
    t, lo, hi = decimate(run.t, tr.foundation_force)
    data.append(
        {
            "type": "scatter",
            "mode": "lines",
            "x": at,
            "y": running_envelope(run.t, tr.foundation_force, window, at),
            "xaxis": "x3",
            "yaxis": "y3",
            "name": "force on the foundation, envelope",
            "line": {"color": "#d62728", "width": 2},
            "hovertemplate": "t %{x:.3f} s<br>up to %{y:.1f} N<extra></extra>",
        }
    )
    data.append(
        {
            "type": "scatter",
            "mode": "lines",
            "x": t,
            "y": hi,
            "xaxis": "x3",
            "yaxis": "y3",
            "name": "|force on the foundation| (each bucket's largest)",
            "line": {"color": "#d62728", "width": 0.6},
            "opacity": 0.35,
            "hovertemplate": "t %{x:.3f} s<br>%{y:.1f} N<extra></extra>",
        }
    )
    data.append(
        {
            "type": "scatter",
            "mode": "lines",
            "x": [run.t[0], run.t[-1]],
            "y": [tr.steady_foundation_force] * 2,
            "xaxis": "x3",
            "yaxis": "y3",
            "name": "steady force at the drive speed",
            "line": {"color": "black", "dash": "dot", "width": 1},
        }
    )
    t, lo, hi = decimate(run.t, run.speed / (2 * np.pi))
    data.append(
        {
            "type": "scatter",
            "mode": "lines",
            "x": t,
            "y": hi,
            "xaxis": "x4",
            "yaxis": "y4",
            "name": "shaft speed",
            "line": {"color": "black", "width": 1},
            "hovertemplate": "t %{x:.3f} s<br>%{y:.3f} Hz<extra></extra>",
        }
    )
    top = float(np.max(run.speed)) / (2 * np.pi)
    fn = [f for f in r.modal.natural_frequencies_hz if f <= 1.1 * top]
    names = [n for f, n in zip(r.modal.natural_frequencies_hz, mode_names(r)) if f <= 1.1 * top]
    xs, ys, text = [], [], []
    for f, n in zip(fn, names):
        xs += [run.t[0], run.t[-1], None]
        ys += [f, f, None]
        text += [n, n, None]
    data.append(
        {
            "type": "scatter",
            "mode": "lines",
            "x": xs,
            "y": ys,
            "xaxis": "x4",
            "yaxis": "y4",
            "name": "natural frequencies (undamped)",
            "line": NATURAL,
            "hovertext": text,
            "hoverinfo": "text",
        }
    )
    lay["title"] = {
        "text": f"transient: {run.profile}; peak force on the foundation {tr.peak_foundation_force:.1f} N",
        "x": 0.02,
    }

    return {"data": data, "layout": lay}
