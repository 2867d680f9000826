"""The forced simulation's fast paths (issue 15): cvodes on the compiled library's own entry points, the states
written straight into numpy, the support forces in one compiled loop. Each must compute exactly what the path
it replaces computed (same operations: equal to the last bit), and fail as loudly."""

import casadi as ca
import numpy as np
import pytest

from vsopt.analysis.foundation import support_histories
from vsopt.analysis.simulate import CVODES_ENTRIES, IntegratorSettings, Simulator, cvodes_entries, integrate
from vsopt.cache import cached_function, find_compiler
from vsopt.errors import SimulationError
from vsopt.model.separator import NX

needs_compiler = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")


@pytest.fixture(scope="module")
def tilted(params):
    return params.replace(beta=np.radians(20.0))  # every coordinate moves


def previous_path(model, settings, duration, step):
    """The integrator as vsopt built it before issue 15: the compiled DAE with its Jacobian (jac_<name>) and
    no cvodes entry points, so CasADi wraps it in MX Functions daeF and jacF."""
    x, t = ca.SX.sym("x", NX), ca.SX.sym("t")
    p = ca.SX.sym("p", model.ode.size1_in(2))
    none = ca.SX(0, 1)
    dae = ca.Function(
        "previous_dae", [t, x, none, p, none], [ca.cse(model.ode(x, t, p)), none, none, none], ca.dyn_in(), ca.dyn_out()
    )
    dae, lookup = cached_function(dae, jacobian=True)
    grid = np.linspace(0.0, duration, int(round(duration / step)) + 1)
    return ca.integrator("previous", "cvodes", dae, 0.0, list(grid[1:]), settings.options()), lookup


@needs_compiler
def test_cvodes_calls_the_compiled_entry_points_and_takes_the_same_steps(model, tilted):
    sim = Simulator(model)
    F = sim.integrator(2.0, 1e-3)
    assert sim.rhs_method.startswith("compiled C")
    # served by the library itself: no MX Function between cvodes and the compiled code
    assert [F.get_function(name).class_name() for name in CVODES_ENTRIES] == ["External", "External"]
    G, lookup = previous_path(model, sim.settings, 2.0, 1e-3)
    assert lookup.compiled and G.get_function("daeF").class_name() == "MXFunction"
    x0, pv = np.zeros(NX), tilted.vector()
    new = {}
    fast = integrate(F, x0, pv, new)
    before = np.array(G(x0=x0, p=pv)["xf"]).T
    old = G.stats()
    # the Jacobian entry is the expression CasADi differentiated before: the same steps, the same numbers
    assert (new["nsteps"], new["nfevals"], new["nlinsetups"]) == (old["nsteps"], old["nfevals"], old["nlinsetups"])
    assert np.array_equal(fast, before)


def test_the_entry_points_are_the_dae_and_its_jacobian(model, tilted):
    """daeF is the DAE's ode, jacF its Jacobian in x: checked against CasADi's own Jacobian of the expression and
    a central difference (closed form of nothing here: two methods)."""
    x, t = ca.SX.sym("x", NX), ca.SX.sym("t")
    p = ca.SX.sym("p", model.ode.size1_in(2))
    none = ca.SX(0, 1)
    dae = ca.Function("d", [t, x, none, p, none], [model.ode(x, t, p), none, none, none], ca.dyn_in(), ca.dyn_out())
    daef, jacf = cvodes_entries(dae)
    assert (daef.name_in(), daef.name_out()) == tuple(map(list, CVODES_ENTRIES["daeF"]))
    assert (jacf.name_in(), jacf.name_out()) == tuple(map(list, CVODES_ENTRIES["jacF"]))
    rng = np.random.default_rng(3)
    xv, tv, pv = 1e-3 * rng.standard_normal(NX), 0.0123, tilted.vector()
    assert np.array_equal(np.array(daef(tv, xv, [], pv, [])[0]), np.array(model.ode(xv, tv, pv)))
    J = np.array(jacf(tv, xv, [], pv, [])[0])
    assert np.allclose(J, np.array(ca.Function("j", [x, t, p], [ca.jacobian(model.ode(x, t, p), x)])(xv, tv, pv)))
    h = 1e-7
    fd = np.column_stack(
        [
            (np.array(model.ode(xv + h * e, tv, pv)) - np.array(model.ode(xv - h * e, tv, pv))).ravel() / (2 * h)
            for e in np.eye(NX)
        ]
    )
    assert np.allclose(J, fd, rtol=1e-6, atol=1e-6 * np.abs(J).max())


@pytest.mark.parametrize("plugin", ["cvodes", "rk"])
def test_states_written_into_numpy_are_casadis(model, tilted, plugin):
    F = Simulator(model, IntegratorSettings(plugin=plugin)).integrator(0.5, 1e-3)
    x0 = np.zeros(NX)
    x0[1] = 1e-3
    assert np.array_equal(integrate(F, x0, tilted.vector()), np.array(F(x0=x0, p=tilted.vector())["xf"]).T)


def test_integrate_refuses_inputs_of_the_wrong_size(model, tilted):
    F = Simulator(model).integrator(0.5, 1e-3)
    with pytest.raises(ValueError, match=r"takes x0 \(12,\)"):
        integrate(F, np.zeros(NX - 1), tilted.vector())
    with pytest.raises(ValueError, match="and p"):
        integrate(F, np.zeros(NX), tilted.vector()[:-1])


def test_a_failing_integration_still_says_why(model, tilted):
    sim = Simulator(model, IntegratorSettings(max_num_steps=5))
    with pytest.raises(SimulationError, match="max_num_steps = 5 was reached"):
        sim.run(tilted, 1.0, 1e-3)


@needs_compiler
def test_compiled_support_forces_are_the_interpreted_ones(model, tilted, monkeypatch):
    """One compiled loop over the samples against CasADi's interpreted map: the same IEEE operations, the same
    numbers to the last bit (vsopt.cache.FLAGS), in the (n, 3, 5) layout of the interpreted path."""
    ts = Simulator(model).run(tilted, 1.0, 1e-3)
    X = np.hstack([ts.q, ts.dq])
    compiled = support_histories(model, tilted, X)
    monkeypatch.setenv("VSOPT_CACHE", "off")
    interpreted = support_histories(model, tilted, X)
    for a, b in zip(compiled, interpreted):
        assert a.shape == (len(ts.t), 3, 5) and np.abs(a).max() > 0
        assert np.array_equal(a, b)
