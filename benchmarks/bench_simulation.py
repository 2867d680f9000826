"""Benchmark: a 10 s forced simulation, vsopt (CasADi cvodes) vs scipy solve_ivp (LSODA, RK45).

The scipy side is what a user would write: the small-angle model in numpy (the
inertial terms of eq. 16 as corrected in the README, the spring and damper forces
as constant K and C matrices, the force of eq. 15), the same tolerances and
output grid. Both runs are checked to give the same motion.

    python benchmarks/bench_simulation.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from vsopt.analysis.pipeline import build_model, integrator_settings
from vsopt.analysis.simulate import Simulator
from vsopt.config import load_config

ROOT = Path(__file__).resolve().parents[1]


def inertia_terms(p, q, dq):
    """The small-angle model's mass matrix M(q), inertial terms g(q, dq) and rotation R(q) (eq. 6), in numpy."""
    Jx, Jy, Jz, M = p.Jx1, p.Jy1, p.Jz1, p.M
    psi, th, ph = q[3:]
    dpsi, dth, dph = dq[3:]
    Mq = np.zeros((6, 6))
    Mq[0, 0] = Mq[1, 1] = Mq[2, 2] = M
    Mq[3:, 3:] = [[Jx + Jy * ph**2 + Jz * th**2, (Jx - Jy) * ph, Jz * th], [(Jx - Jy) * ph, Jy + Jx * ph**2, 0.0], [Jz * th, 0.0, Jz]]
    g = np.zeros(6)
    g[3] = 2 * Jy * dpsi * dph * ph + (Jx - Jy + Jz) * dth * dph + 2 * Jz * dpsi * dth * th
    g[4] = (Jx - Jy - Jz) * dpsi * dph - Jz * dpsi**2 * th + 2 * Jx * dth * dph * ph
    g[5] = (-Jx + Jy + Jz) * dpsi * dth - Jy * dpsi**2 * ph - Jx * dth**2 * ph
    R = np.array([[1, -ph, th], [ph, 1, -psi], [-th, psi, 1]])
    return Mq, g, R


def numpy_rhs(p, K, C):
    """dx/dt of the small-angle model, written by hand in numpy."""
    F = p.m_d * p.e * p.omega**2
    P0 = np.array([np.sin(p.beta), np.cos(p.beta), 0.0])

    def rhs(t, x):
        q, dq = x[:6], x[6:]
        Mq, g, R = inertia_terms(p, q, dq)
        Q = np.zeros(6)
        Q[:3] = R @ (F * np.sin(p.omega * t) * P0)
        ddq = np.linalg.solve(Mq, Q - C @ dq - K @ q - g)
        return np.concatenate([dq, ddq])

    return rhs


def best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--beta-deg", type=float, default=20.0, help="a beta where all coordinates move")
    args = ap.parse_args()
    loaded = load_config(ROOT / "configs" / "baseline.yaml")
    p = loaded.parameters().replace(beta=np.radians(args.beta_deg))
    s = loaded.config.simulation
    duration, dt = 10.0, s.output_step
    grid = np.linspace(0, duration, int(round(duration / dt)) + 1)

    t0 = time.perf_counter()
    model = build_model(loaded)
    sim = Simulator(model, integrator_settings(loaded))
    sim.run(p, duration, dt)  # first call: builds and caches the integrator and the mapped ODE
    t_build = time.perf_counter() - t0
    t_vsopt, ts = best_of(lambda: sim.run(p, duration, dt, accelerations=False), args.repeat)
    t_accel, _ = best_of(lambda: sim.run(p, duration, dt), args.repeat)

    _, _, K, _ = model.linearize(p)
    C = model.linearize(p)[1]
    rhs = numpy_rhs(p, K, C)
    results = {"vsopt (cvodes)": (t_vsopt, ts.q)}
    for method, repeat in (("LSODA", args.repeat), ("RK45", 1)):
        t, sol = best_of(lambda: solve_ivp(rhs, (0, duration), np.zeros(12), method=method, t_eval=grid, rtol=s.reltol, atol=s.abstol), repeat)
        results[f"solve_ivp {method}"] = (t, sol.y[:6].T)

    ref = ts.q
    print("vsopt returns states like solve_ivp; with exact accelerations at the samples too it takes "
          f"{t_accel * 1e3:.1f} ms")
    print(f"10 s forced simulation at beta = {args.beta_deg} deg, rtol {s.reltol}, atol {s.abstol}, {len(grid)} samples")
    print(f"vsopt model + integrator build and first run (once): {t_build * 1e3:.1f} ms")
    for name, (t, q) in results.items():
        diff = np.abs(q[:, :3] - ref[:, :3]).max() / np.abs(ref[:, 1]).max()
        print(f"{name:18s} {t * 1e3:9.1f} ms   x{t / t_vsopt:7.1f} vs vsopt   max diff {diff:.1e} of |y|")


if __name__ == "__main__":
    main()
