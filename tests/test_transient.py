"""Transients with the shaft angle as a state (issue 12, section 1).

Sources: Lewis, F. M. (1932), "Vibration during acceleration through a critical speed",
Trans. ASME 54, 253-261: an undamped oscillator swept linearly through resonance at constant
force amplitude peaks at 1.467 / sqrt(eta) times the static deflection, eta = sweep angular
acceleration / omega_n^2, asymptotically for small eta. Sommerfeld (1902) / Kononenko (1964):
a motor of limited power is captured at a resonance where the vibration's mean reaction torque
exceeds its spare torque, although a faster steady speed exists.
"""

import csv

import casadi as ca
import numpy as np
import pytest
import yaml
from conftest import BASELINE, ROOT, single_mass, unit_problems

from vsopt.analysis.harmonic import build_harmonic_function, frequency_response, harmonic_response
from vsopt.analysis.pipeline import steady_amplitudes
from vsopt.analysis.simulate import IntegratorSettings, Simulator, TimeSeries
from vsopt.analysis.transient import drive_vector, simulate_transient, steady_branches, steady_start
from vsopt.config import load_config
from vsopt.errors import ConfigError
from vsopt.model.separator import NQ, NX
from vsopt.model.transient import I_ANGLE, I_SPEED, NXT, SpeedProfile, motor_torque, transient_ode

SETTINGS = IntegratorSettings()


@pytest.mark.parametrize("eta", [1e-3, 3e-4])
def test_lewis_passage_through_resonance(model, params, eta):
    """Peak / static deflection of an undamped linear sweep at constant force -> 1.467 / sqrt(eta) (Lewis 1932)."""
    base, k, wn = single_mass(params)
    alpha = eta * wn**2
    T = 1.6 * wn / alpha  # from rest to 1.6 omega_n: the peak (just past resonance) lies inside
    p = base.replace(omega=wn)  # constant amplitude m_d e omega_n^2
    run = simulate_transient(
        model, p, SpeedProfile((0.0, T), (0.0, alpha * T)), T, 2e-3, SETTINGS, np.zeros(NXT), excitation="constant"
    )
    ratio = np.abs(run.q[:, 1]).max() / (p.force_amplitude / k)
    expected = 1.467 / np.sqrt(eta)
    assert ratio == pytest.approx(expected, rel=0.03), f"peak/static at eta={eta}: {ratio:.2f} vs Lewis {expected:.2f}"
    # only the second-order terms of the nonlinear model move anything else
    assert np.abs(run.q[:, [0, 2, 3, 4, 5]]).max() < 1e-6 * np.abs(run.q[:, 1]).max(), "the single mass moves along y"


@pytest.mark.parametrize("kinematics", ["small_angle", "exact"])
def test_constant_speed_reproduces_the_steady_state(models, params, kinematics):
    """A constant profile is eq. (14) exactly: the same motion as today's forced simulation, 1.3025 mm, 0.5287 mrad."""
    model = models[(kinematics, "corrected")]
    run = simulate_transient(
        model, params, SpeedProfile((0.0, 10.0), (params.omega, params.omega)), 10.0, 1e-3, SETTINGS, np.zeros(NXT)
    )
    forced = Simulator(model, SETTINGS).run(params, 10.0, 1e-3, accelerations=False)
    err = np.abs(run.q - forced.q).max() / np.abs(forced.q[:, 1]).max()
    assert err < 1e-6, f"{kinematics}: constant-speed transient vs forced simulation differ by {err:.1e} of |y|"
    keep = run.t >= 6.0 - 1e-12
    amp = steady_amplitudes(TimeSeries(run.t[keep], run.q[keep], run.x[keep, NQ:NX], run.x[keep, NQ:NX]), params.omega)
    assert round(amp["y"] * 1e3, 4) == 1.3025, "steady y amplitude (README: 1.3025 mm)"
    assert round(amp["psi"] * 1e3, 4) == 0.5287, "steady psi amplitude (README: 0.5287 mrad)"
    assert run.x[-1, I_ANGLE] == pytest.approx(params.omega * 10.0, rel=1e-9), "shaft angle = omega t"


