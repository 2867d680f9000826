"""Figures of an analysis run (matplotlib); plotting only, no numerics.

Each figure is drawn by a ``*_figure`` function that returns a :class:`matplotlib.figure.Figure`
(what a notebook shows, :mod:`vsopt.plotting`) and saved by :func:`save_figure` (what the report
writers call). The figures are made without pyplot: no global figure registry to close, no backend
switched under a notebook, and the same pixels on every backend.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ..analysis.pipeline import SIGNIFICANT, AnalysisResult, Spectrum
from ..analysis.simulate import TimeSeries
from ..model.parameters import COORDINATES
from .output import write_atomic
from .plots import moving_coordinates
from .units import DISPLAY_UNIT, SCALE, SPECTRUM_F_MAX, SYMBOL

LABELS = {c: f"{SYMBOL[c]} [{DISPLAY_UNIT[c]}]" for c in COORDINATES}


def no_offsets(fig) -> None:
    """Turn off matplotlib's offset notation on every axis: a person reads each tick as a value, and an
    offset makes a constant (e.g. 3.45 % in every case of a study) look as if it varied."""
    from matplotlib.ticker import ScalarFormatter

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            formatter = axis.get_major_formatter()
            if isinstance(formatter, ScalarFormatter):
                formatter.set_useOffset(False)


#: Resolution of every saved figure (dots per inch).
DPI = 110

#: zlib level of the PNG files: 3 writes the same pixels as the default 6 in about 60 % of the encoding time
#: (measured on the seven analysis figures: 0.27 s against 0.44 s), the files about 10 % larger.
PNG_COMPRESSION = 3


def png(fig) -> bytes:
    """The figure as the reports save it: PNG at :data:`DPI`, no offset notation (:func:`no_offsets`), laid out
    by its own fixed margins (:func:`fixed_layout`) or else by ``tight_layout``."""
    no_offsets(fig)
    if not getattr(fig, "fixed_layout", False):
        fig.tight_layout()
        # tight_layout leaves a placeholder layout engine behind, for which savefig draws the whole figure once
        # more before drawing it (about 15 % of a figure's time); the positions are set, so no engine is needed
        fig.set_layout_engine(None)
    buf = io.BytesIO()
    fig.savefig(buf, dpi=DPI, format="png", pil_kwargs={"compress_level": PNG_COMPRESSION})
    return buf.getvalue()


def fixed_layout(fig, left: float, right: float, bottom: float, top: float, wspace: float = 0.0, hspace: float = 0.0):
    """Place the figure's grid of axes by margins and gaps in inches, so that :func:`png` need not measure it.

    ``tight_layout`` measures every tick label and title to find the margins (about 40 % of a figure's time,
    with the extra draw it causes); the figures of a results folder have known contents (labels of known
    length, ticks from fixed locators), so their margins are set here once. The gaps are between neighbouring
    axes (``wspace`` across, ``hspace`` down), whatever the grid's width and height ratios.
    """
    width, height = fig.get_size_inches()
    rows, cols = fig.axes[0].get_subplotspec().get_gridspec().get_geometry()
    axes_w = (width - left - right - (cols - 1) * wspace) / cols
    axes_h = (height - bottom - top - (rows - 1) * hspace) / rows
    fig.subplots_adjust(
        left=left / width,
        right=1 - right / width,
        bottom=bottom / height,
        top=1 - top / height,
        wspace=wspace / axes_w,
        hspace=hspace / axes_h,
    )
    fig.fixed_layout = True


def title_inches(text: str, fontsize: float = 12.0) -> float:
    """Inches a figure's title set by :func:`suptitle` takes from the top edge: 0.1 above it, its lines at 1.2
    spacing, 0.1 below."""
    return 0.2 + (text.count("\n") + 1) * 1.2 * fontsize / 72


def suptitle(fig, text: str, fontsize: float = 12.0) -> float:
    """Set the figure's title 0.1 inch below its top edge; returns the inches it takes (:func:`title_inches`),
    for :func:`fixed_layout`'s ``top`` (add the room of the axes' own titles)."""
    fig.suptitle(text, fontsize=fontsize, y=1 - 0.1 / fig.get_size_inches()[1], va="top")
    return title_inches(text, fontsize)


def save_figure(fig, path: Path) -> str:
    """Save as PNG (:func:`png`; written whole or not at all, for folders that are not swapped in atomically)."""
    data = png(fig)
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:  # a figure made by pyplot (the study and sensitivity writers) is released from its registry
        pyplot.close(fig)
    write_atomic(path, data)
    return path.name


class ShownFigure(Figure):
    """A figure that Jupyter shows as the PNG the reports save (:func:`png`), with or without pyplot's
    inline backend (which registers its own display of a Figure only once pyplot is imported)."""

    #: Set by :func:`fixed_layout`: the axes are placed, :func:`png` does not run ``tight_layout``.
    fixed_layout = False

    def _repr_png_(self) -> bytes:
        return png(self)


#: Most labelled ticks on an axis of the report figures: each tick is some milliseconds of matplotlib's time
#: (its lines and label made and drawn), and five values read an axis as well as nine.
TICKS = 5


class Inside(MaxNLocator):
    """MaxNLocator without the ticks it adds beyond the axis' limits (matplotlib makes a tick for each location,
    then skips those outside: the same picture, fewer ticks made)."""

    def __call__(self):
        lo, hi = sorted(self.axis.get_view_interval())
        slack = 1e-9 * (hi - lo)
        return [x for x in super().__call__() if lo - slack <= x <= hi + slack]


def few_ticks(axis, n: int = TICKS) -> None:
    """At most ``n`` ticks on ``axis`` (a matplotlib XAxis or YAxis), at round values inside its limits."""
    axis.set_major_locator(Inside(n, steps=[1, 2, 2.5, 5, 10]))


def six_panels(title: str, xlabel: str, draw, note: str = "") -> Figure:
    """One panel a coordinate (translations left, rotations right); ``draw(ax, i, c)`` fills each.

    The axes are placed by fixed margins (:func:`fixed_layout`): room for tick labels of up to 8 characters
    (e.g. -0.00025; smaller and larger values are written with a multiplier above the axis) and one line of
    ``note`` below the time or frequency axis.
    """
    fig = ShownFigure(figsize=(11, 7.5))
    axes = fig.subplots(3, 2, sharex=True)
    for i, (ax, c) in enumerate(zip(axes.T.ravel(), COORDINATES)):
        draw(ax, i, c)
        ax.set_ylabel(LABELS[c])
        few_ticks(ax.yaxis)
        ax.grid(alpha=0.3)
    few_ticks(axes[0, 0].xaxis, 6)  # shared by every panel
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    inner_grid(axes[:-1].ravel(), axes[-1, 0])
    top = suptitle(fig, title) + 0.2  # and a multiplier above an axis
    if note:
        fig.text(0.5, 0.1 / 7.5, note, ha="center", va="bottom", fontsize=9)
    fixed_layout(fig, left=1.0, right=0.2, bottom=0.6 + 0.15 * bool(note), top=top, wspace=1.1, hspace=0.3)
    return fig


def inner_grid(inner, bottom) -> None:
    """The shared x axis of panels stacked above ``bottom`` drawn as its grid lines only: their tick marks and
    (hidden) labels go, so matplotlib makes no ticks for them (some 2 ms each), and the grid is one collection
    in the place and style of matplotlib's (below the lines)."""
    from matplotlib import rcParams

    limits = bottom.get_xlim()  # the data's, shared by every panel
    locs = [x for x in bottom.xaxis.get_majorticklocs() if min(limits) <= x <= max(limits)]
    for ax in inner:
        ax.tick_params(axis="x", which="both", bottom=False, labelbottom=False)
        ax.xaxis.grid(False)
        ax.vlines(
            locs,
            0,
            1,
            transform=ax.get_xaxis_transform(),
            color=rcParams["grid.color"],
            lw=rcParams["grid.linewidth"],
            alpha=0.3,
            zorder=1.5,
            gid="grid",
        )
    bottom.set_xlim(limits)  # as it was: the grid lines are not data


