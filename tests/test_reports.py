"""What the reports show is what was computed (issue 9, part 3).

Closed forms for the spectral tools (a sinusoid's line on whole periods, the flat-top
window's ripple, quintic Hermite interpolation, the matrix pencil on known damped
sinusoids), cross-checks on the baseline (drive line vs steady amplitude, matrix pencil
vs modal damped frequencies), and the reports of machines that are not the paper's.
"""

import json

import numpy as np
import pytest
import scipy.interpolate
from conftest import BASELINE

from vsopt.analysis.pipeline import run_analysis, steady_spectrum
from vsopt.analysis.simulate import TimeSeries
from vsopt.analysis.spectrum import FLAT_TOP_RIPPLE, amplitude_spectrum, find_peaks, hermite_resample, matrix_pencil
from vsopt.cli import main
from vsopt.config import load_config
from vsopt.reference import PAPER_DRIVE, PAPER_MACHINE, machine_values, reference_applies
from vsopt.report.markdown import analysis_report
from vsopt.report.summary import analysis_summary
from vsopt.report.writing import to_jsonable

# -- closed forms ------------------------------------------------------------------


def _periodic(t, omega, amps=(1.3e-3, 2e-5, 3e-6), dc=4e-6):
    """A steady signal: DC and three harmonics, with its exact first and second derivatives."""
    q = np.full_like(t, dc)
    dq = np.zeros_like(t)
    ddq = np.zeros_like(t)
    for h, a in enumerate(amps, start=1):
        w = h * omega
        ph = 0.3 * h
        q += a * np.sin(w * t + ph)
        dq += a * w * np.cos(w * t + ph)
        ddq -= a * w**2 * np.sin(w * t + ph)
    return q, dq, ddq


def _series(t, omega):
    q, dq, ddq = _periodic(t, omega)
    stack = lambda x: np.column_stack([x] + [np.zeros_like(t)] * 5)
    return TimeSeries(t, stack(q), stack(dq), stack(ddq))


@pytest.mark.parametrize("omega", [104.72, 2 * np.pi * 50 / 3, 77.7], ids=["baseline-drive", "whole-samples", "other"])
def test_steady_spectrum_reads_the_drive_line_to_1e6(omega):
    """On whole periods the drive sits on a bin: its line is the first harmonic's amplitude (1e-6).

    The plain spectrum of the same 4 s window (66.67 periods at the baseline drive) scallops.
    """
    t = np.linspace(6.0, 10.0, 4001)
    ts = _series(t, omega)
    spec = steady_spectrum(ts, omega, 0.29)
    assert spec.window == "rectangular" and "whole drive periods" in spec.record
    line = spec.line_at(omega / (2 * np.pi))["x"]
    assert abs(line / 1.3e-3 - 1) < 1e-6, f"drive line {line:.9e} vs 1.3e-3"
    f, P = amplitude_spectrum(t, ts.q[:, 0])
    plain = P[int(round(omega / (2 * np.pi) / (f[1] - f[0])))]
    if omega == 104.72:
        assert abs(plain / 1.3e-3 - 1) > 0.05, "the plain spectrum of 66.67 periods should scallop"


def test_whole_samples_per_period_use_the_samples_themselves():
    """With a period of exactly 60 steps the resampled record is the last 66 periods' samples."""
    omega = 2 * np.pi / 0.06
    t = np.arange(4001) * 1e-3 + 6.0
    ts = _series(t, omega)
    spec = steady_spectrum(ts, omega, 0.29)
    n = 66 * 60
    f, P = amplitude_spectrum(t[-n - 1 : -1], ts.q[-n - 1 : -1, 0])
    np.testing.assert_allclose(spec.amplitude[:, 0], P, rtol=0, atol=1e-12 * 1.3e-3)