@pytest.mark.parametrize("kinematics", ["small_angle", "exact"])
def test_unbalance_force_has_the_acceleration_term(models, params, kinematics):
    """At rest the frame feels m_d e (Omega^2 sin phi - Omega' cos phi) along n: M y'' = F (beta = 0)."""
    model = models[(kinematics, "corrected")]
    profile = SpeedProfile((0.0, 2.0), (0.0, 80.0))  # Omega' = 40 rad/s^2
    f = transient_ode(model, profile, "unbalance")
    x = np.zeros(NXT)
    for phi, W in ((0.3, 20.0), (2.0, 55.0), (4.0, 0.0)):
        x[I_ANGLE], x[I_SPEED] = phi, W
        dx = np.array(f(x, 1.0, params.vector(), drive_vector(None))).ravel()
        F = params.m_d * params.e * (W**2 * np.sin(phi) - 40.0 * np.cos(phi))
        assert params.M * dx[NQ + 1] == pytest.approx(F, rel=1e-12), f"force at phi={phi}, Omega={W}"
        assert dx[I_SPEED] == pytest.approx(40.0), "the prescribed acceleration"


def test_slow_rundown_approaches_the_steady_resonance_from_below(model, params):
    """A damped run-down under the unbalance: slower ramps peak higher, all below the steady resonance peak.

    With zero damping the steady resonance amplitude is unbounded and the peak grows as 1/sqrt(eta)
    without limit (the Lewis test above), so the approach from below is checked at zeta = 0.05.
    """
    base, k, wn = single_mass(params, zeta=0.05)
    top = base.replace(omega=2 * wn)
    frf = frequency_response(build_harmonic_function(model), top, 0.5 * wn / (2 * np.pi), 1.5 * wn / (2 * np.pi), 20001)
    steady_peak = frf.amplitude[:, 1].max()
    x0 = steady_start(harmonic_response(build_harmonic_function(model), top))
    ratios = []
    for T in (10.0, 40.0, 160.0):
        run = simulate_transient(model, top, SpeedProfile((0.0, T), (2 * wn, 0.0)), T, 2e-3, SETTINGS, x0)
        ratios.append(np.abs(run.q[:, 1]).max() / steady_peak)
    assert all(a < b for a, b in zip(ratios, ratios[1:])), f"peaks do not grow as the ramp slows: {ratios}"
    assert ratios[-1] < 1.0, f"a run-down overshoots the steady resonance amplitude: {ratios}"
    assert ratios[-1] > 0.95, f"the slowest run-down stays far below the steady resonance: {ratios}"


@pytest.mark.parametrize("kind", ["dc", "induction"])
def test_motor_power_balance(model, params, kind):
    """d/dt(T + Pi + J Omega^2 / 2 + m_d e cos(phi) Omega y') = (L - H) Omega - 2 Phi on the single mass.

    The last term of the energy is the unbalance's kinetic coupling to the frame; the balance holds
    exactly only if the reaction torque is the consistent counterpart of the Omega' force term.
    """
    base, _k, _wn = single_mass(params, zeta=0.04)
    d = drive_vector(_motor(kind))
    f = transient_ode(model, kind, "unbalance")
    x = ca.SX.sym("x", NXT)
    P = ca.DM(base.vector())
    T, Pi, Phi = model.energy(x[:NX], P)
    W, phi = x[I_SPEED], x[I_ANGLE]
    J = float(d[5]) + base.m_d * base.e**2
    E = T + Pi + 0.5 * J * W**2 + base.m_d * base.e * ca.cos(phi) * W * x[NQ + 1]
    dE = ca.jtimes(E, x, f(x, 0.0, P, ca.DM(d)))
    dm = ca.DM(d)
    from vsopt.model.transient import friction_torque

    rhs = (motor_torque(kind, W, dm) - friction_torque(W, dm)) * W - 2 * Phi
    check = ca.Function("check", [x], [dE, rhs])
    rng = np.random.default_rng(3)
    for _ in range(5):
        xv = np.zeros(NXT)
        xv[0:3] = rng.normal(scale=2e-3, size=3)
        xv[NQ : NQ + 3] = rng.normal(scale=0.1, size=3)
        xv[I_ANGLE], xv[I_SPEED] = rng.uniform(0, 2 * np.pi), rng.uniform(5, 100)
        got, want = (float(v) for v in check(xv))
        assert got == pytest.approx(want, rel=1e-9, abs=1e-12), f"{kind}: power balance"