def time_history_figure(ts: TimeSeries, title: str) -> Figure:
    """The six coordinates against time (translations in mm, rotations in mrad), one panel each."""
    return six_panels(title, "time [s]", lambda ax, i, c: ax.plot(ts.t, ts.q[:, i] * SCALE, lw=0.7))


def time_histories(ts: TimeSeries, title: str, path: Path) -> str:
    return save_figure(time_history_figure(ts, title), path)


def spaced(peaks, width: float) -> list:
    """The peaks to label: strongest first, none within ``width`` of a stronger labelled one (no overlapping text)."""
    kept: list = []
    for f, a in sorted(peaks, key=lambda fa: -fa[1]):
        if all(abs(f - g) >= width for g, _ in kept):
            kept.append((f, a))
    return kept


def spectra(spec: Spectrum, natural_hz, title: str, path: Path, f_max: float = SPECTRUM_F_MAX) -> str:
    return save_figure(spectrum_figure(spec, natural_hz, title, f_max), path)


def spectrum_figure(spec: Spectrum, natural_hz, title: str, f_max: float = SPECTRUM_F_MAX) -> Figure:
    """Six spectra up to ``f_max`` Hz; the title says which record, window and resolution they come from."""
    keep = spec.frequency_hz <= f_max

    def draw(ax, i, c):
        ax.plot(spec.frequency_hz[keep], spec.amplitude[keep, i] * SCALE, lw=0.8)
        for fn in natural_hz:
            ax.axvline(fn, color="0.6", ls="--", lw=0.6)
        for f, a in spaced([(f, a) for f, a in spec.peaks[c] if f <= f_max], 0.06 * f_max):
            ax.annotate(
                f"{f:.2f} Hz", (f, a * SCALE), fontsize=7, color="C3", xytext=(2, 2), textcoords="offset points"
            )

    title = title + "\n" + spec.description(sep="\n")
    note = f"dashed: the undamped natural frequencies; red: the peaks, at least {0.06 * f_max:.1f} Hz apart"
    return six_panels(title, "frequency [Hz]", draw, note)