def test_flat_top_where_whole_periods_are_impossible():
    """Under 12 samples a period: the flat-top window, whose line reads within its 0.01 dB ripple."""
    omega = 2 * np.pi * 90.3  # 11.07 samples a period at 1 kHz
    t = np.linspace(6.0, 10.0, 4001)
    spec = steady_spectrum(_series(t, omega), omega, 0.29)
    assert spec.window == "flat-top" and "whole periods impossible" in spec.record
    assert abs(spec.line_at(90.3)["x"] / 1.3e-3 - 1) <= FLAT_TOP_RIPPLE


@pytest.mark.parametrize("offset", [0.0, 0.1, 0.25, 0.37, 0.5])
def test_flat_top_window_reads_a_line_between_bins(offset):
    """A sinusoid `offset` bins off a bin: flat-top within 0.01 dB (1.15e-3), rectangular down to sinc(offset)."""
    n, k = 4000, 100 + offset
    t = np.arange(n) * 1e-3
    x = 0.7 * np.cos(2 * np.pi * k * np.arange(n) / n + 0.4)
    bin_ = 100 + int(round(offset))
    _, flat = amplitude_spectrum(t, x, "flat-top")
    _, rect = amplitude_spectrum(t, x, "rectangular")
    assert abs(flat[bin_] / 0.7 - 1) <= FLAT_TOP_RIPPLE, f"flat-top at {offset} bins: {flat[bin_] / 0.7 - 1:.2e}"
    d = abs(offset - round(offset))
    np.testing.assert_allclose(rect[bin_] / 0.7, np.sinc(d), atol=2e-3)  # leakage from the negative frequency


def test_hermite_resample_is_exact_for_quintics_and_matches_scipy():
    rng = np.random.default_rng(5)
    c = rng.normal(size=6)
    t = np.sort(rng.uniform(0, 1, 30))
    poly = np.polynomial.Polynomial(c)
    y, dy, ddy = (poly.deriv(m)(t)[:, None] for m in range(3))
    t_new = np.linspace(t[0], t[-1], 97)
    np.testing.assert_allclose(hermite_resample(t, y, dy, ddy, t_new)[:, 0], poly(t_new), rtol=1e-12, atol=1e-12)
    # a sinusoid: scipy's Bernstein-form Hermite interpolant of the same data
    w = 104.72
    t = np.arange(0, 0.5, 1e-3)
    y, dy, ddy = np.sin(w * t), w * np.cos(w * t), -(w**2) * np.sin(w * t)
    t_new = np.linspace(0, t[-1], 1777)
    ours = hermite_resample(t, y[:, None], dy[:, None], ddy[:, None], t_new)[:, 0]
    bp = scipy.interpolate.BPoly.from_derivatives(t, np.column_stack([y, dy, ddy]))(t_new)
    np.testing.assert_allclose(ours, bp, atol=1e-12)
    bound = (w * 1e-3 / 2) ** 6 / 720
    assert np.abs(ours - np.sin(w * t_new)).max() <= bound


def test_matrix_pencil_recovers_damped_sinusoids():
    """Three damped modes in two channels (one weak, one channel missing a mode): exact frequencies and damping."""
    f = np.array([3.3, 19.4, 41.3])
    zeta = np.array([0.13, 0.07, 0.04])
    wn = 2 * np.pi * f / np.sqrt(1 - zeta**2)
    s = -zeta * wn + 1j * 2 * np.pi * f
    t = np.arange(300) * 3e-3
    amps = np.array([[1.0, 0.05, 2e-4], [0.2, 0.0, 0.01]])
    Y = np.column_stack([np.real((a * np.exp(0.4j)) @ np.exp(np.outer(s, t))) for a in amps])
    f_est, zeta_est = matrix_pencil(Y, 3e-3)
    np.testing.assert_allclose(f_est, f, rtol=1e-9)
    np.testing.assert_allclose(zeta_est, zeta, rtol=1e-7)