def _motor(kind, **kw):
    from vsopt.config.schema import MotorSettings

    base = {
        "dc": dict(stall_torque=1.0, idle_speed=110.0),
        "induction": dict(breakdown_torque=1.0, synchronous_speed=110.0, breakdown_slip=0.2),
    }[kind]
    return MotorSettings(
        kind=kind, **{"inertia": 0.05, "friction_torque": 0.05, "viscous_friction": 1e-3, **base, **kw}
    )


def test_torque_curves():
    d_dc = ca.DM(drive_vector(_motor("dc")))
    assert float(motor_torque("dc", 0.0, d_dc)) == 1.0 and float(motor_torque("dc", 110.0, d_dc)) == 0.0
    d_im = ca.DM(drive_vector(_motor("induction")))
    assert float(motor_torque("induction", 110.0 * (1 - 0.2), d_im)) == pytest.approx(1.0), (
        "Kloss: breakdown torque at s_k"
    )
    assert float(motor_torque("induction", 110.0, d_im)) == 0.0, "Kloss: no torque at synchronous speed"
    s = np.linspace(0.01, 1, 500)
    L = [float(motor_torque("induction", 110.0 * (1 - si), d_im)) for si in s]
    assert max(L) == pytest.approx(1.0, rel=1e-4), "Kloss: the breakdown torque is the maximum"


@pytest.mark.parametrize(
    "stall, inertia, captured", [(0.4, 0.2, True), (1.5, 0.05, False)], ids=["weak-captured", "strong-passes"]
)
def test_sommerfeld_capture(model, params, stall, inertia, captured):
    """A weak, slowly accelerating DC motor stays at the resonance although a faster stable speed exists;
    a strong one passes (the passage must also be slow enough for the vibration to build up)."""
    base, _k, wn = single_mass(params, zeta=0.0357)
    motor = _motor("dc", stall_torque=stall, inertia=inertia)
    d = drive_vector(motor)
    run = simulate_transient(model, base, "dc", 30.0, 2e-3, SETTINGS, np.zeros(NXT), d, label="dc")
    final = run.speed[run.t >= 27.0].mean()
    res = steady_branches(model, base.replace(omega=final), motor, d, [wn / (2 * np.pi)], final, 0.05)
    stable = [b["speed_rad_s"] for b in res["branches"] if b["stable"]]
    assert res["captured_at_resonance"] is captured, (
        f"capture with L0 = {stall} N m: final {final:.2f}, branches {res['branches']}"
    )
    # the run ends on a stable branch of the energy balance, whichever it is
    assert min(abs(final - w) for w in stable) < 0.02 * final, f"final speed {final:.2f} vs stable branches {stable}"
    if captured:
        assert max(stable) > 2 * wn, "a faster stable speed exists"


def _transient_config(tmp_path, section):
    data = yaml.safe_load(BASELINE.read_text())
    for key in ("free", "forced"):
        data.pop(key, None)
    data["transient"] = section
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize(
    "section, message",
    [
        ({"duration": "5 s"}, "exactly one of profile"),
        ({"duration": "5 s", "profile": {"kind": "ramp_up"}}, "needs ramp"),
        (
            {"duration": "5 s", "profile": {"kind": "piecewise", "points": [[0, 10], [0, 20]]}},
            "start at 0 s and increase",
        ),
        ({"duration": "5 s", "motor": {"kind": "dc", "inertia": 0.05}}, "needs stall_torque, idle_speed"),
        ({"duration": "5 s", "motor": {"kind": "none", "inertia": 0.05}}, "set start: steady"),
        ({"duration": "5 s", "profile": {"kind": "ramp_down", "ramp": "3 kg"}}, "ramp"),
        ({"duration": "5 s", "profile": {"kind": "ramp_down", "ramp": "3 s", "sped": 3}}, "sped"),
    ],
    ids=["no-drive", "no-ramp", "times", "dc-incomplete", "coast-from-rest", "unit", "unknown-key"],
)
def test_bad_transient_sections(tmp_path, section, message):
    with pytest.raises(ConfigError) as info:
        load_config(_transient_config(tmp_path, section))
    assert message in str(info.value), str(info.value)


