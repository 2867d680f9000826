"""Benchmark: a 10 s forced simulation, vsopt (CasADi cvodes) vs scipy solve_ivp (LSODA, RK45), one run.

The scipy side is what a user would write: the small-angle model in numpy (the
inertial terms of eq. 16 as corrected in the README, the spring and damper forces
as constant K and C matrices, the force of eq. 15), the same tolerances and
output grid. Both runs are checked to give the same motion.

vsopt runs twice: on the right-hand side compiled to C (vsopt.cache; cvodes with the compiled
RHS and Jacobian, the accelerations in one compiled loop) and interpreted (VSOPT_CACHE=off, as
before the cache). Both are compared with a run at 100x tighter tolerances (the integration
error) and timed against the floor: the closed-form solution of the linearized model at the
same samples (eigen-decomposition plus the harmonic particular solution; exact, no stepping).
The machine's load is printed before and after.

    python benchmarks/bench_simulation.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from vsopt.analysis.pipeline import build_model, integrator_settings
from vsopt.analysis.simulate import IntegratorSettings, Simulator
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


def linear_closed_form(M, C, K, f, omega, t):
    """x(t) (n, 12) of M q'' + C q' + K q = f sin(omega t) from rest, exactly: eigen-decomposition of the
    first-order system for the homogeneous part, q_p = Re(X e^{i omega t}) with (K - w^2 M + i w C) X = -i f."""
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((6, 6)), np.eye(6)], [-Mi @ K, -Mi @ C]])
    lam, V = np.linalg.eig(A)
    X = np.linalg.solve(K - omega**2 * M + 1j * omega * C, -1j * f)
    e = np.exp(1j * omega * t)[:, None]
    xp = np.hstack([np.real(e * X), np.real(1j * omega * e * X)])
    c = np.linalg.solve(V, -xp[0])  # from rest: the homogeneous part cancels x_p(0)
    return np.real((np.exp(np.outer(t, lam)) * c) @ V.T) + xp


def load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg()) + f" ({os.cpu_count()} cores)"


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

    print("before:", load())
    t0 = time.perf_counter()
    model = build_model(loaded)
    sim = Simulator(model, integrator_settings(loaded))
    sim.run(p, duration, dt)  # first call: builds (or loads from the cache) the integrator and the RHS
    t_build = time.perf_counter() - t0
    t_vsopt, ts = best_of(lambda: sim.run(p, duration, dt, accelerations=False), args.repeat)
    t_accel, ts_acc = best_of(lambda: sim.run(p, duration, dt), args.repeat)
    os.environ["VSOPT_CACHE"] = "off"
    vm = Simulator(model, integrator_settings(loaded))
    t0 = time.perf_counter()
    vm.run(p, duration, dt)
    t_build_vm = time.perf_counter() - t0
    t_vm, ts_vm = best_of(lambda: vm.run(p, duration, dt, accelerations=False), args.repeat)
    t_vm_acc, ts_vm_acc = best_of(lambda: vm.run(p, duration, dt), args.repeat)
    tight = Simulator(model, IntegratorSettings(abstol=s.abstol / 100, reltol=s.reltol / 100, multistep=s.multistep,
                                                max_num_steps=10 * s.max_num_steps))
    ref_tight = tight.run(p, duration, dt, accelerations=False).q
    os.environ.pop("VSOPT_CACHE")

    M, C, K, f = model.linearize(p)
    t_floor, x_lin = best_of(lambda: linear_closed_form(M, C, K, f, p.omega, grid), max(args.repeat, 10))

    _, _, K, _ = model.linearize(p)
    C = model.linearize(p)[1]
    rhs = numpy_rhs(p, K, C)
    results = {"vsopt (cvodes)": (t_vsopt, ts.q)}
    for method, repeat in (("LSODA", args.repeat), ("RK45", 1)):
        t, sol = best_of(lambda: solve_ivp(rhs, (0, duration), np.zeros(12), method=method, t_eval=grid, rtol=s.reltol, atol=s.abstol), repeat)
        results[f"solve_ivp {method}"] = (t, sol.y[:6].T)

    ref = ts.q
    scale = np.abs(ref[:, :3]).max()
    rel = lambda a, b: float(np.abs(a[:, :3] - b[:, :3]).max() / scale)  # translations, of the largest amplitude
    print(f"10 s forced simulation at beta = {args.beta_deg} deg, rtol {s.reltol}, atol {s.abstol}, {len(grid)} samples "
          f"(best of {args.repeat})")
    print(f"vsopt, RHS {sim.rhs_method}: {t_vsopt * 1e3:.1f} ms states only, {t_accel * 1e3:.1f} ms with exact "
          f"accelerations (build/load and first run {t_build * 1e3:.0f} ms)")
    print(f"vsopt, RHS interpreted (VSOPT_CACHE=off): {t_vm * 1e3:.1f} ms states only, {t_vm_acc * 1e3:.1f} ms with "
          f"accelerations (build and first run {t_build_vm * 1e3:.0f} ms); compiled x{t_vm / t_vsopt:.2f}, with "
          f"accelerations x{t_vm_acc / t_accel:.2f}")
    print(f"same motion: compiled vs interpreted {rel(ts.q, ts_vm.q):.1e}; each vs 100x tighter tolerances: compiled "
          f"{rel(ts.q, ref_tight):.1e}, interpreted {rel(ts_vm.q, ref_tight):.1e} (of the largest translation); "
          f"accelerations compiled vs interpreted {float((np.abs(ts_acc.ddq - ts_vm_acc.ddq).max(axis=0) / np.abs(ts_vm_acc.ddq).max(axis=0)).max()):.1e}")
    small = p.replace(e=p.e * 1e-3)  # nearly linear: the closed form and cvodes must agree
    Ms, Cs, Ks, fs = model.linearize(small)
    q_small = sim.run(small, duration, dt, accelerations=False).q
    check = rel(linear_closed_form(Ms, Cs, Ks, fs, small.omega, grid)[:, :6], q_small) * scale / np.abs(q_small[:, :3]).max()
    print(f"floor check: at 1/1000 of the eccentricity (nearly linear) the closed form and vsopt agree to {check:.1e}")
    print(f"floor, closed form of the linearized model: {t_floor * 1e3:.2f} ms (vsopt compiled x{t_vsopt / t_floor:.1f}, "
          f"aim <= x10; interpreted x{t_vm / t_floor:.1f}); it differs from the nonlinear run by "
          f"{rel(x_lin[:, :6], ts.q):.1e}")
    for name, (t, q) in results.items():
        diff = np.abs(q[:, :3] - ref[:, :3]).max() / np.abs(ref[:, 1]).max()
        print(f"{name:18s} {t * 1e3:9.1f} ms   x{t / t_vsopt:7.1f} vs vsopt   max diff {diff:.1e} of |y|")
    print("after:", load())


if __name__ == "__main__":
    main()
