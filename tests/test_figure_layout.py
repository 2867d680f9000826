"""The report figures' fixed layouts (vsopt.report.figures.fixed_layout): every label on the canvas and clear of
the other axes, for the baseline and for tick labels as wide as the layouts allow; the PNG settings draw the same
pixels as matplotlib's defaults."""

from __future__ import annotations

import dataclasses
import io
import itertools
import re

import numpy as np
import pytest
from conftest import BASELINE, OPTIMIZE, ROOT
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.text import Text
from PIL import Image

import vsopt
from vsopt.report import figures
from vsopt.report.figures import DPI, png


@pytest.fixture(scope="module")
def simulated():
    """The baseline with short free and forced simulations (1 s, 2 s)."""
    return vsopt.analyse(
        vsopt.load(BASELINE, overrides={"free.duration": "1 s", "forced": {"duration": "2 s", "settle": "1 s"}})
    )


def drawn(fig, monkeypatch):
    """``fig`` saved as the reports do (png), then drawn once more at their dpi: (renderer, the boxes of the texts
    drawn), each text as it is drawn (a tick label outside the axis' limits is not)."""
    png(fig)
    canvas = FigureCanvasAgg(fig)
    fig.set_dpi(DPI)
    renderer = canvas.get_renderer()
    texts = []
    draw = Text.draw

    def recording(self, renderer):
        draw(self, renderer)
        if self.get_visible() and self.get_text():
            texts.append((self.get_text(), self.get_window_extent(renderer)))

    with monkeypatch.context() as m:
        m.setattr(Text, "draw", recording)
        canvas.draw()
    assert canvas.get_renderer() is renderer
    return renderer, texts


def overlaps(a, b, tol: float = 0.5) -> bool:
    """Whether two display boxes share more than a sliver (``tol`` pixels) of area."""
    return min(a.x1, b.x1) - max(a.x0, b.x0) > tol and min(a.y1, b.y1) - max(a.y0, b.y0) > tol


def assert_laid_out(fig, monkeypatch) -> None:
    """Every text drawn inside the figure, and no axes' labels, ticks or titles running into another axes'."""
    assert fig.fixed_layout, "a report figure places its axes itself (no tight_layout pass)"
    renderer, texts = drawn(fig, monkeypatch)
    assert len(texts) > 10
    canvas = fig.bbox
    for s, box in texts:
        inside = box.x0 >= -0.5 and box.y0 >= -0.5 and box.x1 <= canvas.x1 + 0.5 and box.y1 <= canvas.y1 + 0.5
        assert inside, f"{s!r} at {box.bounds} runs off the {canvas.bounds} canvas"
    for a, b in itertools.combinations(fig.axes, 2):
        ta, tb = a.get_tightbbox(renderer), b.get_tightbbox(renderer)
        assert not overlaps(ta, tb), f"axes {a.get_ylabel()!r} {ta.bounds} and {b.get_ylabel()!r} {tb.bounds} overlap"


@pytest.mark.parametrize(
    "plot",
    [
        lambda r: vsopt.plot_modes(r),
        lambda r: vsopt.plot_response(r),
        lambda r: vsopt.plot_spectrum(r, "forced"),
        lambda r: vsopt.plot_spectrum(r, "free"),
        lambda r: vsopt.plot_time(r, "forced"),
        lambda r: vsopt.plot_time(r, "free"),
        lambda r: vsopt.plot_sieve(r),
    ],
    ids=["modes", "response", "forced_spectrum", "free_spectrum", "forced_time", "free_time", "sieve"],
)
def test_the_baseline_figures_fit_their_fixed_layout(simulated, plot, monkeypatch):
    assert_laid_out(plot(simulated), monkeypatch)


def test_the_transient_figure_fits_its_fixed_layout(monkeypatch):
    case = vsopt.load(
        ROOT / "configs" / "rundown.yaml",
        overrides={"transient.duration": "1 s", "transient.profile.ramp": "1 s", "free": None, "forced": None},
    )
    assert_laid_out(vsopt.plot_transient(vsopt.analyse(case)), monkeypatch)


@pytest.mark.parametrize("scale", [-1.5e-4, 8e5], ids=["-0.00015", "800000"])
def test_the_widest_tick_labels_fit_the_six_panels(simulated, scale, monkeypatch):
    """Tick labels of 7 to 8 characters (the widest matplotlib writes without a multiplier: below 1e-5 and from
    1e6 on it writes one above the axis) in every panel, against the margins of the six-panel figures."""
    ts = simulated.forced
    wide = dataclasses.replace(ts, q=np.outer(np.sin(40 * ts.t), np.full(6, scale / 1e3)))  # mm and mrad
    fig = figures.time_history_figure(wide, "wide labels")
    labels = [t.get_text() for ax in fig.axes for t in ax.get_yticklabels()]
    assert_laid_out(fig, monkeypatch)
    widest = max(len(t.get_text()) for ax in fig.axes for t in ax.get_yticklabels())
    assert widest >= 7, f"the test's premise: labels of 7 or more characters ({labels})"