def test_peak_finder_ignores_a_ripple_on_a_skirt():
    """A bump 2.3 % of the maximum high but 0.02 % prominent, on a peak's skirt, is no peak; a real second peak is."""
    f = np.linspace(0, 80, 801)
    P = 1.0 / (1 + ((f - 20) / 1.5) ** 2) + 0.1 / (1 + ((f - 50) / 0.5) ** 2)
    P += 1e-3 * np.exp(-(((f - 30.0) / 0.1) ** 2))
    found = [round(fp) for fp, _ in find_peaks(f, P)]
    assert found == [20, 50], found


# -- the baseline ------------------------------------------------------------------


def test_baseline_forced_spectrum_drive_line_is_the_steady_amplitude(baseline_result):
    """The forced spectrum at the drive read 1.096 mm (scalloping, -16 %) against 1.3025 mm; now within 1e-6."""
    r = baseline_result
    line = r.drive_line()
    for c in ("y", "psi", "phi"):
        rel = abs(line[c] / r.steady_amplitude[c] - 1)
        assert rel < 1e-6, f"{c}: spectrum line {line[c]:.9e} vs steady {r.steady_amplitude[c]:.9e} ({rel:.1e})"


def test_baseline_free_phi_spectrum_has_no_ripple_peak(baseline_result):
    phi = [f for f, _ in baseline_result.free_spectrum.peaks["phi"]]
    assert not any(abs(f - 22.28) < 0.5 for f in phi), phi


def test_matrix_pencil_of_the_free_decay_recovers_the_modal_damped_frequencies(baseline_result):
    """Nonlinear terms shift a frequency by O(angle^2) relative (largest angle 5.8e-3 rad: 3.4e-5).

    The FFT peaks miss by up to 0.8 % (a short, strongly damped record)."""
    r = baseline_result
    angle = np.abs(r.free.q[:, 3:]).max()
    rows = [row for row in r.free_peaks_vs_modal if row["excited"]]
    assert len(rows) == 3
    for row in rows:
        rel = abs(row["pencil_hz"] / row["damped_hz"] - 1)
        assert rel < angle**2, f"{row['damped_hz']:.4f} Hz: matrix pencil {row['pencil_hz']:.6f} Hz ({rel:.1e})"
        assert abs(row["pencil_damping_ratio"] / row["damping_ratio"] - 1) < angle**2
        assert abs(row["pencil_difference_hz"]) < abs(row["difference_hz"])


def test_paper_machine_is_the_baseline(baseline):
    p = baseline.parameters().as_dict()
    for k, v in machine_values(p).items():
        assert v == pytest.approx(PAPER_MACHINE[k], rel=1e-12, abs=1e-15), k
    for k, v in PAPER_DRIVE.items():
        assert p[k] == pytest.approx(v, rel=1e-12), k
    assert reference_applies(p) == {"frequencies": True, "amplitudes": True}


def test_same_machine_written_with_x5_y5_is_the_paper_machine(baseline):
    p = baseline.parameters().replace(r_c=0.0, x5=-0.05, y5=0.0).as_dict()
    assert reference_applies(p)["frequencies"]
    assert not reference_applies({**p, "M": 2 * 67.1})["frequencies"]
    assert not reference_applies({**p, "e": 0.01})["amplitudes"] and reference_applies({**p, "e": 0.01})["frequencies"]


# -- reports of other machines -----------------------------------------------------

FIGURE_KEYS = (
    "mode_shapes",
    "free_time",
    "free_spectrum",
    "forced_time",
    "forced_spectrum",
    "sieve_trajectories",
    "frequency_response",
)


def _config(tmp_path, name, **sections):
    """The baseline with sections replaced (dict: updated; None: removed)."""
    import yaml

    data = yaml.safe_load(BASELINE.read_text())
    for key, value in sections.items():
        if value is None:
            data.pop(key, None)
        elif isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    data["name"] = name
    cfg = tmp_path / f"{name}.yaml"
    cfg.write_text(yaml.safe_dump(data, sort_keys=False))
    return cfg


