"""Forces on the foundation and isolation (issue 12, section 2).

Closed forms: the transmissibility of a single-mass oscillator on a spring and a damper,
|k + i w c| / |k - m w^2 + i w c| (any vibration textbook, e.g. Den Hartog, Mechanical
Vibrations, section 3.4), which is 1 at r = sqrt(2) for every damping. Momentum balance of
the rigid frame. Second method: the nonlinear support forces along the simulated steady state.
"""

import numpy as np
import pytest
from conftest import single_mass

from vsopt.analysis.foundation import build_foundation_function, foundation_harmonic, isolation_ratios
from vsopt.analysis.harmonic import harmonic_response
from vsopt.model.parameters import PARAMETER_INDEX
from vsopt.model.supports import SUPPORTS, build_support_function
from vsopt.report.summary import analysis_summary


def closed_form_transmissibility(r, zeta):
    return np.sqrt(1 + (2 * zeta * r) ** 2) / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)


@pytest.mark.parametrize("zeta", [0.0, 0.01, 0.1, 0.5, 1.5])
@pytest.mark.parametrize("r", [0.3, 0.9, 1.2, np.sqrt(2), 3.0, 5.04])
def test_single_mass_transmissibility_is_the_closed_form(model, params, r, zeta):
    base, _k, wn = single_mass(params, zeta)
    p = base.replace(omega=r * wn)
    F = foundation_harmonic(model, p)
    expected = closed_form_transmissibility(r, zeta)
    assert F.transmissibility == pytest.approx(expected, rel=1e-10), f"transmissibility at r={r}, zeta={zeta}"
    if r == np.sqrt(2):
        assert F.transmissibility == pytest.approx(1.0, rel=1e-10), "r = sqrt(2) transmits exactly the exciting force"
    # each leaf spring carries ky |Y| elastically in y, the coupling ky5 |Y|
    Y = F.deflection[1, 0]
    assert np.abs(F.elastic[1, :4]) == pytest.approx(np.full(4, p.ky * abs(Y)), rel=1e-10)
    assert abs(F.elastic[1, 4]) == pytest.approx(p.ky5 * abs(Y), rel=1e-10)


@pytest.mark.parametrize("beta_deg", [0.0, 30.0, 70.0])
@pytest.mark.parametrize(
    "variant", [("small_angle", "corrected"), ("exact", "paper")], ids=["small-corrected", "exact-paper"]
)
def test_momentum_balance(models, params, beta_deg, variant):
    """M ddq = f sin(wt) - (element forces on the frame): resultant = -i f + w^2 M X (translations)."""
    from vsopt.analysis.harmonic import build_harmonic_function

    model = models[variant]
    p = params.replace(beta=np.radians(beta_deg))
    F = foundation_harmonic(model, p)
    X = harmonic_response(build_harmonic_function(model), p).X
    M, _C, _K, f = model.linearize(p)
    expected = -1j * f[:3] + p.omega**2 * (M @ X)[:3]
    err = np.abs(F.total - expected).max() / p.force_amplitude
    assert err < 1e-12, f"momentum balance at beta = {beta_deg} deg: {err:.2e} of F"
    # the peak of the resultant (closed form of the ellipse) against a sampled period
    wt = np.linspace(0, 2 * np.pi, 20001)
    sampled = np.linalg.norm(np.real(np.outer(np.exp(1j * wt), expected)), axis=1).max()
    assert F.resultant == pytest.approx(sampled, rel=1e-7), "peak of the resultant vs a sampled period"


def test_support_forces_are_the_gradient_of_the_potential(models, params):
    """Sum over elements of (dDelta_i/dq)^T F_i = dPi/dq: the elastic forces are the energy's own (nonlinear q)."""
    import casadi as ca

    from vsopt.model.energies import coupling_point, spring_points

    p = params.replace(beta=np.radians(25.0))
    P = ca.DM(p.vector())
    points = list(spring_points(P)) + [coupling_point(P)]
    x = np.concatenate([[3e-3, -2e-3, 1e-3, 2e-2, -1.5e-2, 1e-2], np.zeros(6)])
    xs = ca.SX.sym("x", 12)
    for variant, model in models.items():
        _T, Pi, _Phi = model.energy(xs, P)
        _d, elastic, _dm = build_support_function(model.variant)(xs, P)
        g = sum(
            ca.jacobian(model.displacement_point(xs[:6], P, r), xs[:6]).T @ elastic[:, j] for j, r in enumerate(points)
        )
        f = ca.Function("check", [xs], [g, ca.gradient(Pi, xs)[:6]])
        got, want = (np.array(v).ravel() for v in f(x))
        assert np.allclose(got, want, rtol=1e-10, atol=1e-12 * np.abs(want).max()), (
            f"{variant}: support forces vs dPi/dq"
        )


def test_simulated_support_forces_agree_with_harmonic(baseline_result, params):
    """Second method: nonlinear support forces along the simulated steady state, first harmonic."""
    h, s = baseline_result.foundation, baseline_result.foundation_simulated
    nonlinear = np.abs(baseline_result.harmonic.X[3:]).max()  # bound of the neglected terms (largest angle)
    assert abs(s.resultant / h.resultant - 1) < nonlinear, "resultant: simulation vs harmonic"
    for j, name in enumerate(SUPPORTS):
        assert abs(s.support_peak(j) / h.support_peak(j) - 1) < nonlinear, f"{name}: simulation vs harmonic"


def test_isolation_ratio_and_summary(baseline_result):
    fn = baseline_result.modal.natural_frequencies_hz
    f_op = baseline_result.params.omega / (2 * np.pi)
    iso = isolation_ratios(fn, f_op)
    assert iso == {"1": pytest.approx(f_op / fn[0], rel=1e-15)}, "only the 3.3 Hz mode lies below the drive"
    s = analysis_summary(baseline_result)["foundation"]
    assert s["method"] == "harmonic"
    assert set(s["force_amplitude_N"]) == {"x", "y", "z", "resultant"}
    assert set(s["per_support"]) == set(SUPPORTS)
    assert s["transmissibility"] == pytest.approx(s["force_amplitude_N"]["resultant"] / s["exciting_force_N"])
    assert s["isolation_ratio_min"] == pytest.approx(5.0405, abs=1e-4)


def test_foundation_function_is_symbolic_in_the_parameters(model, params):
    """The resultant is a CasADi expression of p: its derivative by AD matches a central difference."""
    import casadi as ca

    fn = build_foundation_function(model)
    p = ca.SX.sym("p", len(params.vector()))
    res = fn(p)[8]
    grad = ca.Function("g", [p], [ca.gradient(res, p)])
    v = params.vector()
    g = np.array(grad(v)).ravel()
    for name in ("ky", "M", "by", "omega"):
        i = PARAMETER_INDEX[name]
        h = 1e-6 * abs(v[i])
        vp, vm = v.copy(), v.copy()
        vp[i] += h
        vm[i] -= h
        fd = (float(fn(vp)[8]) - float(fn(vm)[8])) / (2 * h)
        assert g[i] == pytest.approx(fd, rel=1e-5), f"d resultant / d {name}: AD vs central difference"
