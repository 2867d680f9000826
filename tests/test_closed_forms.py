"""Tier 1: closed forms (decoupled oscillators, energy balance, exact sinusoids)."""

import numpy as np
import pytest

from vsopt.analysis.harmonic import harmonic_response
from vsopt.analysis.modal import modal_analysis
from vsopt.analysis.sieve import _EPS, evaluate_metrics
from vsopt.analysis.simulate import IntegratorSettings, Simulator
from vsopt.analysis.spectrum import amplitude_spectrum, find_peaks, harmonic_fit
from vsopt.model.separator import NQ

UNCOUPLED = dict(kx5=0.0, ky5=0.0, kz5=0.0, bx5=0.0, by5=0.0, bz5=0.0, beta=0.0)


def test_decoupled_natural_frequencies_are_sqrt_k_over_m(model, params):
    """Without the coupling and at beta = 0 the six coordinates decouple (eq. 12)."""
    p = params.replace(**UNCOUPLED)
    expected = {
        "x": np.sqrt(4 * p.kx / p.M),
        "y": np.sqrt(4 * p.ky / p.M),
        "z": np.sqrt(4 * p.kz / p.M),
        "psi": np.sqrt((4 * p.kz * p.y1**2 + 4 * p.ky * p.z1**2) / p.Jx1),
        "theta": np.sqrt(4 * p.kx * p.z1**2 / p.Jy1),
        "phi": np.sqrt(4 * p.kx * p.y1**2 / p.Jz1),
    }
    modes = modal_analysis(model, p).modes
    got = {m.dominant[0]: 2 * np.pi * m.frequency_hz for m in modes}
    for c, w in expected.items():
        np.testing.assert_allclose(got[c], w, rtol=1e-10, err_msg=f"natural frequency of {c}")
        assert next(m for m in modes if m.dominant[0] == c).dominant == (c,)


def test_decoupled_free_decay_matches_damped_oscillator(model, params):
    """y alone: y(t) = y0 e^{-zeta w t} (cos wd t + zeta/sqrt(1-zeta^2) sin wd t), c = 4 by.

    The damping comes from differentiating the Rayleigh function by the velocities
    (README point 3); differentiated by q, as eq. (1) prints, there would be none.
    """
    p = params.replace(**UNCOUPLED, e=0.0)
    y0 = 0.05
    sim = Simulator(model, IntegratorSettings(abstol=1e-12, reltol=1e-10))
    x0 = np.zeros(2 * NQ)
    x0[1] = y0
    ts = sim.run(p, 2.0, 1e-3, x0)
    k, c, m = 4 * p.ky, 4 * p.by, p.M
    w = np.sqrt(k / m)
    zeta = c / (2 * np.sqrt(k * m))
    wd = w * np.sqrt(1 - zeta**2)
    y = y0 * np.exp(-zeta * w * ts.t) * (np.cos(wd * ts.t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * ts.t))
    np.testing.assert_allclose(ts.q[:, 1], y, atol=1e-8 * y0, err_msg="damped free decay of y")
    y_mode = next(m for m in modal_analysis(model, p).modes if m.dominant == ("y",))
    np.testing.assert_allclose(y_mode.damping_ratio, zeta, rtol=1e-10)


def test_decoupled_harmonic_amplitude(harmonic_fn, params):
    p = params.replace(**UNCOUPLED)
    k, c, m, w = 4 * p.ky, 4 * p.by, p.M, p.omega
    amp = p.force_amplitude / np.hypot(k - m * w**2, c * w)
    np.testing.assert_allclose(harmonic_response(harmonic_fn, p).amplitude[1], amp, rtol=1e-12)


@pytest.mark.parametrize("kinematics", ["small_angle", "exact"])
def test_undamped_free_vibration_conserves_energy(models, params, kinematics):
    model = models[(kinematics, "corrected")]
    p = params.replace(bx=0, by=0, bz=0, bx5=0, by5=0, bz5=0, e=0.0, beta=0.4)
    x0 = np.array([1e-3, 5e-3, -2e-3, 0.02, -0.01, 0.015, 0, 0.05, 0, 0.1, 0, -0.1])
    sim = Simulator(model, IntegratorSettings(abstol=1e-13, reltol=1e-11))
    ts = sim.run(p, 2.0, 1e-3, x0)
    T, Pi, _ = model.energy.map(len(ts.t))(np.hstack([ts.q, ts.dq]).T, p.vector())
    H = np.array(T + Pi).ravel()
    assert np.ptp(H) / H[0] < 1e-7, f"T + Pi drifts by {np.ptp(H) / H[0]:.2e} ({kinematics})"