def sieve_trajectories(r: AnalysisResult, path: Path, label: str = "sieve") -> str:
    return save_figure(sieve_figure(r, label), path)


def sieve_figure(r: AnalysisResult, label: str = "sieve") -> Figure:
    """Point trajectories over one period in the plane of the excitation, enlarged about each point.

    The reported steady state (:meth:`AnalysisResult.steady`): its first harmonics a, b per point.
    """
    m = r.steady()[1]
    beta = r.params.beta
    e = np.array([np.sin(beta), np.cos(beta), 0.0])
    tau = np.linspace(0, 2 * np.pi, 121)
    fig = ShownFigure(figsize=(11, 5))
    axes = fig.subplots(1, 2)
    span = np.ptp(m.points[:, 1:], axis=0).max() or 1.0
    amp = max(np.max(np.linalg.norm(m.a, axis=1) + np.linalg.norm(m.b, axis=1)), 1e-12)
    k = 0.08 * span / amp
    for j, pt in enumerate(m.points):
        d = np.outer(np.cos(tau), m.a[j]) + np.outer(np.sin(tau), m.b[j])
        axes[0].plot((pt[1] + k * d[:, 1]) * SCALE, (pt[2] + k * d[:, 2]) * SCALE, lw=1)
        axes[1].plot(d[:, 0] * SCALE, d[:, 1] * SCALE, lw=0.8)
    axes[0].set(
        xlabel="y on the frame [mm]",
        ylabel="z on the frame [mm]",
        title=f"paths about each point in the y-z plane (displacements x{k:.0f})",
    )
    axes[0].set_aspect("equal")
    lim = 1.2 * amp * SCALE
    axes[1].plot([-lim * e[0], lim * e[0]], [-lim * e[1], lim * e[1]], "k--", lw=0.8, label="excitation direction")
    axes[1].set(
        xlabel="displacement along x [mm]",
        ylabel="displacement along y [mm]",
        title="displacement in the x-y plane, all points",
    )
    axes[1].set_xlim(-lim, lim)
    axes[1].set_ylim(-lim, lim)
    axes[1].set_aspect("equal")
    axes[1].legend(fontsize=8)
    for ax in axes:
        few_ticks(ax.xaxis)
        few_ticks(ax.yaxis)
    g = m.as_dict()
    title = (
        f"{label}: along {g['along_mean'] * 1e3:.3f} mm, spread {g['along_spread']:.3f}, "
        f"transverse ratio <= {g['transverse_ratio_max']:.3f}, ellipticity <= {g['ellipticity_max']:.3f}"
    )
    fixed_layout(fig, left=0.85, right=0.2, bottom=0.6, top=suptitle(fig, title) + 0.35, wspace=1.1)
    return fig