def _analyse(tmp_path, models, name, **sections):
    """summary.json content and report.md text of a derived config (library calls, the session's built models)."""
    loaded = load_config(_config(tmp_path, name, **sections))
    m = loaded.config.model
    r = run_analysis(loaded, model=models[(m.kinematics, m.spring_frame)])
    summary = json.loads(json.dumps(to_jsonable(analysis_summary(r))))
    return summary, analysis_report(summary, {k: f"{k}.png" for k in FIGURE_KEYS})


def _cli(tmp_path, capsys, name, **sections):
    out = tmp_path / name
    code = main(["run", str(_config(tmp_path, name, **sections)), "--out", str(out)])
    return code, out, capsys.readouterr()


def test_no_forced_section_is_labelled_harmonic(tmp_path, models):
    s, report = _analyse(tmp_path, models, "noforced", free=None, forced=None)
    assert s["methods"]["steady_amplitude"] == "harmonic" and s["methods"]["sieve"] == "harmonic"
    assert s["steady_amplitude"] == s["steady_amplitude_harmonic"]
    assert "spectrum_drive_amplitude" not in s
    assert "time simulation of the nonlinear model" not in report and "| simulated |" not in report
    assert "no `forced:` section" in report and "From the harmonic solution of the linearized model" in report


def test_simulated_run_is_labelled_simulated(tmp_path, models):
    s, report = _analyse(tmp_path, models, "forced", free=None, forced={"duration": "3 s", "settle": "2 s"})
    assert s["methods"]["steady_amplitude"] == "simulated" and s["methods"]["steady_amplitude_harmonic"] == "harmonic"
    assert s["methods"]["natural_frequencies_hz"] == "modal" and s["methods"]["spectrum_drive_amplitude"] == "fft"
    assert set(s["method_descriptions"]) >= {"simulated", "harmonic", "modal", "fft"}
    assert set(s["spectrum_drive_amplitude"]) == {"x", "y", "z", "psi", "theta", "phi"}
    assert s["spectrum_windows"]["forced"]["window"] == "rectangular"
    assert "| coordinate | simulated | harmonic |" in report
    assert "From the time simulation of the nonlinear model" in report


def test_a_heavier_machine_gets_no_reference_column(tmp_path, models):
    s, report = _analyse(tmp_path, models, "heavy", free=None, forced=None, parameters={"M": "134.2 kg"})
    assert s["reference_applies"] == {"frequencies": False, "amplitudes": False}
    assert "reference [Hz]" not in report and "3.307" not in report and "| reference |" not in report
    s, report = _analyse(tmp_path, models, "paper", free=None, forced=None)
    assert "reference [Hz]" in report and "| 1 | 3.3066 | 3.307 |" in report and "| y | 1.303 mm | 1.30 mm |" in report


def test_prose_and_cli_line_follow_this_run_at_beta_90(tmp_path, capsys, models):
    """At beta = 90 deg the drive pushes along x: the report and the CLI line say x, not y and psi."""
    s, report = _analyse(tmp_path, models, "beta90", free=None, forced=None, parameters={"beta": "90 deg"})
    assert s["dominant_coordinates"][0] == "x"
    assert "the largest motion is x, not y" in report
    assert "reference [Hz]" not in report and "| reference |" not in report
    code, _, io = _cli(tmp_path, capsys, "beta90cli", free=None, forced=None, parameters={"beta": "90 deg"})
    assert code == 0
    line = next(ln for ln in io.out.splitlines() if ln.startswith("steady amplitude"))
    assert line.startswith("steady amplitude (harmonic): x = ") and "psi" not in line and " y = " not in line
    assert "vsopt: warning: the drive (16.67 Hz) lies 5.1 % from natural frequency" in io.err  # warnings go to stderr


def test_small_angle_release_beyond_5_deg_warns(tmp_path, models):
    s, report = _analyse(tmp_path, models, "psi10", forced=None, free={"initial": {"psi": "10 deg"}, "duration": "1 s"})
    small = [w for w in s["warnings"] if "small-angle" in w]
    assert len(small) == 1 and small[0].startswith("the free vibration: psi reaches 10 deg at t = 0 s"), small
    assert small[0] in report


