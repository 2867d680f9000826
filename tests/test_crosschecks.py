"""Tier 3: methods checked against each other (modal vs FFT, harmonic vs simulation, variants, integrators)."""

import casadi as ca
import numpy as np
import pytest

from vsopt.analysis.harmonic import harmonic_response
from vsopt.analysis.modal import modal_analysis, undamped_modes
from vsopt.analysis.pipeline import spectrum_of, steady_amplitudes
from vsopt.analysis.sieve import sieve_from_harmonic, sieve_from_timeseries, surface_points
from vsopt.analysis.simulate import IntegratorSettings, Simulator
from vsopt.analysis.spectrum import harmonic_fit
from vsopt.model.kinematics import Exact, SmallAngle
from vsopt.model.separator import NQ


def test_exact_angular_velocity_is_skew_of_Rt_Rdot():
    """Eq. (3) against the body-frame angular velocity [w]x = R^T dR/dt of eq. (5)."""
    a = ca.SX.sym("a", 3)
    da = ca.SX.sym("da", 3)
    kin = Exact()
    R = kin.rotation(a[0], a[1], a[2])
    Rdot = ca.reshape(ca.jtimes(ca.vec(R), a, da), 3, 3)
    W = R.T @ Rdot
    f = ca.Function(
        "w",
        [a, da],
        [ca.vertcat(W[2, 1], W[0, 2], W[1, 0]), kin.angular_velocity(a[0], a[1], a[2], da[0], da[1], da[2]), R.T @ R],
    )
    rng = np.random.default_rng(3)
    for _ in range(5):
        av, dav = rng.uniform(-1, 1, 3), rng.normal(size=3)
        w_skew, w_eq3, RtR = (np.array(v) for v in f(av, dav))
        np.testing.assert_allclose(w_eq3, w_skew, atol=1e-12, err_msg="eq. (3) vs R^T dR/dt")
        np.testing.assert_allclose(RtR, np.eye(3), atol=1e-12, err_msg="R of eq. (5) is orthonormal")


def test_small_angle_forms_are_first_order_of_exact():
    a = ca.SX.sym("a", 3)
    da = ca.SX.sym("da", 3)
    f = ca.Function(
        "d", [a, da], [Exact().rotation(*[a[i] for i in range(3)]) - SmallAngle().rotation(*[a[i] for i in range(3)])]
    )
    for h in (1e-2, 1e-3):
        err = np.abs(np.array(f(h * np.array([1.0, -0.7, 0.4]), np.zeros(3)))).max()
        assert err < 2 * h**2, f"R exact - R small = {err:.2e} at angles ~{h}: should be O(angle^2)"


def test_free_vibration_peaks_sit_at_damped_frequencies(model, params):
    """Released from rest in one mode shape, the spectrum peaks between the damped and undamped frequency.

    x(t) = e^{-s t}(cos wd t + s/wd sin wd t) has |X(w)| = |iw + 2s| / |wn^2 - w^2 + 2isw|,
    whose maximum lies between wd and wn; the FFT adds one bin of resolution.
    """
    p = params.replace(e=0.0)
    M, _, K, _ = model.linearize(p)
    _, V = undamped_modes(M, K)
    modal = modal_analysis(model, p)
    sim = Simulator(model)
    for j, mode in enumerate(modal.modes):
        x0 = np.zeros(2 * NQ)
        x0[:NQ] = 1e-3 * V[:, j] / np.abs(V[:, j]).max()
        ts = sim.run(p, 10.0, 1e-3, x0)
        spec = spectrum_of(ts, max(p.y1, p.z1))
        c = mode.dominant[0]
        f_peak = min((f for f, _ in spec.peaks[c]), key=lambda f: abs(f - mode.damped_frequency_hz))
        resolution = 1 / ts.t[-1]
        lo, hi = mode.damped_frequency_hz - resolution, mode.frequency_hz + resolution
        assert lo <= f_peak <= hi, f"mode {j + 1}: FFT peak {f_peak:.3f} Hz outside [{lo:.3f}, {hi:.3f}] Hz"