def test_rundown_config_summary(tmp_path):
    """configs/rundown.yaml: the summary's transient entry, and its peaks above the steady values."""
    from vsopt.analysis.pipeline import run_analysis
    from vsopt.report import write_analysis
    from vsopt.report.summary import analysis_summary

    result = run_analysis(load_config(ROOT / "configs" / "rundown.yaml"))
    s = analysis_summary(result)
    assert unit_problems(s) == []  # the transient, foundation and springs blocks too
    out = write_analysis(result, tmp_path / "rundown")
    report = (out / "report.md").read_text()
    for heading in ("## Forces on the foundation", "## Transient: the passage", "## Leaf springs"):
        assert heading in report, f"report.md lacks {heading!r}"
    # x's small peak (second order in the large motion) is 50 x the integrator's abstol: real, shown as it is
    x = s["transient"]["peak_amplitude"]["x"]
    assert x > 10 * s["simulation"]["abstol"] and f"| x | {x * 1e3:.4g} mm |" in report
    assert (out / "transient.png").stat().st_size > 10000
    z = np.load(out / "timeseries.npz")
    assert z["transient_x"].shape == (10001, NXT)
    # the same samples as named columns with units beside the npz, read back exactly
    rows = list(csv.reader((out / "timeseries_transient.csv").open()))
    assert rows[0][:3] == ["t [s]", "x [m]", "y [m]"] and rows[0][-2:] == ["shaft_angle [rad]", "shaft_speed [rad/s]"]
    data = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(data[:, 0], z["transient_t"])
    np.testing.assert_array_equal(data[:, 1:], z["transient_x"])
    tr = s["transient"]
    assert tr["profile"] == "ramp_down" and tr["duration_s"] == 10.0
    assert set(tr["peak_amplitude"]) == set(tr["peak_ratio"]) == {"x", "y", "z", "psi", "theta", "phi"}
    assert tr["peak_ratio"]["y"] > 1.5, "passing the 3.3 Hz y mode raises y above its steady amplitude"
    assert tr["peak_foundation_force_N"] > s["foundation"]["force_amplitude_N"]["resultant"]
    near = {row["mode"]: row["time_s"] for row in tr["time_near_natural_frequencies"]}
    # a linear ramp from f_op to 0 in 10 s spends 2 band f_n / (f_op / 10 s) near mode 1
    f1, f_op = s["natural_frequencies_hz"][0], s["excitation"]["frequency_hz"]
    assert near[1] == pytest.approx(2 * 0.05 * f1 / (f_op / 10.0), abs=2e-3)
    sp = s["springs"]  # rundown.yaml's leaf geometry: the transient's peak stress against the operating one
    assert sp["peak_stress_ratio"] > 1.5
    assert sp["static_safety_at_transient_peak"] == pytest.approx(1500e6 / sp["peak_stress_transient_Pa"])


