"""Tier 2: the paper (shared/paper.md) - its parameters, load cases and equations.

Reference numbers: natural frequencies at beta = 0 and the steady amplitudes of y
and psi under the section 6.2 drive, as given for the paper's parameters in
issue #2; each is checked to the digits it is given with.
"""

import casadi as ca
import numpy as np
import pytest
from paper_eq16 import EQ16, MISPRINTS
from polynomial import monomial_coefficients

from vsopt.analysis.modal import modal_analysis
from vsopt.model import PARAMETER_NAMES
from vsopt.reference import NATURAL_FREQUENCIES_HZ, STEADY_AMPLITUDE

REFERENCE_HZ = [(text, i) for i, text in enumerate(NATURAL_FREQUENCIES_HZ)]


def half_unit(text: str) -> float:
    """Half a unit in the last printed digit of a number."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0**-decimals


@pytest.mark.parametrize("text,index", REFERENCE_HZ, ids=[t for t, _ in REFERENCE_HZ])
def test_natural_frequencies_of_the_paper(model, params, text, index):
    f = modal_analysis(model, params).natural_frequencies_hz[index]
    assert abs(f - float(text)) <= half_unit(text), (
        f"natural frequency {index + 1}: {f:.5f} Hz vs {text} Hz (paper parameters)"
    )


STEADY = [(c, text, 1e-3) for c, (text, _unit) in STEADY_AMPLITUDE.items()]  # mm and mrad


@pytest.mark.parametrize("coord,text,scale", STEADY, ids=[c for c, _, _ in STEADY])
def test_steady_amplitudes_of_the_paper_drive(baseline_result, coord, text, scale):
    amp = baseline_result.steady_amplitude[coord]
    assert abs(amp / scale - float(text)) <= half_unit(text), (
        f"steady amplitude of {coord}: {amp:.4g} vs {text}e-3 (section 6.2)"
    )


def test_coupling_point_reads_sin_beta(model, params):
    """Point 1: y5 = r_c sin(beta). The reading y5 = r_c cos(beta) misses the reference frequencies."""
    p = params.replace(beta=np.radians(30))
    x5, y5, z5 = p.coupling_point
    np.testing.assert_allclose([x5, y5, z5], [-p.r_c * np.cos(p.beta), p.r_c * np.sin(p.beta), p.z5])
    # the point lies on the line through O1 perpendicular to the force (sin b, cos b, 0)
    assert abs(x5 * np.sin(p.beta) + y5 * np.cos(p.beta)) < 1e-15
    # the printed reading at beta = 0 puts the coupling at y5 = r_c: frequency 3 moves off 19.48
    printed = params.replace(r_c=0.0, x5=-params.r_c, y5=params.r_c)
    f = modal_analysis(model, printed).natural_frequencies_hz
    assert abs(f[2] - 19.48) > half_unit("19.48"), "the cos reading should not reproduce 19.48 Hz"


@pytest.mark.parametrize("beta_deg", [0, 20, 45, 70, 90])
def test_corrected_spring_frame_keeps_force_perpendicular_to_springs(models, params, beta_deg):
    """Point 2: a force along the excitation direction bends the leaf springs only (stiffness 4 ky)."""
    p = params.replace(kx5=0, ky5=0, kz5=0, beta=np.radians(beta_deg))
    b = p.beta
    e = np.array([np.sin(b), np.cos(b), 0.0])
    K = models[("small_angle", "corrected")].linearize(p)[2][:3, :3]
    np.testing.assert_allclose(e @ K @ e, 4 * p.ky, rtol=1e-12, err_msg=f"corrected frame at beta = {beta_deg} deg")
    K_paper = models[("small_angle", "paper")].linearize(p)[2][:3, :3]
    literal = 4 * (p.ky * np.cos(2 * b) ** 2 + p.kx * np.sin(2 * b) ** 2)
    np.testing.assert_allclose(e @ K_paper @ e, literal, rtol=1e-12, err_msg=f"paper frame at beta = {beta_deg} deg")


# --- the eq. (16) audit --------------------------------------------------------------------------

NAMES = ["x", "y", "z", "psi", "th", "phi"]
VNAMES = NAMES + ["d" + n for n in NAMES] + ["dd" + n for n in NAMES]


@pytest.fixture(scope="module")
def audit_setup(models):
    rng = np.random.default_rng(16)
    pv = {n: rng.uniform(0.5, 2.0) for n in PARAMETER_NAMES}
    pv.update(r_c=0.0, beta=0.7)  # coupling point given directly as (x5, y5, z5), as in eq. (16)
    V = ca.SX.sym("v", 18)
    p = ca.DM([pv[n] for n in PARAMETER_NAMES])
    residual = models[("small_angle", "paper")].residual
    lhs = residual(V[0:6], V[6:12], V[12:18], 0.0, p)  # sin(omega*0) = 0: Q vanishes, the left side stays
    env = {n: V[i] for i, n in enumerate(VNAMES)}
    env.update(M=pv["M"], Jx=pv["Jx1"], Jy=pv["Jy1"], Jz=pv["Jz1"], c=np.cos(pv["beta"]), s=np.sin(pv["beta"]))
    env.update(
        {
            k: pv[k]
            for k in (
                "kx",
                "ky",
                "kz",
                "bx",
                "by",
                "bz",
                "kx5",
                "ky5",
                "kz5",
                "bx5",
                "by5",
                "bz5",
                "y1",
                "z1",
                "x5",
                "y5",
                "z5",
            )
        }
    )
    return V, lhs, env


def _table(terms, V, env):
    out = {}
    for t in terms:
        for k, v in monomial_coefficients(eval(t, {}, env), V, VNAMES).items():
            out[k] = out.get(k, 0.0) + v
    return out


def _differences(a, b):
    return {k for k in set(a) | set(b) if abs(a.get(k, 0.0) - b.get(k, 0.0)) > 1e-9 * max(1.0, abs(a.get(k, 0.0)))}


@pytest.mark.parametrize("eq_index,eq", list(enumerate(EQ16)), ids=list(EQ16))
def test_derived_equations_match_eq16_after_the_listed_corrections(audit_setup, eq_index, eq):
    V, lhs, env = audit_setup
    derived = monomial_coefficients(lhs[eq_index], V, VNAMES)
    fixes = {m.printed: m.corrected for m in MISPRINTS if m.equation == eq}
    corrected = [fixes.get(t, t) for t in EQ16[eq]]
    diff = _differences(derived, _table(corrected, V, env))
    assert not diff, f"eq. (16), {eq} equation: derived and corrected printed terms differ in {sorted(diff)}"


def test_each_listed_misprint_differs_from_the_derivation(audit_setup):
    """The list is exact: every printed term listed is wrong, and nothing else is."""
    V, lhs, env = audit_setup
    for eq_index, eq in enumerate(EQ16):
        derived = monomial_coefficients(lhs[eq_index], V, VNAMES)
        printed = _table(EQ16[eq], V, env)
        found = _differences(derived, printed)
        listed = set()
        for m in (m for m in MISPRINTS if m.equation == eq):
            assert m.printed in EQ16[eq], f"{m.printed!r} is not a printed term of the {eq} equation"
            listed |= set(_table([m.printed], V, env)) | set(_table([m.corrected], V, env))
        assert found == listed, f"{eq} equation: differing monomials {sorted(found)} vs listed {sorted(listed)}"


def test_generalized_force_is_eq15(models):
    """Q_xyz = R(q) P(t) with the small-angle R of eq. (6); Q_psi = Q_theta = Q_phi = 0."""
    model = models[("small_angle", "paper")]
    q = ca.SX.sym("q", 6)
    t = ca.SX.sym("t")
    rng = np.random.default_rng(15)
    pv = ca.DM(rng.uniform(0.5, 2.0, len(PARAMETER_NAMES)))
    z = ca.SX.zeros(6)
    Q = model.residual(q, z, z, 0.0, pv) - model.residual(q, z, z, t, pv)
    f = ca.Function("Q", [q, t], [Q])
    qn, tn = rng.normal(size=6) * 0.01, 0.37
    P = np.array(pv).ravel()
    i = {n: k for k, n in enumerate(PARAMETER_NAMES)}
    F = P[i["m_d"]] * P[i["e"]] * P[i["omega"]] ** 2 * np.sin(P[i["omega"]] * tn)
    b = P[i["beta"]]
    psi, th, ph = qn[3:]
    R = np.array([[1, -ph, th], [ph, 1, -psi], [-th, psi, 1]])
    expected = np.concatenate([R @ (F * np.array([np.sin(b), np.cos(b), 0])), np.zeros(3)])
    np.testing.assert_allclose(np.array(f(qn, tn)).ravel(), expected, rtol=1e-12, atol=1e-12)