#: Corners of the box faces drawn by the mode-shape figure, in outline order (corner i has bits x, y, z):
#: the top face z = +z1 seen from above (y across, x up) and the front face x = +depth (y across, z up).
TOP_FACE = (1, 3, 7, 5, 1)
FRONT_FACE = (4, 6, 7, 5, 4)

#: The two views of a mode, side by side in one frame: name, face, (across, up) coordinate indices.
MODE_VIEWS = (("top", TOP_FACE, (1, 0)), ("front", FRONT_FACE, (1, 2)))


def mode_shape_figure(r: AnalysisResult, model=None) -> Figure:
    """The displaced frame of every mode (top and front views) beside its signed modal coordinates.

    Small multiples in two axes with a shared frame, a row a mode: left, the two views side by side at one
    scale (equal aspect, no ticks: the displacements are enlarged, so positions in mm would measure nothing;
    the frame's size is in the title); right, the shape as bars about the row's zero line, dotted at +1 and -1.
    Two axes draw in a fraction of the time of a grid of 18 (each axes and its ticks cost matplotlib some
    20 ms). The shapes are the scene's (:func:`vsopt.report.scene.build_scene`): the model's displacement
    Function at q = amplitude x shape, so in-phase and anti-phase modes (x = y vs x = -y) move the frame in
    different directions here.
    """
    from .scene import build_scene

    scene = build_scene(r, model, frames=4)
    modes = [m for m in scene.motions if m.key.startswith("mode")]
    box = scene.points[scene.box]
    size = np.ptp(box, axis=0)
    span = float(size.max())
    lim = 0.65 * span * SCALE  # half the side of each view's square, mm
    pitch = 2.5 * lim  # rows apart: a view's square and room for the row's label
    bar = 0.75 * lim  # a bar of height 1
    title = (
        "mode shapes: the frame displaced by each undamped mode, seen from the top (y across, x up) and the front "
        f"(y across, z up);\nthe frame {size[1] * SCALE:.0f} mm (y) by {size[2] * SCALE:.0f} mm (z), "
        f"{size[0] * SCALE:.0f} mm deep (x), dashed at rest, the displacements enlarged as marked; right: the "
        "signed modal coordinates\n(translations in m, rotations in rad, scaled to a largest entry of +1; "
        "dotted: +1 and -1)"
    )
    row_in = 2.0  # inches a row
    scale = row_in / pitch  # inches a mm
    left, right, gap, bottom = 0.15, 0.15, 0.35, 0.4
    top = title_inches(title, 10) + 0.3  # and the tick labels above the axes
    views_w = 4 * lim * scale
    fig = ShownFigure(figsize=(11, len(modes) * row_in + top + bottom))
    views, bars = fig.subplots(
        1, 2, sharey=True, gridspec_kw={"width_ratios": (views_w, 11 - left - right - gap - views_w)}
    )
    for j, (motion, mode) in enumerate(zip(modes, r.modal.modes)):
        yc = -j * pitch  # the row's centre
        d = motion.displacement[0][scene.box]  # phase 0: the shape at its largest
        k = 0.12 * span / max(float(np.abs(d).max()), 1e-300)
        moved = box + k * d
        for n, (view, face, (a, b)) in enumerate(MODE_VIEWS):
            f, shift = list(face), 2 * n * lim  # the front view right of the top view
            xy = (box[f, a] * SCALE + shift, box[f, b] * SCALE + yc)
            views.plot(*xy, color="0.6", ls="--", lw=0.8, gid=f"{view} rest")
            xy = (moved[f, a] * SCALE + shift, moved[f, b] * SCALE + yc)
            views.plot(*xy, color="C0", lw=1.8, gid=f"{view} displaced")
        shape = np.array(mode.shape)
        bars.bar(range(6), shape * bar, bottom=yc, color=["C0" if v >= 0 else "C3" for v in shape], gid=f"shape {j}")
        bars.text(
            -0.45,
            yc + 1.0 * lim,
            f"mode {motion.key[4:]}: {mode.frequency_hz:.2f} Hz, damping ratio {mode.damping_ratio:.3f}, "
            f"displacements x{k:.0f}; dominant: " + ", ".join(SYMBOL[c] for c in mode.dominant),
            fontsize=9,
            va="bottom",
            gid="mode",
        )
    rows = -np.arange(len(modes)) * pitch
    bars.hlines(rows, -0.5, 5.5, color="k", lw=0.6)
    bars.hlines(np.concatenate([rows + bar, rows - bar]), -0.5, 5.5, color="0.6", ls=":", lw=0.8)
    separators = rows[:-1] - pitch / 2
    for ax in (views, bars):
        ax.hlines(separators, *ax.get_xlim(), color="0.85", lw=0.8)
    views.vlines(np.full(len(rows), lim), rows - lim, rows + lim, color="0.85", lw=0.8)
    views.set_xlim(-lim, 3 * lim)
    bars.set_xlim(-0.5, 5.5)
    views.set_ylim(rows[-1] - pitch / 2, pitch / 2)
    views.set_xticks([0, 2 * lim], ["top view", "front view"])
    views.set_yticks([])
    views.tick_params(labeltop=True, top=True)
    bars.set_xticks(range(6), [SYMBOL[c] for c in COORDINATES])
    bars.tick_params(labeltop=True, top=True, left=False)
    suptitle(fig, title, 10)
    fixed_layout(fig, left=left, right=right, bottom=bottom, top=top, wspace=gap)
    return fig


