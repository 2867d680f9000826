"""Benchmark: one optimization of configs/optimize.yaml, vsopt vs what a user without vsopt would write.

Same objective (-mean along amplitude / 1 mm), same limits (transverse ratio and
ellipticity <= 0.05 at every point, spread <= 0.10, every natural frequency >= 20 %
from the drive, angles <= 5 deg), same scaled variables z in [0, 1], same start
(the paper's design), all in one run:

1. vsopt's full run: harmonic path, periodic refinement (collocation), verification
   by simulation (no multi-start, no report writing).
2. scipy SLSQP over a time-simulated steady state (solve_ivp LSODA, 10 s from rest,
   first harmonic fitted over the last 4 s) with finite-difference gradients; the
   simulation is cached per design so objective and constraints share it.
3. SLSQP over the harmonic steady state in plain numpy (complex solve of
   (K - w^2 M + i w C) X = -i f) with finite-difference gradients; M, C, K, f are
   taken from vsopt's linearization so that both solve the same problem.

    python benchmarks/bench_optimize.py [--skip-ivp]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import yaml
from scipy.integrate import solve_ivp
from scipy.linalg import eigh
from scipy.optimize import minimize

from vsopt.analysis.pipeline import build_model
from vsopt.analysis.sieve import surface_points
from vsopt.config.loader import LoadedConfig, read_yaml, validate
from vsopt.optimize.design import DesignSpace
from vsopt.optimize.paths import HarmonicPath
from vsopt.optimize.problem import DesignProblem
from vsopt.optimize.run import run_optimization

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_simulation import numpy_rhs

ROOT = Path(__file__).resolve().parents[1]


def numpy_metrics(a, b, e):
    """Per-point along, transverse ratio, ellipticity of d = a cos + b sin (a, b: n x 3), numpy."""
    ea, eb = a @ e, b @ e
    along = np.hypot(ea, eb)
    out_t, out_e = [], []
    for ai, bi, eai, ebi in zip(a, b, ea, eb):
        at, bt = ai - eai * e, bi - ebi * e
        G = np.array([[at @ at, at @ bt], [at @ bt, bt @ bt]])
        out_t.append(np.sqrt(np.linalg.eigvalsh(G).max()))
        G = np.array([[ai @ ai, ai @ bi], [ai @ bi, bi @ bi]])
        w = np.linalg.eigvalsh(G)
        out_e.append(np.sqrt(max(w[0], 0) / w[1]))
    return along, np.array(out_t) / along, np.array(out_e)


class UserProblem:
    """The optimization as a scipy user writes it; ``steady(params)`` gives the first harmonics of q."""

    def __init__(self, loaded, model, design, steady):
        self.model, self.design, self.steady = model, design, steady
        self.points = surface_points(loaded.parameters(), (5, 5))
        self.cache = {}
        self.evaluations = 0

    def _eval(self, z):
        key = np.asarray(z).tobytes()
        if key not in self.cache:
            self.evaluations += 1
            p = self.design.parameters(self.design.from_scaled(np.clip(z, 0, 1)))
            qa, qb = self.steady(p)
            a, b = displacement(qa, self.points), displacement(qb, self.points)
            e = np.array([np.sin(p.beta), np.cos(p.beta), 0.0])
            along, tr, el = numpy_metrics(a, b, e)
            M, _C, K, _f = self.model.linearize(p)
            fn = np.sqrt(np.abs(eigh(K, M, eigvals_only=True))) / (2 * np.pi)
            fe = p.omega / (2 * np.pi)
            angles = np.hypot(qa[3:], qb[3:])
            g = np.concatenate(
                [
                    1 - tr / 0.05,
                    1 - el / 0.05,
                    [1 - (along.max() - along.min()) / along.mean() / 0.10],
                    np.abs(fn - fe) / fe / 0.2 - 1,
                    1 - angles / np.radians(5),
                ]
            )
            self.cache[key] = (-along.mean() / 1e-3, g, (along.mean(), tr.max(), el.max()))
        return self.cache[key]

    def solve(self, z0):
        res = minimize(
            lambda z: self._eval(z)[0],
            z0,
            method="SLSQP",
            bounds=[(0, 1)] * len(z0),
            constraints=[{"type": "ineq", "fun": lambda z: self._eval(z)[1]}],
            options={"maxiter": 200, "ftol": 1e-9},
        )
        return res, self._eval(res.x)


def displacement(q, points):
    """Small-angle displacement of body points: [x, y, z] + (R - I) r, R - I = skew(psi, theta, phi)."""
    return q[:3][None, :] + np.cross(q[3:][None, :], points)


def harmonic_numpy(model):
    def steady(p):
        M, C, K, f = model.linearize(p)
        X = np.linalg.solve(K - p.omega**2 * M + 1j * p.omega * C, -1j * f)
        return X.real, -X.imag  # q = a cos + b sin

    return steady


def simulated(model, duration=10.0, settle=6.0, rtol=1e-8, atol=1e-10):
    def steady(p):
        _M, C, K, _f = model.linearize(p)
        t = np.linspace(settle, duration, int((duration - settle) / 1e-3) + 1)
        sol = solve_ivp(numpy_rhs(p, K, C), (0, duration), np.zeros(12), method="LSODA", t_eval=t, rtol=rtol, atol=atol)
        A = np.column_stack([np.ones_like(t), np.cos(p.omega * t), np.sin(p.omega * t)])
        coef = np.linalg.lstsq(A, sol.y[:6].T, rcond=None)[0]
        return coef[1], coef[2]

    return steady


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--skip-ivp", action="store_true", help="skip the (slow) SLSQP over solve_ivp")
    args = ap.parse_args()
    data = read_yaml((ROOT / "configs" / "optimize_amplitude.yaml").read_text(), "optimize.yaml")
    data["optimize"]["solver"]["multistart"] = 0  # one start, as the scipy runs
    loaded = LoadedConfig(validate(data, "optimize.yaml"), "bench", "optimize.yaml", yaml.safe_dump(data))
    model = build_model(loaded)
    design = DesignSpace.from_config(loaded.config.optimize, loaded.parameters())
    z0 = design.to_scaled(design.start)

    t0 = time.perf_counter()
    r = run_optimization(loaded)
    t_full = time.perf_counter() - t0
    t_vsopt = t_full - r.seconds["baseline"]
    t0 = time.perf_counter()
    hp = DesignProblem(
        model, design, loaded.config.optimize, HarmonicPath(model, surface_points(loaded.parameters(), (5, 5)))
    )
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    ha = hp.solve(z0)
    t_harm = time.perf_counter() - t0
    print(
        f"vsopt full run (harmonic + periodic + verification): {t_vsopt:.2f} s, objective {r.final.best.objective:.6f}, "
        f"along {r.final.metrics['along_mean'] * 1e3:.4f} mm, verified {r.verified} (stages: "
        + ", ".join(f"{k} {v:.2f} s" for k, v in r.seconds.items())
        + ")"
    )
    print(
        f"vsopt harmonic path: solve {t_harm * 1e3:.1f} ms ({ha.iterations} iterations, {ha.status}), "
        f"NLP build {t_build * 1e3:.0f} ms, objective {ha.objective:.6f}"
    )

    up = UserProblem(loaded, model, design, harmonic_numpy(model))
    check = up._eval(ha.x[: design.size])[2]
    print(
        f"same problem: at vsopt's harmonic optimum the numpy metrics give along {check[0] * 1e3:.6f} mm "
        f"(vsopt {hp.solution(ha, (ha,)).metrics['along_mean'] * 1e3:.6f} mm)"
    )
    t0 = time.perf_counter()
    res, (J, g, m) = up.solve(z0)
    t_np = time.perf_counter() - t0
    print(
        f"SLSQP over the numpy harmonic steady state: {t_np * 1e3:.1f} ms, {res.nit} iterations, {up.evaluations} "
        f"steady states, '{res.message}', objective {J:.6f}, min constraint {g.min():+.2e}"
    )
    print(
        f"  vsopt harmonic solve vs SLSQP numpy: x{t_np / t_harm:.1f} (with vsopt's NLP build: x{t_np / (t_harm + t_build):.2f})"
    )

    if not args.skip_ivp:
        up = UserProblem(loaded, model, design, simulated(model))
        t0 = time.perf_counter()
        res, (J, g, m) = up.solve(z0)
        t_ivp = time.perf_counter() - t0
        print(
            f"SLSQP over solve_ivp steady states: {t_ivp:.1f} s, {res.nit} iterations, {up.evaluations} simulations, "
            f"'{res.message}', objective {J:.6f}, min constraint {g.min():+.2e}"
        )
        print(
            f"  vsopt full run vs SLSQP + solve_ivp: x{t_ivp / t_vsopt:.1f} faster; objective vsopt {r.final.best.objective:.6f} "
            f"vs {J:.6f} ({'equal or better' if r.final.best.objective <= J + 1e-6 * abs(J) else 'WORSE'})"
        )


if __name__ == "__main__":
    main()
