"""Benchmark: a 10 s run-down with the shaft angle as a state, vsopt (CasADi cvodes) vs scipy solve_ivp.

The paper's machine (configs/rundown.yaml: linear run-down from the steady orbit at the operating
speed to rest in 10 s) at beta = 20 deg so that every coordinate moves. The scipy side is what a
user would write: the small-angle model in numpy (the inertial terms of eq. 16 as corrected in the
README, constant K and C, the force R(q) n m_d e (Omega^2 sin phi - Omega' cos phi), the shaft angle
and speed as states), solved with LSODA and DOP853 at the same tolerances on the same output grid.
Both sides start from the same state and are checked to give the same motion.

    python benchmarks/bench_transient.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from vsopt.analysis.harmonic import build_harmonic_function, harmonic_response
from vsopt.analysis.pipeline import build_model, integrator_settings
from vsopt.analysis.simulate import integrate
from vsopt.analysis.transient import build_transient_integrator, profile_of, steady_start, transient_dae
from vsopt.config import load_config

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))  # the numpy model beside it, also when loaded by a test

from bench_simulation import best_of, inertia_terms  # noqa: E402 (after the path above)


def numpy_rhs(p, K, C, w0: float, ramp: float):
    """dx/dt of the small-angle model with the shaft angle and speed as states, in numpy."""
    n = np.array([np.sin(p.beta), np.cos(p.beta), 0.0])
    a = -w0 / ramp

    def rhs(t, x):
        q, dq, phi, W = x[:6], x[6:12], x[12], x[13]
        Mq, g, R = inertia_terms(p, q, dq)
        dW = a if t < ramp else 0.0
        Q = np.zeros(6)
        Q[:3] = R @ (p.m_d * p.e * (W**2 * np.sin(phi) - dW * np.cos(phi)) * n)
        ddq = np.linalg.solve(Mq, Q - C @ dq - K @ q - g)
        return np.concatenate([dq, ddq, [W, dW]])

    return rhs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--beta-deg", type=float, default=20.0, help="a beta where all coordinates move")
    args = ap.parse_args()
    print(f"load average (1, 5, 15 min): {', '.join(f'{v:.2f}' for v in os.getloadavg())} on {os.cpu_count()} cores")
    loaded = load_config(ROOT / "configs" / "rundown.yaml")
    p = loaded.parameters().replace(beta=np.radians(args.beta_deg))
    cfg = loaded.config
    duration, dt = cfg.transient.duration, cfg.simulation.output_step
    s = integrator_settings(loaded)
    profile, _ = profile_of(cfg.transient.profile, p.omega)

    t0 = time.perf_counter()
    model = build_model(loaded)
    F, grid = build_transient_integrator(model, profile, duration, dt, s)
    x0 = steady_start(harmonic_response(build_harmonic_function(model), p))
    integrate(F, x0, p.vector())
    t_build = time.perf_counter() - t0
    t_vsopt, out = best_of(lambda: integrate(F, x0, p.vector()), args.repeat)  # as simulate_transient does
    ref = np.vstack([x0, out])

    _M, C, K, _f = model.linearize(p)
    rhs = numpy_rhs(p, K, C, profile.speeds[0], profile.times[1])
    results = {}
    for method in ("LSODA", "DOP853"):
        t, sol = best_of(
            lambda method=method: solve_ivp(
                rhs, (0, duration), x0, method=method, t_eval=grid, rtol=s.reltol, atol=s.abstol
            ),
            args.repeat if method == "LSODA" else 1,
        )
        results[f"solve_ivp {method}"] = (t, sol.y.T)

    print(
        f"{duration:g} s run-down (shaft angle a state) at beta = {args.beta_deg} deg, rtol {s.reltol}, atol {s.abstol}, "
        f"{len(grid)} samples"
    )
    print(f"vsopt model + integrator build and first run (once): {t_build * 1e3:.1f} ms")
    print(f"{'vsopt (cvodes)':18s} {t_vsopt * 1e3:9.1f} ms")
    for name, (t, x) in results.items():
        diff = np.abs(x[:, :3] - ref[:, :3]).max() / np.abs(ref[:, 1]).max()
        print(f"{name:18s} {t * 1e3:9.1f} ms   x{t / t_vsopt:7.1f} vs vsopt   max diff {diff:.1e} of |y|")
    print(f"load average after: {', '.join(f'{v:.2f}' for v in os.getloadavg())}")
    where_the_time_goes(model, profile, duration, dt, s, x0, p)


def where_the_time_goes(model, profile, duration, dt, s, x0, p):
    """CPU split of one run on the interpreted DAE (the integrator's own timers; vsopt's run above is on the
    compiled right-hand side and Jacobian): the ODE's right-hand side, its Jacobian (Newton's matrix), the rest
    (CVODES' steps and the output grid), and the same run with 11 outputs. What follows was measured before the
    right-hand side was compiled:

    CPU (process) time, not wall: on a loaded machine the wall time of a 0.1 s run is mostly waiting.
    Measured (load 8 on 2 cores): 69 ms, of which the right-hand side 37 ms (6459 calls, 612 SX instructions,
    5.7 us each), the Jacobian 11 ms, the rest 21 ms; with 11 outputs instead of 10001, 64 ms: the output grid
    costs 7 %, so evaluating the outputs in bulk cannot buy the 1.3x that 30x needs. The right-hand side's
    cost is the model itself (the residual without the accelerations is 481 of the 612 instructions; only 49
    purely parametric subexpressions can be hoisted out of it, ``casadi.extract_parametric``: 612 -> 589, no
    gain measured), and a JIT-compiled DAE Function does not reach CVODES here (CasADi 3.8.2 regenerates its
    daeF from the expression: the same 37 ms, measured).
    """
    import casadi as ca

    opts = {**s.options(), "record_time": True}
    dae = transient_dae(model, profile)  # interpreted here: CVODES' timers split the RHS from the rest
    for label, m in (("the output grid", round(duration / dt)), ("11 outputs", 10)):
        G = ca.integrator("transient_timed", s.plugin, dae, 0.0, list(np.linspace(0, duration, m + 1)[1:]), opts)
        G(x0=x0, p=p.vector())
        c0 = time.process_time()
        G(x0=x0, p=p.vector())
        cpu = time.process_time() - c0
        st = G.stats()
        rhs, jac = st["t_proc_daeF"], st["t_proc_jacF"]
        print(
            f"vsopt CPU, {label:15s}: {cpu * 1e3:6.1f} ms; right-hand side {rhs * 1e3:5.1f} ms ({st['nfevals']} calls, "
            f"{rhs / st['nfevals'] * 1e6:.1f} us each), Jacobian {jac * 1e3:5.1f} ms ({st['nlinsetups']} setups), "
            f"rest {(cpu - rhs - jac) * 1e3:5.1f} ms; {st['nsteps']} steps"
        )


if __name__ == "__main__":
    main()