def mode_shapes(r: AnalysisResult, path: Path, model=None) -> str:
    return save_figure(mode_shape_figure(r, model), path)


def frequency_response(r: AnalysisResult, path: Path) -> str:
    return save_figure(frequency_response_figure(r), path)


#: Unicode superscripts of the exponent digits and sign (a decade's label without mathtext).
SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


def decade_label(value: float, _pos=None) -> str:
    """A log axis' tick label as 10 to a superscript power, in plain text: matplotlib writes these with mathtext,
    whose parser is built in each drawing process (some 0.2 s) and whose labels take some times longer to draw."""
    exponent = np.log10(value) if value > 0 else np.nan
    if np.isfinite(exponent) and abs(exponent - round(exponent)) < 1e-9:
        return "10" + str(int(round(exponent))).translate(SUPERSCRIPT)
    return f"{value:g}"


def decades(axis) -> None:
    """A log ``axis`` ticked and labelled at whole decades only (:func:`decade_label`): no minor ticks, whose
    eight a decade over eight decades cost more than the rest of the figure."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullLocator

    axis.set_major_locator(LogLocator(base=10, subs=(1.0,), numticks=12))
    axis.set_major_formatter(FuncFormatter(decade_label))
    axis.set_minor_locator(NullLocator())


def frequency_response_figure(r: AnalysisResult) -> Figure:
    """Steady amplitude against the excitation frequency (harmonic solution), translations and rotations apart;
    coordinates that do not respond are named in the title, not drawn."""
    fig = ShownFigure(figsize=(11, 4.5))
    axes = fig.subplots(1, 2, sharex=True)
    f, A = r.frf.frequency_hz, r.frf.amplitude
    moving = moving_coordinates(A, max(r.params.y1, r.params.z1))
    for i in moving:  # a coordinate that does not respond is named in the title, not listed in a legend
        ax = axes[0] if i < 3 else axes[1]
        ax.semilogy(f, np.maximum(A[:, i] * SCALE, 1e-300), label=SYMBOL[COORDINATES[i]])
    still = [SYMBOL[c] for i, c in enumerate(COORDINATES) if i not in moving]
    fe = r.params.omega / (2 * np.pi)
    for ax, unit in zip(axes, ("mm", "mrad")):
        for fn in r.modal.natural_frequencies_hz:
            ax.axvline(fn, color="0.6", ls="--", lw=0.6)
        ax.axvline(fe, color="C3", lw=1.0, label=f"drive {fe:.2f} Hz")
        ax.set(xlabel="excitation frequency [Hz]", ylabel=f"steady amplitude [{unit}]")
        ax.set_yscale("log")
        decades(ax.yaxis)
        ax.set_ylim(bottom=max(ax.get_ylim()[1] * 1e-8, 1e-9))
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    few_ticks(axes[0].xaxis, 6)
    title = "frequency response (harmonic solution), unbalance drive F = m_d e ω² (dashed: natural frequencies)" + (
        f"\nno response in {', '.join(still)} (below {SIGNIFICANT:g} of the largest): not drawn" if still else ""
    )
    fixed_layout(fig, left=0.85, right=0.2, bottom=0.6, top=suptitle(fig, title) + 0.1, wspace=1.0)
    return fig


def analysis_figure_jobs(r: AnalysisResult, folder: Path, model=None) -> dict:
    """The drawings of an analysis run as jobs for :func:`vsopt.report.parallel.render` (slowest first)."""
    fn = r.modal.natural_frequencies_hz
    jobs = {
        "mode_shapes": lambda: mode_shapes(r, folder / "mode_shapes.png", model),
        "frequency_response": lambda: frequency_response(r, folder / "frequency_response.png"),
    }
    if r.free is not None:
        jobs["free_spectrum"] = lambda: spectra(
            r.free_spectrum, fn, "free vibration spectrum (paper fig. 9)", folder / "free_spectrum.png"
        )
    if r.forced is not None:
        jobs["forced_spectrum"] = lambda: spectra(
            r.forced_spectrum,
            fn,
            "forced vibration spectrum of the steady motion (paper fig. 11)",
            folder / "forced_spectrum.png",
        )
    if r.transient is not None:
        jobs["transient"] = lambda: transient_history(r, folder / "transient.png")
    if r.free is not None:
        jobs["free_time"] = lambda: time_histories(r.free, "free vibration (paper fig. 8)", folder / "free_time.png")
    if r.forced is not None:
        jobs["forced_time"] = lambda: time_histories(
            r.forced, "forced vibration (paper fig. 10)", folder / "forced_time.png"
        )
    jobs["sieve_trajectories"] = lambda: sieve_trajectories(
        r, folder / "sieve_trajectories.png", f"sieve ({r.steady_method})"
    )
    return jobs


#: The order of an analysis run's figures in report.md.
FIGURE_ORDER = (
    "mode_shapes",
    "frequency_response",
    "sieve_trajectories",
    "free_time",
    "free_spectrum",
    "forced_time",
    "forced_spectrum",
    "transient",
)


def transient_history(r: AnalysisResult, path: Path) -> str:
    return save_figure(transient_figure(r), path)


def transient_figure(r: AnalysisResult) -> Figure:
    """Coordinates, foundation force and shaft speed over a transient, the natural frequencies marked."""
    tr = r.transient
    run = tr.run
    fig = ShownFigure(figsize=(11, 10))
    axes = fig.subplots(4, 1, sharex=True)
    for i in range(3):
        axes[0].plot(run.t, run.q[:, i] * SCALE, lw=0.5, label=SYMBOL[COORDINATES[i]])
    for i in range(3, 6):
        axes[1].plot(run.t, run.q[:, i] * SCALE, lw=0.5, label=SYMBOL[COORDINATES[i]])
    axes[2].plot(run.t, tr.foundation_force, lw=0.5, color="C3")
    axes[2].axhline(tr.steady_foundation_force, color="k", ls=":", lw=0.8, label="steady at the drive speed")
    f = run.speed / (2 * np.pi)
    axes[3].plot(run.t, f, color="k", lw=1.0)
    for fn in r.modal.natural_frequencies_hz:
        if fn <= 1.1 * max(f.max(), 1e-9):
            axes[3].axhline(fn, color="0.6", ls="--", lw=0.6)
            for k in np.nonzero(np.diff(np.sign(f - fn)) != 0)[0]:
                for ax in axes[:3]:
                    ax.axvline(run.t[k], color="0.6", ls="--", lw=0.6)
    axes[0].set_ylabel("translation [mm]")
    axes[1].set_ylabel("rotation [mrad]")
    axes[2].set_ylabel("|force on foundation| [N]")
    axes[3].set_ylabel("shaft speed [Hz]")
    axes[3].set_xlabel("t [s]  (dashed: natural frequencies and the times the speed crosses them)")
    for ax in axes:
        few_ticks(ax.yaxis)
        ax.grid(alpha=0.3)
    few_ticks(axes[0].xaxis, 8)  # shared by the four
    inner_grid(axes[:3], axes[3])
    for ax in axes[:3]:
        ax.legend(fontsize=8, loc="upper right")
    title = f"transient: {run.profile}; peak force on the foundation {tr.peak_foundation_force:.1f} N"
    fixed_layout(fig, left=1.0, right=0.2, bottom=0.6, top=suptitle(fig, title) + 0.2, hspace=0.3)
    return fig
