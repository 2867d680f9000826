"""Benchmark: batch evaluation of the 11 outputs per design, vsopt vs vectorized numpy, one run.

The outputs `vsopt sensitivity configs/optimize_amplitude.yaml` samples: the steady sieve metrics
(along mean, spread, transverse ratio max, ellipticity max), the objective and the six natural
frequencies, for 25,600 designs (its Sobol' sample size) drawn around the config's parameters.

1. vsopt: OutputModel.evaluate (the compiled output Function called from numpy in one C loop
   per 1024 designs, :mod:`vsopt.cache`; batched eigen-solves);
2. vsopt as before the cache: the output Function JIT-compiled by CasADi on every run (gcc -O1),
   called through a CasADi map per 8192 designs with a DM -> numpy conversion of each chunk;
3. what a numpy user writes: the small-angle model's M, C, K and f in closed form for every
   design at once (K = sum of J^T diag(k) J over the five connection points, J = frame [I, -skew(r)]),
   the batched complex solve (K - w^2 M + i w C) X = -i f, the metrics per point, np.linalg.eigvalsh.

All three must give the same numbers (checked). The machine's load is printed before and after.

    python benchmarks/bench_batch.py [--designs 25600] [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the shared timer and load line beside it
from bench_simulation import best_of, load  # noqa: E402

from vsopt.analysis.pipeline import build_model  # noqa: E402
from vsopt.analysis.sieve import surface_points
from vsopt.config import load_config
from vsopt.model.parameters import PARAMETER_INDEX as I
from vsopt.sensitivity.outputs import OutputModel

ROOT = Path(__file__).resolve().parents[1]


def skew(r):
    """(n, 3) -> (n, 3, 3) with skew(r) v = r x v."""
    z = np.zeros(len(r))
    return np.stack(
        [
            np.stack([z, -r[:, 2], r[:, 1]], -1),
            np.stack([r[:, 2], z, -r[:, 0]], -1),
            np.stack([-r[:, 1], r[:, 0], z], -1),
        ],
        1,
    )


def numpy_outputs(P, points, along_reference):
    """The 11 outputs for parameter rows P (n, 26), small-angle model, corrected spring frame, numpy only."""
    n = len(P)
    g = lambda name: P[:, I[name]]
    beta = g("beta")
    c, s = np.cos(beta), np.sin(beta)
    zero, one = np.zeros(n), np.ones(n)
    frame = np.stack([np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1), np.stack([zero, zero, one], -1)], 1)
    K, C = np.zeros((n, 6, 6)), np.zeros((n, 6, 6))
    leaf_k = np.stack([g("kx"), g("ky"), g("kz")], -1)
    leaf_b = np.stack([g("bx"), g("by"), g("bz")], -1)
    elements = [
        (np.stack([zero, sy * g("y1"), sz * g("z1")], -1), frame, leaf_k, leaf_b)
        for sy, sz in ((1, 1), (1, -1), (-1, -1), (-1, 1))
    ]
    r5 = np.stack([g("x5") - g("r_c") * c, g("y5") + g("r_c") * s, g("z5")], -1)
    elements.append(
        (
            r5,
            np.broadcast_to(np.eye(3), (n, 3, 3)),
            np.stack([g("kx5"), g("ky5"), g("kz5")], -1),
            np.stack([g("bx5"), g("by5"), g("bz5")], -1),
        )
    )
    for r, F, k, b in elements:
        J = F @ np.concatenate([np.broadcast_to(np.eye(3), (n, 3, 3)), -skew(r)], 2)  # delta = J q
        Jt = np.swapaxes(J, 1, 2)
        K += Jt @ (k[:, :, None] * J)
        C += Jt @ (b[:, :, None] * J)
    M = np.zeros((n, 6, 6))
    M[:, [0, 1, 2], [0, 1, 2]] = g("M")[:, None]
    M[:, 3, 3], M[:, 4, 4], M[:, 5, 5] = g("Jx1"), g("Jy1"), g("Jz1")
    w = g("omega")
    f = np.zeros((n, 6), dtype=complex)
    F0 = g("m_d") * g("e") * w**2
    f[:, 0], f[:, 1] = -1j * F0 * s, -1j * F0 * c
    X = np.linalg.solve(K - (w**2)[:, None, None] * M + 1j * w[:, None, None] * C, f[:, :, None])[:, :, 0]
    # point displacement d = S q, S = [I, -skew(r)]; q = Re(X e^{iwt}) = a cos + b sin
    S = np.concatenate([np.broadcast_to(np.eye(3), (len(points), 3, 3)), -skew(points)], 2)  # (m, 3, 6)
    a = np.einsum("mij,nj->nmi", S, X.real)
    bb = np.einsum("mij,nj->nmi", S, -X.imag)
    e = np.stack([s, c, zero], -1)[:, None, :]
    ea, eb = (a * e).sum(-1), (bb * e).sum(-1)
    along = np.sqrt(ea**2 + eb**2)

    def major_sq(u, v):
        g11, g22, g12 = (u * u).sum(-1), (v * v).sum(-1), (u * v).sum(-1)
        return 0.5 * (g11 + g22) + np.sqrt(0.25 * (g11 - g22) ** 2 + g12**2)

    tr = np.sqrt(major_sq(a - ea[..., None] * e, bb - eb[..., None] * e)) / along
    el = np.sqrt((np.cross(a, bb) ** 2).sum(-1)) / major_sq(a, bb)
    mean = along.mean(1)
    lam = np.linalg.eigvalsh(
        np.linalg.solve(np.linalg.cholesky(M), np.linalg.solve(np.linalg.cholesky(M), K).swapaxes(1, 2))
    )
    freqs = np.sqrt(np.maximum(lam, 0)) / (2 * np.pi)
    return np.column_stack(
        [mean, (along.max(1) - along.min(1)) / mean, tr.max(1), el.max(1), -mean / along_reference, freqs]
    )


def jit_before(out: OutputModel):
    """The output Function as vsopt compiled it before the cache: CasADi's JIT, on every run."""
    p = ca.SX.sym("p", out.raw.size1_in(0))
    f = ca.Function(
        "sample_outputs_jit",
        [p],
        [out.raw(p)],
        {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O1"], "verbose": False}},
    )
    f(np.ones(out.raw.size1_in(0)))
    return f


def evaluate_before(out: OutputModel, f, P, chunk=8192):
    """OutputModel.evaluate as it was: a mapped CasADi call and a DM -> numpy conversion per chunk."""
    return np.vstack(
        [out._finish(np.array(f.map(len(Q))(Q.T)).T) for Q in (P[s : s + chunk] for s in range(0, len(P), chunk))]
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--designs", type=int, default=25600)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print("before:", load())
    loaded = load_config(ROOT / "configs" / "optimize_amplitude.yaml")
    params = loaded.parameters()
    obj = loaded.config.optimize.objective
    if obj.transverse_weight or obj.ellipticity_weight or obj.spread_weight:
        raise SystemExit("the numpy side writes the objective -along_mean / along_reference only")
    model = build_model(loaded)
    points = surface_points(params, loaded.config.sieve.grid, loaded.config.sieve.points)
    rng = np.random.default_rng(0)
    P = np.tile(params.vector(), (args.designs, 1))
    P[:, [I[k] for k in ("ky", "kz", "ky5", "kz5", "z5", "by", "M")]] *= rng.uniform(0.7, 1.3, (args.designs, 7))
    P[:, I["beta"]] = rng.uniform(0.05, 1.5, args.designs)

    out = OutputModel(model, points, obj)
    t0 = time.perf_counter()
    out.batch_function()
    t_load = time.perf_counter() - t0
    t_vsopt, Y = best_of(lambda: out.evaluate(P), args.repeat)
    t0 = time.perf_counter()
    jit = jit_before(out)
    t_jit = time.perf_counter() - t0
    t_before, Y_before = best_of(lambda: evaluate_before(out, jit, P), args.repeat)
    t_np, Y_np = best_of(lambda: numpy_outputs(P, points, obj.along_reference), args.repeat)

    n = args.designs
    rel = lambda A, B: float(np.max(np.abs(A - B) / np.maximum(np.abs(B), 1e-300)))
    print(f"{n} designs x 11 outputs ({', '.join(out.names)}), best of {args.repeat}:")
    print(
        f"  vsopt ({out.compiled_with}): {t_vsopt * 1e3:7.1f} ms  {n / t_vsopt / 1e3:6.1f}k designs/s "
        f"(loading the compiled Functions: {t_load * 1e3:.0f} ms)"
    )
    print(
        f"  vsopt before the cache (JIT, CasADi map, DM -> numpy): {t_before * 1e3:7.1f} ms  {n / t_before / 1e3:6.1f}k "
        f"designs/s (its JIT compile, on every run: {t_jit * 1e3:.0f} ms)"
    )
    print(f"  vectorized numpy: {t_np * 1e3:7.1f} ms  {n / t_np / 1e3:6.1f}k designs/s")
    print(
        f"  vsopt vs numpy x{t_np / t_vsopt:.2f} ({'at least as fast' if t_vsopt <= t_np else 'SLOWER'}); vs before x{t_before / t_vsopt:.2f}"
    )
    print(
        f"  same outputs (largest relative difference): vsopt vs numpy {rel(Y, Y_np):.1e}, vsopt vs before {rel(Y, Y_before):.1e}"
    )
    print("after:", load())


if __name__ == "__main__":
    main()