@pytest.mark.parametrize("kinematics", ["small_angle", "exact"])
def test_energy_dissipation_rate_is_twice_rayleigh(models, params, kinematics):
    """d(T + Pi)/dt = -2 Phi on a free damped motion (Phi quadratic in the velocities)."""
    model = models[(kinematics, "corrected")]
    p = params.replace(e=0.0, beta=0.4)
    x0 = np.array([1e-3, 5e-3, -2e-3, 0.02, -0.01, 0.015, 0, 0.05, 0, 0.1, 0, -0.1])
    ts = Simulator(model, IntegratorSettings(abstol=1e-13, reltol=1e-11)).run(p, 0.2, 1e-4, x0)
    T, Pi, Phi = (np.array(v).ravel() for v in model.energy.map(len(ts.t))(np.hstack([ts.q, ts.dq]).T, p.vector()))
    dH = np.gradient(T + Pi, ts.t, edge_order=2)
    err = np.abs(dH + 2 * Phi)[2:-2].max() / np.abs(2 * Phi).max()
    assert err < 1e-3, f"d(T+Pi)/dt + 2 Phi relative error {err:.2e} ({kinematics}); finite-difference step 1e-4 s"


def test_spectrum_of_a_sinusoid_has_its_amplitude():
    t = np.arange(0, 10, 1e-3)
    sig = 0.3 * np.sin(2 * np.pi * 12.5 * t) + 0.1 * np.cos(2 * np.pi * 40.0 * t)
    f, P = amplitude_spectrum(t, sig)
    peaks = find_peaks(f, P)
    np.testing.assert_allclose([fp for fp, _ in peaks], [12.5, 40.0], atol=0.01 * (f[1] - f[0]))  # 1 % of a bin
    np.testing.assert_allclose([a for _, a in peaks], [0.3, 0.1], rtol=1e-9)


def test_harmonic_fit_is_exact_on_any_window():
    t = np.linspace(0.123, 0.777, 500)
    w = 104.72
    sig = 0.2 + 1.5 * np.cos(w * t) - 0.7 * np.sin(w * t) + 0.05 * np.sin(2 * w * t)
    fit = harmonic_fit(t, sig, w)
    np.testing.assert_allclose(
        [fit["c0"][0], fit["a"][0, 0], fit["b"][0, 0], fit["b"][1, 0]], [0.2, 1.5, -0.7, 0.05], atol=1e-10
    )


@pytest.mark.parametrize("delta", [0.0, 0.1, 0.5], ids=["along", "tilted-0.1", "tilted-0.5"])
def test_sieve_metrics_of_a_straight_line(delta):
    """A straight path at angle delta from e: transverse ratio tan(delta), ellipticity 0, error delta."""
    beta = 0.3
    e = np.array([np.sin(beta), np.cos(beta), 0.0])
    n = np.array([np.cos(beta), -np.sin(beta), 0.0])
    a = 1e-3 * (np.cos(delta) * e + np.sin(delta) * n)
    m = evaluate_metrics(np.zeros((1, 3)), a[None], np.zeros((1, 3)), beta)
    np.testing.assert_allclose(m.along, 1e-3 * np.cos(delta), rtol=1e-12)
    # the smoothing of the inner square root biases the squared ratio by at most _EPS / 2
    np.testing.assert_allclose(m.transverse_ratio, np.tan(delta), atol=np.sqrt(_EPS / 2) * 1.001)
    np.testing.assert_allclose(m.ellipticity, 0, atol=1e-12)
    np.testing.assert_allclose(m.direction_error, delta, atol=1e-7)


def test_sieve_metrics_of_a_circle_and_an_ellipse():
    beta = 0.0
    e = np.array([0.0, 1.0, 0.0])
    n = np.array([0.0, 0.0, 1.0])
    circle = evaluate_metrics(np.zeros((1, 3)), 1e-3 * e[None], 1e-3 * n[None], beta)
    np.testing.assert_allclose(circle.ellipticity, 1.0, rtol=1e-12)
    np.testing.assert_allclose(circle.transverse_ratio, 1.0, rtol=1e-12)
    ell = evaluate_metrics(np.zeros((2, 3)), np.array([2e-3 * e, 1e-3 * e]), np.array([0.5e-3 * n, 0.1e-3 * n]), beta)
    np.testing.assert_allclose(ell.ellipticity, [0.25, 0.1], rtol=1e-12)
    np.testing.assert_allclose(ell.direction_error, 0.0, atol=1e-7)
    np.testing.assert_allclose(ell.aggregates["along_spread"], (2 - 1) / 1.5, rtol=1e-12)
