"""Figures for a notebook (vsopt.plot_*): each returns the report's figure, drawn from the result's own arrays;
the state space of the linearized model (python-control) against the modal analysis and the harmonic solution."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import BASELINE, ROOT

import vsopt
from vsopt.errors import MissingExtraError
from vsopt.model.parameters import COORDINATES
from vsopt.report.units import DISPLAY_UNIT, SYMBOL

LABEL = {f"{SYMBOL[c]} [{DISPLAY_UNIT[c]}]": i for i, c in enumerate(COORDINATES)}


@pytest.fixture(scope="module")
def simulated():
    """The baseline with short free and forced simulations (1 s each)."""
    return vsopt.analyse(
        vsopt.load(BASELINE, overrides={"free.duration": "1 s", "forced": {"duration": "2 s", "settle": "1 s"}})
    )


@pytest.fixture(scope="module")
def harmonic_only():
    return vsopt.analyse(vsopt.load(BASELINE, overrides={"free": None, "forced": None}))


def panels(fig) -> dict[int, object]:
    """Coordinate index -> its axes in a six-panel figure (read from the axes' labels)."""
    return {LABEL[ax.get_ylabel()]: ax for ax in fig.axes}


def test_import_vsopt_and_the_plot_names_import_no_matplotlib():
    code = "import sys, vsopt; vsopt.plot_response; vsopt.plotting; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
    assert {"plot_response", "plot_modes", "plot_time", "plot_transient", "build_model"} <= set(dir(vsopt))


@pytest.mark.parametrize("which", ["forced", "free"])
def test_plot_time_draws_the_records_samples(simulated, which):
    ts = getattr(simulated, which)
    fig = vsopt.plot_time(simulated, which)
    axes = panels(fig)
    assert sorted(axes) == list(range(6))
    for i, ax in axes.items():
        (line,) = ax.get_lines()
        np.testing.assert_array_equal(line.get_xdata(), ts.t)
        np.testing.assert_array_equal(line.get_ydata(), ts.q[:, i] * 1e3)  # mm and mrad
    assert fig.axes[-1].get_xlabel() == "time [s]"


def test_plot_spectrum_draws_the_steady_spectrum(simulated):
    spec = simulated.forced_spectrum
    fig = vsopt.plot_spectrum(simulated, f_max=40.0)
    keep = spec.frequency_hz <= 40.0
    for i, ax in panels(fig).items():
        line = ax.get_lines()[0]
        np.testing.assert_array_equal(line.get_xdata(), spec.frequency_hz[keep])
        np.testing.assert_array_equal(line.get_ydata(), spec.amplitude[keep, i] * 1e3)
        marked = sorted(ln.get_xdata()[0] for ln in ax.get_lines()[1:])
        np.testing.assert_allclose(marked, simulated.modal.natural_frequencies_hz)  # one dashed line a mode
    assert spec.record in fig._suptitle.get_text()


def test_plot_response_draws_the_frequency_response(harmonic_only):
    frf = harmonic_only.frf
    fig = vsopt.plot_response(harmonic_only)
    translations, rotations = fig.axes
    drawn = {ln.get_label(): ln for ax in fig.axes for ln in ax.get_lines()}
    for c in ("y", "psi"):  # at beta = 0 the drive moves y and psi only
        i = COORDINATES.index(c)
        np.testing.assert_array_equal(drawn[SYMBOL[c]].get_xdata(), frf.frequency_hz)
        np.testing.assert_array_equal(drawn[SYMBOL[c]].get_ydata(), frf.amplitude[:, i] * 1e3)
    assert translations.get_yscale() == rotations.get_yscale() == "log"
    assert translations.get_ylabel() == "steady amplitude [mm]" and rotations.get_ylabel() == "steady amplitude [mrad]"
    fe = harmonic_only.params.omega / (2 * np.pi)
    assert drawn[f"drive {fe:.2f} Hz"].get_xdata()[0] == pytest.approx(fe, rel=1e-15)


def test_plot_modes_draws_each_modes_shape(harmonic_only):
    fig = vsopt.plot_modes(harmonic_only)
    modes = harmonic_only.modal.modes
    views, shapes = fig.axes  # small multiples: the views of every mode in one frame, the bars in the other
    labels = [t.get_text() for t in shapes.texts if t.get_gid() == "mode"]
    assert len(labels) == len(modes)
    for row, mode in enumerate(modes):
        bars = [p for p in shapes.patches if p.get_gid() == f"shape {row}"]
        heights = np.array([b.get_height() for b in bars])
        # drawn at one scale (a bar of 1 as tall in every row), the shape's largest entry +1
        np.testing.assert_allclose(heights / np.abs(heights).max(), mode.shape, rtol=0, atol=1e-12)
        assert {b.get_y() for b in bars} == {bars[0].get_y()}, "a row's bars stand on one zero line"
        assert f"mode {row + 1}: {mode.frequency_hz:.2f} Hz" in labels[row]
    drawn = [ln.get_gid() for ln in views.get_lines()]
    for gid in ("top rest", "top displaced", "front rest", "front displaced"):
        assert drawn.count(gid) == len(modes), gid


def test_plot_sieve_draws_the_first_harmonic_paths(harmonic_only):
    m = harmonic_only.sieve_harmonic
    fig = vsopt.plot_sieve(harmonic_only)
    assert "harmonic" in fig._suptitle.get_text()
    tau = np.linspace(0, 2 * np.pi, 121)
    lines = fig.axes[1].get_lines()[: len(m.points)]
    assert len(lines) == len(m.points)
    for j, line in enumerate(lines):
        d = np.outer(np.cos(tau), m.a[j]) + np.outer(np.sin(tau), m.b[j])
        np.testing.assert_allclose(line.get_xdata(), d[:, 0] * 1e3, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(line.get_ydata(), d[:, 1] * 1e3, rtol=1e-12, atol=1e-15)


def test_plot_transient_draws_the_run(tmp_path):
    case = vsopt.load(
        ROOT / "configs" / "rundown.yaml",
        overrides={"transient.duration": "1 s", "transient.profile.ramp": "1 s", "free": None, "forced": None},
    )
    r = vsopt.analyse(case)
    fig = vsopt.plot_transient(r)
    run = r.transient.run
    assert len(fig.axes) == 4
    motion = [ln for ln in fig.axes[0].get_lines() if ln.get_label() in ("x", "y", "z")]
    for i, line in enumerate(motion):
        np.testing.assert_array_equal(line.get_ydata(), run.q[:, i] * 1e3)
    np.testing.assert_array_equal(fig.axes[2].get_lines()[0].get_ydata(), r.transient.foundation_force)
    np.testing.assert_array_equal(fig.axes[3].get_lines()[0].get_ydata(), run.speed / (2 * np.pi))


def test_optimization_figures(quick_optimization):
    best = quick_optimization
    fig = vsopt.plot_frequencies(best)
    rows = [c.get_offsets() for c in fig.axes[0].collections if len(c.get_offsets()) == 6]
    np.testing.assert_array_equal(rows[0][:, 0], best.baseline.modal.natural_frequencies_hz)
    np.testing.assert_array_equal(rows[1][:, 0], best.optimized.modal.natural_frequencies_hz)
    fig = vsopt.plot_convergence(best)
    (sol,) = best.solutions.values()
    np.testing.assert_array_equal(fig.axes[0].get_lines()[0].get_ydata(), sol.best.history["obj"])
    assert "optimized" in vsopt.plot_sieve(best.optimized, "optimized")._suptitle.get_text()


def test_a_shown_figure_is_the_saved_png(harmonic_only, tmp_path):
    from vsopt.report.figures import frequency_response

    frequency_response(harmonic_only, tmp_path / "frf.png")
    assert vsopt.plot_response(harmonic_only)._repr_png_() == (tmp_path / "frf.png").read_bytes()


def test_plots_say_what_they_need(harmonic_only, quick_optimization):
    with pytest.raises(ValueError, match="baseline has no forced vibration .*no forced: section"):
        vsopt.plot_time(harmonic_only)
    with pytest.raises(ValueError, match="baseline has no free vibration"):
        vsopt.plot_spectrum(harmonic_only, "free")
    with pytest.raises(ValueError, match="unknown record 'sideways'; expected one of forced, free"):
        vsopt.plot_time(harmonic_only, "sideways")
    with pytest.raises(ValueError, match="no transient .*no transient: section"):
        vsopt.plot_transient(harmonic_only)
    with pytest.raises(TypeError, match="takes an AnalysisResult .*got str"):
        vsopt.plot_response("configs/baseline.yaml")
    with pytest.raises(TypeError, match="pass result.baseline or result.optimized"):
        vsopt.plot_response(quick_optimization)
    with pytest.raises(TypeError, match="takes an OptimizationResult"):
        vsopt.plot_frequencies(harmonic_only)


# -- the state space -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def linear(harmonic_only):
    case = harmonic_only.loaded
    return vsopt.build_model(case), case.parameters()


def modal_poles(modal) -> np.ndarray:
    """The eigenvalues the modal analysis reports, from its damped frequencies and damping ratios:
    lambda = -zeta |lambda| +- i w_d with |lambda| = w_d / sqrt(1 - zeta^2)."""
    wd = 2 * np.pi * modal.damped_frequencies_hz
    zeta = modal.damping_ratios
    mag = wd / np.sqrt(1 - zeta**2)
    return np.concatenate([-zeta * mag + 1j * wd, -zeta * mag - 1j * wd])


def test_state_space_poles_are_the_modal_analysis(harmonic_only, linear):
    model, p = linear
    sys_ = model.to_state_space(p)
    assert sys_.nstates == 12 and sys_.ninputs == 6 and sys_.noutputs == 6
    assert sys_.input_labels == [f"Q_{c}" for c in COORDINATES] and sys_.output_labels == list(COORDINATES)
    # both from eigenvalues of the same 12 x 12 matrix: they agree to its rounding
    np.testing.assert_allclose(
        np.sort_complex(sys_.poles()), np.sort_complex(modal_poles(harmonic_only.modal)), rtol=1e-9
    )


def test_state_space_response_at_the_drive_is_the_harmonic_solution(harmonic_only, linear):
    model, p = linear
    X = harmonic_only.harmonic.X  # CasADi's real 12 x 12 solve of (K - w^2 M + i w C) X = -i f
    drive = model.to_state_space(p, inputs="drive")
    assert drive.input_labels == ["drive"]
    # u = sin(w t) = Re(-i e^{i w t}) is the drive: X = -i G(i w)
    np.testing.assert_allclose(-1j * drive(1j * p.omega).ravel(), X, rtol=1e-9, atol=1e-12 * np.abs(X).max())
    forces = model.to_state_space(p)
    f = model.linearize(p)[3]
    np.testing.assert_allclose(-1j * forces(1j * p.omega) @ f, X, rtol=1e-9, atol=1e-12 * np.abs(X).max())


def test_state_space_frequency_response_is_the_frf_over_the_band(harmonic_only, linear):
    """The FRF's drive grows as w^2 (unbalance F = m_d e w^2): |G(i w) f (w / w0)^2| is its amplitude."""
    model, p = linear
    forces = model.to_state_space(p)
    f = model.linearize(p)[3]
    frf = harmonic_only.frf
    w = 2 * np.pi * frf.frequency_hz[::40]
    amp = np.array([np.abs(forces(1j * wk) @ f) * (wk / p.omega) ** 2 for wk in w])
    np.testing.assert_allclose(amp, frf.amplitude[::40], rtol=1e-8, atol=1e-12 * frf.amplitude.max())


def test_state_space_bad_input_and_missing_extra(linear, monkeypatch):
    model, p = linear
    with pytest.raises(ValueError, match="inputs must be 'forces' or 'drive', not 'torque'"):
        model.to_state_space(p, inputs="torque")
    monkeypatch.setitem(sys.modules, "control", None)  # import raises ImportError
    with pytest.raises(
        MissingExtraError,
        match=r"to_state_space\(\) \(python-control\) needs the package control, "
        r"which is not installed: install vsopt\[control\]",
    ):
        model.to_state_space(p)


def test_linearize_is_documented():
    from vsopt.model.separator import SeparatorModel

    doc = SeparatorModel.linearize.__doc__
    assert all(s in doc for s in ("Parameters\n", "Returns\n", "M, C, K", "f : numpy.ndarray"))