def test_harmonic_solution_matches_simulated_steady_state(model, params, harmonic_fn, baseline_result):
    """Complex amplitudes agree up to the nonlinear terms, bounded by the largest angle amplitude."""
    harm = harmonic_response(harmonic_fn, params)
    steady = baseline_result.forced.last(4.0)
    fit = harmonic_fit(steady.t, steady.q, params.omega)
    X_sim = fit["a"][0] - 1j * fit["b"][0]  # a cos + b sin = Re((a - i b) e^{iwt})
    nonlinear = np.abs(harm.X[3:]).max()
    scale = np.array([1, 1, 1, params.z1, params.z1, params.z1])
    err = np.abs((X_sim - harm.X) * scale).max() / np.abs(harm.X[1])
    assert err < nonlinear, f"harmonic vs simulation: {err:.2e} of |Y|, nonlinear bound {nonlinear:.2e}"
    sim_sieve = baseline_result.sieve.aggregates
    harm_sieve = baseline_result.sieve_harmonic.aggregates
    for k in ("along_mean", "along_spread", "transverse_ratio_max"):
        assert abs(sim_sieve[k] / harm_sieve[k] - 1) < nonlinear, f"sieve {k}: simulation vs harmonic"


def test_beta_zero_y_force_excites_no_x_z_theta(model, params, harmonic_fn, baseline_result):
    """Linear: exactly none. Nonlinear: only second-order, below (angle amplitude) x (y amplitude)."""
    X = harmonic_response(harmonic_fn, params).X
    assert np.abs(X[[0, 2, 4]]).max() == 0.0
    steady = baseline_result.forced.last(4.0)
    y_amp = np.abs(steady.q[:, 1]).max()
    bound = np.abs(X[3:]).max() * y_amp
    for i, c in ((0, "x"), (2, "z"), (4, "theta")):
        scale = params.z1 if i >= 3 else 1.0
        amp = np.abs(steady.q[:, i]).max() * scale
        assert amp < bound, f"{c} moves {amp:.2e} m at beta = 0, beyond the second-order bound {bound:.2e} m"


def test_small_angle_and_exact_agree_at_small_amplitude(models, params):
    p = params.replace(beta=np.radians(30))
    out = {}
    for k in ("small_angle", "exact"):
        ts = Simulator(models[(k, "corrected")]).run(p, 6.0, 1e-3).last(2.0)
        out[k] = np.array(list(steady_amplitudes(ts, p.omega).values()))
    angle = out["exact"][3:].max()
    scale = np.array([1, 1, 1, p.z1, p.z1, p.z1])
    err = np.abs((out["exact"] - out["small_angle"]) * scale).max() / out["exact"][1]
    assert err < angle**2 * 10, f"small-angle vs exact: {err:.2e} of |y|; expected O(angle^2) = {angle**2:.1e}"


@pytest.mark.parametrize("plugin", ["idas", "rk", "collocation"])
def test_integrators_agree_with_cvodes(model, params, plugin):
    p = params.replace(beta=np.radians(20))
    ref = Simulator(model).run(p, 1.0, 1e-3)
    other = Simulator(model, IntegratorSettings(plugin=plugin)).run(p, 1.0, 1e-3)
    err = np.abs(other.q[:, :3] - ref.q[:, :3]).max() / np.abs(ref.q[:, 1]).max()
    assert err < 1e-4, f"{plugin} vs cvodes: {err:.2e} relative"


def test_sieve_metrics_harmonic_vs_simulation_at_an_angle(model, params, harmonic_fn):
    p = params.replace(beta=np.radians(45))
    pts = surface_points(p)
    ts = Simulator(model).run(p, 8.0, 1e-3).last(3.0)
    sim = sieve_from_timeseries(model, ts, p, pts).aggregates
    harm = sieve_from_harmonic(model, harmonic_response(harmonic_fn, p), p, pts).aggregates
    bound = np.abs(harmonic_response(harmonic_fn, p).X[3:]).max()
    for k, v in harm.items():
        assert abs(sim[k] - v) <= bound * max(abs(v), 1.0), f"sieve {k} at beta = 45 deg: {sim[k]:.6g} vs {v:.6g}"
