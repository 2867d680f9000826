"""Leaf-spring stiffness, bending stress and fatigue (issue 12, section 3).

Closed forms: Roark's Formulas for Stress and Strain (7th ed.), table 8.1, cases 1a (cantilever,
end load) and 1e (both ends fixed, one end guided): k = 3 E I / L^3 and 12 E I / L^3, M_max = P L and
P L / 2. Second method: the Euler-Bernoulli beam solved numerically from its boundary conditions
(w'''' = 0, a cubic whose four coefficients satisfy the four end conditions).
"""

import numpy as np
import pytest
import yaml
from conftest import BASELINE

from vsopt.analysis.foundation import foundation_harmonic
from vsopt.analysis.springs import END_CONDITIONS, beam_stiffness, corner_stress_amplitude, goodman, spring_report
from vsopt.config import load_config
from vsopt.config.schema import LeafSprings
from vsopt.errors import ConfigError

E, L, b, h = 206e9, 0.163, 0.0126, 0.002


def beam_by_boundary_conditions(ends: str, delta: float, I: float):
    """(end force, max |moment|) of a beam w(x) = c0 + c1 x + c2 x^2 + c3 x^3 clamped at x = 0 with w(L) = delta."""
    rows = [[1, 0, 0, 0], [0, 1, 0, 0], [1, L, L**2, L**3]]  # w(0) = 0, w'(0) = 0, w(L) = delta
    if ends == "fixed-guided":
        rows.append([0, 1, 2 * L, 3 * L**2])  # w'(L) = 0: the guided end does not turn
    else:
        rows.append([0, 0, 2, 6 * L])  # w''(L) = 0: a free end carries no moment
    c = np.linalg.solve(np.array(rows, float), [0, 0, delta, 0])
    x = np.linspace(0, L, 2001)
    moment = E * I * (2 * c[2] + 6 * c[3] * x)
    return abs(E * I * 6 * c[3]), np.abs(moment).max()


@pytest.mark.parametrize("ends", sorted(END_CONDITIONS))
def test_beam_closed_forms_against_the_boundary_value_solution(ends):
    I = b * h**3 / 12
    delta = 1.3e-3
    force, moment = beam_by_boundary_conditions(ends, delta, I)
    assert beam_stiffness(E, I, L, ends) == pytest.approx(force / delta, rel=1e-9), f"{ends}: stiffness"
    sigma = corner_stress_amplitude(delta, 0.0, h, b, E, L, ends)
    assert sigma == pytest.approx(moment * (h / 2) / I, rel=1e-9), f"{ends}: surface stress"


def test_fixed_guided_is_two_cantilevers_in_series():
    """The fixed-guided leaf bends antisymmetrically about its middle: two cantilevers of L/2 in series."""
    I = b * h**3 / 12
    half = beam_stiffness(E, I, L / 2, "cantilever")
    assert beam_stiffness(E, I, L, "fixed-guided") == pytest.approx(half / 2, rel=1e-14)


def _springs(**kw):
    base = dict(length=L, width=b, thickness=h, youngs_modulus=E, ultimate_strength=1.5e9, endurance_limit=5e8)
    return LeafSprings(**{**base, **kw})


def test_stiffness_check_agrees_exactly_and_flags_a_mismatch(model, params):
    # a leaf length that makes 12 E I / L^3 equal to the configured ky, to rounding
    length = (12 * E * (b * h**3 / 12) / params.ky) ** (1 / 3)
    F = foundation_harmonic(model, params)
    rep = spring_report(_springs(length=length), params, F)
    assert rep.stiffness["ky"]["relative_difference"] < 1e-13 and rep.stiffness["ky"]["agrees"]
    wrong = spring_report(_springs(length=1.3 * length), params, F)
    assert not wrong.stiffness["ky"]["agrees"], "a leaf 30 % too long is 2.2x too soft: reported as disagreeing"
    assert wrong.stiffness["ky"]["relative_difference"] == pytest.approx(1 - 1 / 1.3**3, rel=1e-12)


def test_operating_stress_is_the_corner_maximum_over_a_period(model, params):
    """Closed-form phasor maximum against the sampled stress at the four corners of every leaf."""
    F = foundation_harmonic(model, params)
    rep = spring_report(_springs(), params, F)
    wt = np.linspace(0, 2 * np.pi, 40001)
    kappa = END_CONDITIONS["fixed-guided"][1]
    sampled = 0.0
    for j in range(4):
        dy = np.real(F.deflection[1, j] * np.exp(1j * wt))
        dz = np.real(F.deflection[2, j] * np.exp(1j * wt))
        for sz in (1, -1):
            sampled = max(sampled, np.abs(kappa * E / L**2 * (h * dy + sz * b * dz)).max())
    assert rep.stress_amplitude == pytest.approx(sampled, rel=1e-7)
    assert rep.goodman_safety == pytest.approx(5e8 / rep.stress_amplitude, rel=1e-14), "Goodman with no mean stress"
    with_mean = spring_report(_springs(mean_stress=3e8), params, F)
    assert 1 / with_mean.goodman_safety == pytest.approx(rep.stress_amplitude / 5e8 + 3e8 / 1.5e9, rel=1e-14)


def test_goodman_line():
    assert goodman(250e6, 0.0, 500e6, 1500e6) == pytest.approx(2.0)
    assert goodman(0.0 + 1e-9, 750e6, 500e6, 1500e6) == pytest.approx(2.0, rel=1e-6)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"endurance_limit": "2000 MPa"}, "must be below ultimate_strength"),
        ({"thickness": "-2 mm"}, "must be > 0"),
        ({"ends": "pinned"}, "fixed-guided"),
        ({"youngs_modulus": "206 m"}, "youngs_modulus"),
    ],
    ids=["endurance", "negative", "ends", "unit"],
)
def test_bad_springs_sections(tmp_path, change, message):
    data = yaml.safe_load(BASELINE.read_text())
    data["springs"] = {
        "length": "163 mm",
        "width": "12.6 mm",
        "thickness": "2 mm",
        "youngs_modulus": "206 GPa",
        "ultimate_strength": "1500 MPa",
        "endurance_limit": "500 MPa",
        **change,
    }
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert message in str(info.value), str(info.value)