def test_decade_labels_are_plain_text_powers_of_ten():
    """The frequency response's log axes are labelled 10 to a power without mathtext."""
    assert [figures.decade_label(v) for v in (1e-7, 1e-1, 1.0, 10.0, 1e3)] == ["10⁻⁷", "10⁻¹", "10⁰", "10¹", "10³"]
    assert figures.decade_label(2e-3) == "0.002" and figures.decade_label(0.0) == "0"


def test_png_compression_keeps_the_pixels():
    """zlib level 3 (PNG_COMPRESSION) writes the pixels matplotlib's default level writes."""
    fig = Figure(figsize=(4, 3))
    ax = fig.subplots()
    ax.plot(np.linspace(0, 1, 500), np.sin(np.linspace(0, 30, 500)), lw=0.7)
    ax.set_title("ψ [mrad], 10⁻³")
    ours = png(fig)
    buf = io.BytesIO()
    fig.savefig(buf, dpi=DPI, format="png")
    a, b = (np.asarray(Image.open(io.BytesIO(data))) for data in (ours, buf.getvalue()))
    assert a.shape == b.shape and np.array_equal(a, b)
    assert len(np.unique(a.reshape(-1, a.shape[-1]), axis=0)) > 10, "a drawing, not a blank"


@pytest.mark.parametrize("plot", [vsopt.plot_convergence, vsopt.plot_frequencies], ids=["convergence", "frequencies"])
def test_the_optimization_figures_fit_their_fixed_layout(quick_optimization, plot, monkeypatch):
    assert_laid_out(plot(quick_optimization), monkeypatch)


def test_close_natural_frequencies_are_labelled_apart(quick_optimization, monkeypatch):
    """Labels of neighbouring frequencies (within 4 % of the axis) alternate above and below their marker."""
    fig = vsopt.plot_frequencies(quick_optimization)
    _, texts = drawn(fig, monkeypatch)
    boxes = [box for s, box in texts if re.fullmatch(r"\d+\.\d\d", s)]  # the labels (tick labels are whole Hz)
    assert len(boxes) == 2 * len(quick_optimization.optimized.modal.modes)
    for a, b in itertools.combinations(boxes, 2):
        assert not overlaps(a, b), f"frequency labels overlap: {a.bounds} {b.bounds}"


@pytest.fixture(scope="module")
def sensitivity():
    """The amplitude problem's sensitivity study, small (64 samples, 4 Morris trajectories, 10 bootstraps)."""
    from vsopt.config import load_config
    from vsopt.config.schema import SensitivitySettings
    from vsopt.sensitivity.run import run_sensitivity

    loaded = load_config(OPTIMIZE)
    small = {"samples": 64, "morris_trajectories": 4, "bootstrap": 10}
    settings = (loaded.config.sensitivity or SensitivitySettings()).model_copy(update=small)
    return run_sensitivity(loaded, settings=settings)


@pytest.mark.parametrize("name", ["tornado", "sobol", "morris"])
def test_the_sensitivity_figures_fit_their_fixed_layout(sensitivity, name, monkeypatch):
    from vsopt.sensitivity import report

    if name == "tornado":
        figs = [report.tornado_figure(sensitivity, o) for o in report.key_outputs(sensitivity)]
    else:
        figs = [getattr(report, f"{name}_figure")(sensitivity)]
    from vsopt.report.backend import plt

    try:
        for fig in figs:
            assert_laid_out(fig, monkeypatch)
    finally:
        for fig in figs:
            plt.close(fig)  # made by pyplot: released from its registry


def test_stacked_panels_keep_the_time_grid(simulated):
    """The panels above the bottom row draw no x ticks (inner_grid) but grid lines at the bottom axis' ticks."""
    fig = vsopt.plot_time(simulated, "forced")
    png(fig)
    bottoms = [ax for ax in fig.axes if ax.get_xlabel()]
    assert len(bottoms) == 2
    lo, hi = bottoms[0].get_xlim()
    ticks = [x for x in bottoms[0].get_xticks() if lo <= x <= hi]
    assert len(ticks) >= 4 and lo <= simulated.forced.t[0] and hi >= simulated.forced.t[-1]
    for ax in fig.axes:
        if ax in bottoms:
            continue
        (grid,) = [c for c in ax.collections if c.get_gid() == "grid"]
        np.testing.assert_array_equal([seg[0][0] for seg in grid.get_segments()], ticks)
        shown = ax.xaxis.get_tick_params()
        assert not any(shown.get(k) for k in ("bottom", "top", "labelbottom", "labeltop", "gridOn")), shown
