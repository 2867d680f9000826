"""Periodic steady state (groundwork for issue 3): collocation vs shooting vs time simulation vs harmonic."""

import numpy as np
import pytest

from vsopt.analysis.harmonic import harmonic_response
from vsopt.analysis.simulate import Simulator
from vsopt.periodic import Collocation, MultipleShooting


@pytest.fixture(scope="module")
def case(model, params, harmonic_fn):
    p = params.replace(beta=np.radians(30))
    h = harmonic_response(harmonic_fn, p)
    shooting = MultipleShooting(model, intervals=10).solve(p, h)
    return p, h, shooting


def test_shooting_matches_the_last_period_of_a_long_simulation(model, case):
    """After 100 periods the slowest transient (zeta w = 2.8 1/s for the y mode) has decayed to ~1e-7."""
    p, _, orbit = case
    T = 2 * np.pi / p.omega
    ts = Simulator(model).run(p, 100 * T, T / 10, accelerations=False)
    last = ts.q[-11:-1]
    err = np.abs(orbit.x[:, :6] - last).max() / np.abs(last[:, 1]).max()
    assert orbit.residual < 1e-10
    assert err < 1e-6, f"shooting vs simulation: {err:.2e} of |y|"


@pytest.mark.parametrize("scheme", ["radau", "legendre"])
def test_collocation_agrees_with_shooting(model, case, scheme):
    p, h, shooting = case
    orbit = Collocation(model, intervals=40, degree=3, scheme=scheme).solve(p, h)
    err = np.abs(orbit.x[::4, :6] - shooting.x[:, :6]).max() / np.abs(shooting.x[:, 1]).max()
    assert err < 1e-6, f"collocation ({scheme}, 40 x 3) vs shooting: {err:.2e} of |y|"


def test_periodic_orbit_is_the_harmonic_solution_up_to_nonlinear_terms(case):
    p, h, orbit = case
    lin = h.states(orbit.t)
    scale = np.array([1, 1, 1, p.z1, p.z1, p.z1])
    err = np.abs((orbit.x[:, :6] - lin[:, :6]) * scale).max() / np.abs(h.X[1])
    bound = np.abs(h.X[3:]).max()  # nonlinear terms are products with the angles
    assert err < bound, f"periodic vs harmonic: {err:.2e} of |Y|, bound {bound:.1e}"