def test_rundown_matches_an_independent_numpy_model(model, params):
    """Second method: the same run-down in numpy (benchmarks/bench_transient.py) with scipy's LSODA."""
    import importlib.util

    from scipy.integrate import solve_ivp

    spec = importlib.util.spec_from_file_location("bench_transient", ROOT / "benchmarks" / "bench_transient.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    p = params.replace(beta=np.radians(20.0))  # every coordinate moves
    ramp = 2.0
    x0 = steady_start(harmonic_response(build_harmonic_function(model), p))
    run = simulate_transient(model, p, SpeedProfile((0.0, ramp), (p.omega, 0.0)), ramp, 1e-3, SETTINGS, x0)
    _M, C, K, _f = model.linearize(p)
    sol = solve_ivp(
        bench.numpy_rhs(p, K, C, p.omega, ramp), (0, ramp), x0, method="LSODA", t_eval=run.t, rtol=1e-10, atol=1e-12
    )
    scale = np.abs(run.q[:, 1]).max()
    for i in range(6):
        err = np.abs(sol.y[i] - run.q[:, i]).max() / scale
        assert err < 1e-6, f"coordinate {i}: vsopt vs numpy/LSODA differ by {err:.1e} of |y|"
    assert np.abs(sol.y[13] - run.speed).max() < 1e-8 * p.omega, "shaft speed"


def test_mean_reaction_torque_matches_the_simulated_orbit(model, params):
    """S(omega) = -m_d e omega^2 Re(n . X) / 2 against m_d e <cos(phi) s''> over a simulated steady orbit."""
    p = params.replace(beta=np.radians(30.0))
    w = p.omega
    profile = SpeedProfile((0.0, 10.0), (w, w))
    x0 = steady_start(harmonic_response(build_harmonic_function(model), p))
    run = simulate_transient(model, p, profile, 4.0, 1e-3, SETTINGS, x0)
    f = transient_ode(model, profile).map(len(run.t))
    dx = np.array(f(run.x.T, run.t[None, :], p.vector(), drive_vector(None))).T
    n = np.array([np.sin(p.beta), np.cos(p.beta), 0.0])
    # R(q) n . r'' with the small-angle R(q) of eq. (6)
    psi, th, ph = run.q[:, 3], run.q[:, 4], run.q[:, 5]
    Rn = np.stack([n[0] - ph * n[1], ph * n[0] + n[1], -th * n[0] + psi * n[1]], axis=1)
    torque = p.m_d * p.e * np.cos(run.x[:, I_ANGLE]) * (Rn * dx[:, NQ : NQ + 3]).sum(axis=1)
    periods = int(np.floor(run.t[-1] * w / (2 * np.pi)))
    keep = run.t <= periods * 2 * np.pi / w + 1e-12  # whole periods
    simulated = np.trapezoid(torque[keep], run.t[keep]) / run.t[keep][-1]
    X = harmonic_response(build_harmonic_function(model), p).X
    S = -0.5 * p.m_d * p.e * w**2 * (n @ X[:3].real)
    nonlinear = np.abs(X[3:]).max()  # relative size of the terms the harmonic solution neglects (largest angle)
    assert simulated == pytest.approx(S, rel=nonlinear), (
        f"mean reaction torque: simulation {simulated:.5g}, harmonic {S:.5g} N m"
    )


def test_piecewise_profile_speed_and_acceleration():
    """The knots' linear interpolation (held after the last knot) and its piecewise-constant slope."""
    prof = SpeedProfile((0.0, 2.0, 5.0, 6.0), (104.72, 60.0, 60.0, 0.0))
    t = ca.SX.sym("t")
    f = ca.Function("profile", [t], [prof.speed(t), prof.acceleration(t)])
    for tv in (0.0, 0.7, 2.0, 3.3, 5.5, 5.99, 6.0, 8.0):
        w, a = (float(v) for v in f(tv))
        assert w == pytest.approx(np.interp(tv, prof.times, prof.speeds), abs=1e-12), f"speed at t = {tv}"
        k = np.searchsorted(prof.times, tv, side="right") - 1
        slope = (
            0.0
            if k >= len(prof.times) - 1
            else (prof.speeds[k + 1] - prof.speeds[k]) / (prof.times[k + 1] - prof.times[k])
        )
        assert a == pytest.approx(slope, abs=1e-12), f"acceleration at t = {tv}"
    with pytest.raises(ValueError, match="increase"):
        SpeedProfile((0.0, 2.0, 2.0), (1.0, 2.0, 3.0))


def test_compiled_transient_is_the_interpreted_one(model, params, monkeypatch):
    """The transient's right-hand side and Jacobian compiled (vsopt.cache, where a C compiler works) give the
    run the interpreted expression gives, within the integration error: 100 x reltol of the largest
    displacement, velocity and shaft state (the convention of the forced simulation's check). The steps differ
    (CVODES takes the Jacobian from the library instead of differentiating the expression); against a run at
    1000x tighter tolerances both are within that, the roll rate dphi the farthest (4e-8 rad/s of 0.126)."""
    from vsopt.analysis.transient import build_transient_integrator

    p = params.replace(beta=np.radians(20.0))
    profile = SpeedProfile((0.0, 1.0), (p.omega, 0.0))
    x0 = steady_start(harmonic_response(build_harmonic_function(model), p))
    F, _ = build_transient_integrator(model, profile, 1.0, 1e-3, SETTINGS)
    compiled = np.array(F(x0=x0, p=p.vector())["xf"])
    monkeypatch.setenv("VSOPT_CACHE", "off")
    G, _ = build_transient_integrator(model, profile, 1.0, 1e-3, SETTINGS)
    interpreted = np.array(G(x0=x0, p=p.vector())["xf"])
    for rows in (slice(0, NQ), slice(NQ, 2 * NQ), slice(2 * NQ, NXT)):
        largest = np.abs(interpreted[rows]).max()
        assert np.abs(compiled[rows] - interpreted[rows]).max() <= 100 * SETTINGS.reltol * largest