def test_exact_model_release_beyond_5_deg_does_not_warn(tmp_path, models):
    s, _ = _analyse(
        tmp_path,
        models,
        "psi10exact",
        forced=None,
        model={"kinematics": "exact"},
        free={"initial": {"psi": "10 deg"}, "duration": "1 s"},
    )
    assert not [w for w in s["warnings"] if "small-angle" in w]


def test_initial_condition_beyond_max_angle_says_so(tmp_path, capsys):
    code, out, io = _cli(tmp_path, capsys, "psi40", forced=None, free={"initial": {"psi": "40 deg"}, "duration": "1 s"})
    assert code == 1 and not out.exists()
    assert "initial condition beyond max_angle: psi = 0.6981 rad (40 deg)" in io.err
    assert "diverged" not in io.err and "Traceback" not in io.err


def test_resonance_margin_warning_follows_the_drive(tmp_path, models):
    """The baseline drive lies 5.1 % below the z mode (not excited at beta = 0); a 10 Hz drive clears every mode."""
    s, report = _analyse(tmp_path, models, "near", free=None, forced=None)
    near = [w for w in s["warnings"] if "resonance margin" in w]
    assert any("5.1 % from natural frequency 2" in w and "does not excite this mode" in w for w in near), near
    assert "## Warnings" in report
    s, report = _analyse(tmp_path, models, "clear", free=None, forced=None, drive={"omega": "10 Hz"})
    assert not s["warnings"] and "## Warnings" not in report


def test_no_axis_shows_an_offset(tmp_path):
    """Issue 9: a study plot of a value held at 3.45 % in every case (with rounding noise) showed
    matplotlib's offset notation, as if it varied; every saved figure reads its ticks as values."""
    import matplotlib.pyplot as plt

    from vsopt.report.figures import save_figure

    def offset_shown(fig):
        fig.canvas.draw()
        return [ax.yaxis.get_offset_text().get_text() for ax in fig.axes]

    values = 3.45 + 1e-9 * np.arange(10)
    fig, ax = plt.subplots()
    ax.plot(np.arange(10), values)
    assert offset_shown(fig) != [""], "matplotlib's default shows an offset here (the test's premise)"
    plt.close(fig)
    fig, ax = plt.subplots()
    ax.plot(np.arange(10), values)
    save_figure(fig, tmp_path / "constant.png")
    assert offset_shown(fig) == [""]


def test_simulation_noise_reads_as_zero_to_the_integrators_precision(tmp_path, models):
    """At beta = 0 the drive does not move x, z and theta (harmonic solution: exactly 0). The simulation leaves
    round-off in x and theta, far below the integrator's absolute tolerance: report.md shows them as 0 to that
    precision and says why. z, 3 s after the start, still moves by some 5e-10 m, above the tolerance: shown as it is,
    as is phi's small real motion."""
    s, report = _analyse(tmp_path, models, "noise", free=None, forced={"duration": "3 s", "settle": "2 s"})
    floor = s["simulation"]["abstol"]
    assert floor == load_config(BASELINE).config.simulation.abstol
    amp, harm = s["steady_amplitude"], s["steady_amplitude_harmonic"]
    floored = [c for c in amp if amp[c] < floor]
    assert floored and all(harm[c] == 0 for c in floored)  # only what the drive does not move
    assert any(harm[c] == 0 and amp[c] >= floor for c in amp), "a small motion above the tolerance is kept"
    for c, v in amp.items():
        unit = "mm" if c in ("x", "y", "z") else "mrad"
        cell = f"0 (below {floor * 1e3:g} {unit})" if c in floored else f"{v * 1e3:.4g} {unit}"
        assert f"| {c} | {cell} | {harm[c] * 1e3:.4g} {unit} |" in report, c
    assert f"absolute tolerance (simulation.abstol = {floor:g}" in report
