"""What the material does (issue 13): throw solution (a), particle simulation (b), bed load.

Closed forms: at Kv = sqrt(1 + pi^2) a flight lasts one period and, with plastic impact on a
horizontal deck, the transport is pi g cot(beta) / omega (the particle leaves with the deck's
tangential velocity A omega cos(beta) cos(tau_0) and flies one period; classical throw theory);
a bed that rides with the deck is an added mass equal to its own. Cross-checks: (a) against (b).
The paper's machine (paper.md, section 5 and 6.2): A = 1.3025 mm at 104.72 rad/s.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from conftest import unit_problems

from vsopt.analysis.material.bed import describing_function, loaded_machine, relative_velocity_harmonic
from vsopt.analysis.material.deck import KV_ONE_PERIOD, Deck, PointMotion, classify, stick_margin, throw_index
from vsopt.analysis.material.particle import simulate_particle
from vsopt.analysis.material.run import point_jacobians
from vsopt.analysis.material.throw import flight_angle_function, landing_residual, throw_solution
from vsopt.analysis.modal import undamped_modes
from vsopt.errors import ConfigError

OMEGA = 104.72
G = 9.81


def straight(beta, kv, deck, phase=0.3, omega=OMEGA, z_share=0.0):
    """A point moving A sin(omega t + phase) along e = (sin beta, cos beta, 0) (plus a z part) with throw index kv."""
    A = kv * deck.g_normal / (omega**2 * np.sin(beta)) if beta > 0 else 1.3025e-3
    e = np.array([np.sin(beta), np.cos(beta), 0.0])
    a, b = A * e * np.sin(phase), A * e * np.cos(phase)
    # an elliptic z component, a quarter period out of phase (the rocking's share)
    a = a + np.array([0.0, 0.0, z_share * A * np.cos(phase)])
    b = b + np.array([0.0, 0.0, -z_share * A * np.sin(phase)])
    return PointMotion(a, b, omega)


# -- closed forms -------------------------------------------------------------------------


def test_one_period_flight_and_transport_closed_form_by_both_methods():
    deck = Deck.inclined(0.0, G, friction=0.5)
    beta = np.radians(45)
    m = straight(beta, KV_ONE_PERIOD, deck)
    assert throw_index(m, deck) == pytest.approx(KV_ONE_PERIOD, rel=1e-14)
    v_exact = np.pi * G / np.tan(beta) / OMEGA
    assert v_exact == pytest.approx(0.2943, abs=5e-5)  # the figure
    a = throw_solution(m, deck)
    b = simulate_particle(m, deck)
    for name, flight, v in (("(a)", a["flight_fraction"], a["transport"]), ("(b)", b.flight_fraction, b.transport)):
        assert flight == pytest.approx(1.0, rel=1e-6), f"flight fraction at Kv = sqrt(1 + pi^2) by {name}"
        assert v[0] == pytest.approx(v_exact, rel=1e-6), f"transport pi g cot(beta) / omega by {name}"
        assert abs(v[1]) <= 1e-12 * v_exact
    assert b.periodic


def test_flight_angle_root_is_two_pi_and_the_first_landing():
    f = flight_angle_function()
    assert float(f(np.pi)) == pytest.approx(2 * np.pi, rel=1e-12)
    for kappa in (0.05, 0.7, 2.0, np.pi):
        th = float(f(kappa))
        # the relative height A_n [cos(t0) p - sin(t0) q] is positive throughout the flight
        grid = np.linspace(1e-3, th * (1 - 1e-9), 400)
        h = kappa * (grid - np.sin(grid)) - (grid**2 / 2 - 1 + np.cos(grid))
        assert np.all(h > 0), f"an earlier landing before theta = {th} at kappa = {kappa}"
        assert abs(float(landing_residual(th, kappa))) < 1e-14


def test_flight_angle_is_differentiable_in_the_throw_regime():
    k = ca.MX.sym("k")
    dth = ca.Function("dth", [k], [ca.jacobian(flight_angle_function()(k), k)])
    for kappa in (0.3, 1.0, 2.5):
        fd = (float(flight_angle_function()(kappa + 1e-6)) - float(flight_angle_function()(kappa - 1e-6))) / 2e-6
        assert float(dth(kappa)) == pytest.approx(fd, rel=1e-6)
        # implicit function theorem: dtheta/dkappa = -G_kappa / G_theta = (p / theta^3) / -G_theta
        th = float(flight_angle_function()(kappa))
        G_th = (float(landing_residual(th + 1e-7, kappa)) - float(landing_residual(th - 1e-7, kappa))) / 2e-7
        assert float(dth(kappa)) == pytest.approx(-((th - np.sin(th)) / th**3) / G_th, rel=1e-5)


def test_short_flight_limit_kv_to_one():
    """theta -> 4 kappa as Kv -> 1 (G ~ kappa/6 - theta/24): the series branch near lift-off."""
    for kappa in (1e-6, 1e-4):
        assert float(flight_angle_function()(kappa)) == pytest.approx(4 * kappa, rel=1e-6)


# -- cross-checks (a) vs (b) -------------------------------------------------------------

CASES = [  # beta [deg], Kv, inclination [deg], phase, z share (an elliptic path)
    (45, 2.0, 0.0, 0.3, 0.0),
    (60, 1.25, 5.0, 1.1, 0.0),
    (30, 2.8, -5.0, 0.0, 0.0),
    (75, 1.6, 10.0, 2.0, 0.0),
    (50, 3.0, 3.0, -0.7, 0.1),
    (60, 1.3, 5.0, 0.4, 0.2),
]


@pytest.mark.parametrize("beta,kv,alpha,phase,zs", CASES, ids=[f"b{c[0]}-kv{c[1]}-a{c[2]}-z{c[4]}" for c in CASES])
def test_throw_solution_agrees_with_particle_simulation(beta, kv, alpha, phase, zs):
    """(a) assumes no slip in contact: (b) meets it where friction is ample (mu = 1e6: slip 1e-6 of a radian)."""
    deck = Deck.inclined(np.radians(alpha), G, friction=1e6)
    m = straight(np.radians(beta), kv, deck, phase, z_share=zs)
    a = throw_solution(m, deck)
    b = simulate_particle(m, deck)
    assert b.periodic
    assert a["flight_fraction"] == pytest.approx(b.flight_fraction, rel=1e-4), "flight fraction (a) vs (b)"
    scale = np.linalg.norm(b.transport)
    assert np.linalg.norm(a["transport"] - b.transport) <= 1e-4 * scale, f"transport {a['transport']} vs {b.transport}"
    assert a["lift_off_phase"] == pytest.approx(b.lift_off_phase, abs=1e-9)
    Wa, Wb = a["relative_velocity_harmonic"], b.relative_velocity_harmonic
    assert np.linalg.norm(Wa - Wb) <= 1e-4 * np.linalg.norm(Wb), "first harmonic of the relative velocity"


def test_slip_before_lift_off_vanishes_as_one_over_mu():
    """With finite friction the particle must slip before lift-off (N -> 0): the slip and (b) - (a) scale as 1/mu."""
    m_of = lambda mu: straight(np.radians(45), 2.0, Deck.inclined(0.0, G, mu))
    a = throw_solution(m_of(1e3), Deck.inclined(0.0, G, 1e3))["transport"][0]
    d3 = simulate_particle(m_of(1e3), Deck.inclined(0.0, G, 1e3)).transport[0] - a
    d4 = simulate_particle(m_of(1e4), Deck.inclined(0.0, G, 1e4)).transport[0] - a
    assert d3 > 0 and d4 > 0, "the slip before lift-off sends the particle forward"
    assert d3 / d4 == pytest.approx(10.0, rel=0.02)


# -- regimes ------------------------------------------------------------------------------


def test_regimes_below_lift_off():
    beta = np.radians(60)
    slides = straight(beta, 0.8, Deck.inclined(0.0, G, 0.5))
    rests = straight(beta, 0.8, Deck.inclined(0.0, G, 5.0))
    assert classify(0.8, stick_margin(slides, Deck.inclined(0.0, G, 0.5))) == "sliding"
    assert classify(0.8, stick_margin(rests, Deck.inclined(0.0, G, 5.0))) == "resting"
    r = simulate_particle(rests, Deck.inclined(0.0, G, 5.0))
    assert r.flight_fraction == 0 and np.all(r.transport == 0) and r.lift_off_phase is None
    s = simulate_particle(slides, Deck.inclined(0.0, G, 0.5))
    assert s.flight_fraction == 0 and s.transport[0] > 1e-3, "sliding conveys towards the throw's side"
    assert classify(2.0, -1.0) == "throw" and classify(KV_ONE_PERIOD, -1.0) == "throw"
    assert classify(3.5, -1.0) == "long_flight"


def test_paper_machine_at_beta_zero(model, params, harmonic_fn):
    """Stroke 2.605 mm and K = 1.456 at the mass centre; Kv = 0 there, and no transport on a horizontal deck."""
    from vsopt.analysis.harmonic import harmonic_response
    from vsopt.analysis.material.surface import point_process
    from vsopt.analysis.sieve import sieve_from_harmonic

    h = harmonic_response(harmonic_fn, params)
    c = sieve_from_harmonic(model, h, params, np.zeros((1, 3)))
    deck = Deck.inclined(0.0, G, 0.5)
    pp = point_process([0, 0, 0], c.a[0], c.b[0], params.omega, np.array([0.0, 1.0, 0.0]), deck)
    assert pp.stroke == pytest.approx(2.605e-3, abs=5e-7)
    assert pp.machine_factor == pytest.approx(1.456, abs=5e-4)
    assert pp.throw_index == 0.0
    assert pp.regime == "sliding"  # A omega^2 = 1.46 g beats mu g
    assert np.linalg.norm(pp.transport) <= 1e-12 * pp.stroke * params.omega, "zero transport to rounding"


# -- the bed ------------------------------------------------------------------------------


def test_bed_riding_with_the_deck_is_exactly_its_mass():
    m = straight(np.radians(60), 0.7, Deck.inclined(0.0, G, 5.0))
    W, how = relative_velocity_harmonic(m, Deck.inclined(0.0, G, 5.0))
    assert how == "rigid" and np.all(W == 0)
    ma, ca_ = describing_function(m, W, 3.0)
    assert np.all(ma == 3.0) and np.all(ca_ == 0.0)


def test_throwing_bed_describing_function_by_both_methods():
    deck = Deck.inclined(np.radians(5), G, 1e6)
    m = straight(np.radians(60), 1.3, deck)
    Wa, how = relative_velocity_harmonic(m, deck)
    assert how == "a"
    ma, cd = describing_function(m, Wa, 1.0)
    mb, cb = describing_function(m, simulate_particle(m, deck).relative_velocity_harmonic, 1.0)
    np.testing.assert_allclose(ma, mb, rtol=1e-4, err_msg="added mass (a) vs (b)")
    np.testing.assert_allclose(cd, cb, rtol=1e-4, atol=1e-4 * np.abs(cb).max(), err_msg="added damping (a) vs (b)")
    # energy balance: the deck's mean power into the bed's normal motion, omega^2 c_n |U_n|^2 / 2, is the kinetic
    # energy the plastic impacts destroy per period, v_land^2 / 2 per unit mass, over T
    kv, An = throw_index(m, deck), m.normal_amplitude
    t0 = np.arcsin(1 / kv)
    th = float(flight_angle_function()(np.sqrt(kv**2 - 1)))
    v_land = OMEGA * An * (np.cos(t0) - th / kv - np.cos(t0 + th))
    T = 2 * np.pi / OMEGA
    assert cd[0] == pytest.approx(v_land**2 / T / (OMEGA**2 * An**2), rel=1e-9)


def test_bed_below_lift_off_scales_translational_frequencies(model, params):
    """Coupling at O1 decouples translation from rotation: f_translation scales as sqrt(M / (M + m_bed))."""
    from vsopt.analysis.sieve import surface_points

    p = params.replace(r_c=0.0, z5=0.0, e=2e-3)  # a light drive: Kv < 1 and sticking with mu = 5
    M, C, K, f = model.linearize(p)
    pts = surface_points(p, (3, 3))
    S = point_jacobians(model, p, pts)
    deck = Deck.inclined(0.0, G, 5.0)
    base = np.sqrt(undamped_modes(M, K)[0])
    for frac in (0.1, 0.2):
        lm = loaded_machine(M, C, K, f, p.omega, S, deck, frac * p.M)
        assert lm.converged and set(lm.methods) == {"rigid"}
        np.testing.assert_allclose(lm.added_mass[:3, :3], frac * p.M * np.eye(3), rtol=1e-14, atol=1e-12)
        loaded = np.sqrt(undamped_modes(M + lm.added_mass, K)[0])
        trans = [j for j in range(6) if np.argmax(np.abs(undamped_modes(M, K)[1][:, j])) < 3]
        assert len(trans) == 3
        np.testing.assert_allclose(loaded[trans] / base[trans], np.sqrt(1 / (1 + frac)), rtol=1e-10)
        np.testing.assert_allclose(lm.natural_hz[trans] * 2 * np.pi / base[trans], np.sqrt(1 / (1 + frac)), rtol=1e-10)


# -- config -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "process,needle",
    [
        ({"inclination": "5 deg", "gravity_direction": [-1, 0, 0]}, "not both"),
        ({"gravity_direction": [1, 0, 0]}, "x component"),
        ({"inclination": "95 deg"}, "between -90 and 90"),
        ({"friction": -0.1}, "friction"),
        ({"restitution": 1.5}, "restitution"),
        ({"frcition": 0.5}, "frcition"),
    ],
    ids=["both", "deck-faces-down", "steep", "negative-friction", "restitution", "typo"],
)
def test_bad_process_section_is_refused(tmp_path, process, needle):
    import yaml

    from tests.conftest import BASELINE
    from vsopt.config import load_config

    data = yaml.safe_load(BASELINE.read_text())
    data["process"] = process
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as exc:
        load_config(path)
    assert needle in str(exc.value)


def test_gravity_direction_equals_inclination():
    from vsopt.config.schema import Process

    a = Deck.from_config(Process(inclination="5 deg"))
    b = Deck.from_config(Process(gravity_direction=(-np.cos(np.radians(5)), np.sin(np.radians(5)), 0.0)))
    np.testing.assert_allclose(a.gravity, b.gravity, rtol=1e-15)
    assert a.inclination == pytest.approx(np.radians(5), rel=1e-12)


def test_run_writes_the_process_section(tmp_path):
    """A small throw config through the pipeline and the report (2 x 2 points, harmonic path)."""
    import json

    import yaml

    from tests.conftest import ROOT
    from vsopt.analysis.pipeline import run_analysis
    from vsopt.config import load_config
    from vsopt.report import write_analysis

    data = yaml.safe_load((ROOT / "configs" / "throw.yaml").read_text())
    data.pop("forced")
    data["sieve"] = {"grid": [2, 2]}
    data["frequency_response"]["points"] = 50
    data["process"]["bed_loads"] = [0.0, 0.1]
    data["process"]["bed_mass"] = "5 kg"
    path = tmp_path / "small.yaml"
    path.write_text(yaml.safe_dump(data))
    result = run_analysis(load_config(path))
    out = write_analysis(result, tmp_path / "out")
    whole = json.loads((out / "summary.json").read_text())
    assert unit_problems(whole) == []
    s = whole["process"]
    for key in ("machine_factor", "throw_index", "regime", "transport_velocity", "per_point", "method"):
        assert key in s
    assert 1.1 < s["throw_index"]["min"] < s["throw_index"]["max"] < 1.4, "configs/throw.yaml: a light, uneven throw"
    assert s["regime"] == "throw" and s["transport_velocity"]["mean"] > 0
    assert len(s["per_point"]) == 4 and len(s["bed_loads"]) == 2 and s["bed"]["bed_mass"] == 5.0
    f0, f1 = (np.array(c["natural_frequencies_hz"]) for c in s["bed_loads"])
    assert np.all(f1 < f0), "a bed lowers every natural frequency"
    report = (out / "report.md").read_text()
    assert "## What the material does" in report
    for fig in ("particle_paths.png", "transport_surface.png", "regime_map.png"):
        assert (out / fig).stat().st_size > 0 and fig in report
    # without figures (--no-figures, --figures html) the section is written and links no image (it raised KeyError)
    bare = (write_analysis(result, tmp_path / "nofig", figures=()) / "report.md").read_text()
    assert "## What the material does" in bare and "![" not in bare and "Regimes: resting" in bare


def test_throw_transport_is_differentiable_in_the_motion():
    """The NLP-ready form: d(transport, flight)/d(a, b) by CasADi AD against central differences."""
    from vsopt.analysis.material.throw import throw_expressions

    a, b = ca.MX.sym("a", 3), ca.MX.sym("b", 3)
    deck = Deck.inclined(np.radians(5), G, 0.5)
    e = throw_expressions(a, b, OMEGA, ca.DM(deck.gravity))
    out = ca.vertcat(e["transport"], e["flight_fraction"])
    f = ca.Function("f", [a, b], [out])
    jac = ca.Function("j", [a, b], [ca.jacobian(out, ca.vertcat(a, b))])
    m = straight(np.radians(60), 1.6, deck, phase=0.8, z_share=0.1)
    J = np.array(jac(m.a, m.b))
    x0 = np.concatenate([m.a, m.b])
    h = 1e-9
    for k in range(6):
        dx = np.zeros(6)
        dx[k] = h
        fd = (np.array(f((x0 + dx)[:3], (x0 + dx)[3:])) - np.array(f((x0 - dx)[:3], (x0 - dx)[3:]))).ravel() / (2 * h)
        np.testing.assert_allclose(J[:, k], fd, rtol=1e-5, atol=1e-6 * np.abs(J).max(), err_msg=f"column {k}")


def test_bouncing_and_long_flights_terminate_and_say_so():
    """Restitution > 0: (a) does not apply; (b) runs, and reports whether it found a periodic regime."""
    deck = Deck.inclined(0.0, G, 0.5, restitution=0.5)
    m = straight(np.radians(45), 1.5, deck)
    assert throw_solution(m, deck) is None
    r = simulate_particle(m, deck)
    assert r.periodic and 0 < r.flight_fraction < 1
    # beyond sqrt(1 + pi^2), plastic: a period-1 orbit of continuous flight (land, relift at once) transports
    # pi g cot(beta) / omega as well (cos(tau_1) = pi / Kv)
    deck = Deck.inclined(0.0, G, 0.5)
    r = simulate_particle(straight(np.radians(45), 3.6, deck), deck)
    assert r.periodic and r.flight_fraction == pytest.approx(1.0, rel=1e-9)
    assert r.transport[0] == pytest.approx(np.pi * G / OMEGA, rel=1e-9)


def test_surface_aggregates_of_an_uneven_throw():
    """Two points, one below lift-off and one throwing: regime 'mixed', spread from the speeds, both methods named."""
    from vsopt.analysis.material.surface import surface_process

    deck = Deck.inclined(np.radians(5), G, 0.5)
    beta = np.radians(45)
    ms = [straight(beta, 0.9, deck), straight(beta, 1.2, deck)]
    s = surface_process(
        np.zeros((2, 3)), [m.a for m in ms], [m.b for m in ms], OMEGA, beta, deck, (ms[0].a, ms[0].b), "harmonic"
    )
    g = s.aggregates()
    assert g["regime"] == "mixed" and g["regime_counts"] == {"sliding": 1, "throw": 1}
    speeds = [p.speed for p in s.points]
    assert g["transport_velocity"]["spread"] == pytest.approx((max(speeds) - min(speeds)) / np.mean(speeds), rel=1e-12)
    assert g["throw_solution_vs_simulation"]["points"] == 1
    d = s.as_dict()
    assert d["per_point"][0].get("throw_solution") is None and "throw_solution" in d["per_point"][1]
    assert d["machine_factor"] == pytest.approx(
        ms[0].along_amplitude(np.array([np.sin(beta), np.cos(beta), 0])) * OMEGA**2 / G
    )
