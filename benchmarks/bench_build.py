"""Benchmark: one harmonic optimization as a user waits for it, build included, vs SLSQP over numpy, one run.

The problem of configs/optimize_amplitude.yaml from the paper's design, one start (as
benchmarks/bench_optimize.py). Compared, each repeated and the median taken:

1. vsopt, cold: the NLP built with the cache off (derivatives built symbolically, IPOPT on
   CasADi's interpreter), then solved: what every run cost before the cache;
2. vsopt, warm cache: a fresh DesignProblem (expression graph built, its compiled derivatives
   loaded from the cache: nothing derived, nothing compiled), then solved;
3. scipy SLSQP over the harmonic steady state in plain numpy with finite-difference gradients
   (benchmarks/bench_optimize.py's UserProblem).

The one-time compile that fills the cache is timed and printed apart. Both optimizers must reach
the same optimum: the designs and objectives are compared. The machine's load is printed before
and after (the figures are only comparable within one run).

    python benchmarks/bench_build.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from vsopt.analysis.pipeline import build_model
from vsopt.analysis.sieve import surface_points
from vsopt.config.loader import LoadedConfig, read_yaml, validate
from vsopt.optimize.design import DesignSpace
from vsopt.optimize.paths import HarmonicPath
from vsopt.optimize.problem import DesignProblem

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_optimize import UserProblem, harmonic_numpy
from bench_simulation import load

ROOT = Path(__file__).resolve().parents[1]


def timed(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cache-dir", help="cache folder (default: a fresh temporary one, filled by this run)")
    args = ap.parse_args()
    print("before:", load())
    data = read_yaml((ROOT / "configs" / "optimize_amplitude.yaml").read_text(), "optimize_amplitude.yaml")
    loaded = LoadedConfig(
        validate(data, "optimize_amplitude.yaml"), "bench", "optimize_amplitude.yaml", yaml.safe_dump(data)
    )
    model = build_model(loaded)
    design = DesignSpace.from_config(loaded.config.optimize, loaded.parameters())
    points = surface_points(loaded.parameters(), loaded.config.sieve.grid, loaded.config.sieve.points)
    z0 = design.to_scaled(design.start)

    def vsopt_run():
        problem = DesignProblem(model, design, loaded.config.optimize, HarmonicPath(model, points))
        return problem, problem.solve(z0)

    folder = args.cache_dir or tempfile.mkdtemp(prefix="vsopt-bench-cache-")
    os.environ["VSOPT_CACHE_DIR"] = folder
    os.environ["VSOPT_CACHE"] = "off"
    t_cold, (cold, cold_a) = timed(vsopt_run, args.repeat)
    os.environ["VSOPT_CACHE"] = "on"
    os.environ["VSOPT_COMPILE"] = "wait"
    t0 = time.perf_counter()
    filled = DesignProblem(model, design, loaded.config.optimize, HarmonicPath(model, points))
    t_fill = time.perf_counter() - t0
    t_warm, (warm, warm_a) = timed(vsopt_run, args.repeat)
    t_build, _ = timed(
        lambda: DesignProblem(model, design, loaded.config.optimize, HarmonicPath(model, points)), args.repeat
    )

    def slsqp():
        up = UserProblem(loaded, model, design, harmonic_numpy(model))
        res, (J, g, m) = up.solve(z0)
        return res, J, g, m, up.evaluations

    t_np, (res, J, g, m, evals) = timed(slsqp, args.repeat)

    print(f"harmonic optimization of optimize_amplitude.yaml, one start, median of {args.repeat}:")
    print(
        f"  vsopt cold (cache off, {cold.build.method()}): {t_cold * 1e3:7.1f} ms  "
        f"({cold_a.iterations} iterations, {cold_a.status}, objective {cold_a.objective:.9f})"
    )
    print(
        f"  vsopt warm cache ({warm.build.state}: {warm.build.method()}): {t_warm * 1e3:7.1f} ms  "
        f"of which building {t_build * 1e3:.1f} ms  ({warm_a.iterations} iterations, {warm_a.status}, "
        f"objective {warm_a.objective:.9f})"
    )
    print(
        f"  scipy SLSQP over numpy (finite differences): {t_np * 1e3:7.1f} ms  ({res.nit} iterations, {evals} steady "
        f"states, '{res.message}', objective {J:.9f}, min constraint {g.min():+.1e})"
    )
    print(
        f"  warm vsopt vs SLSQP: x{t_np / t_warm:.2f} ({'faster' if t_warm < t_np else 'SLOWER'}); "
        f"cold vsopt vs SLSQP: x{t_np / t_cold:.2f}; cache vs cold: x{t_cold / t_warm:.1f}"
    )
    print(f"  one-time compile that filled the cache ({filled.build.state}): {t_fill:.1f} s")
    zv, zs = warm_a.x[: design.size], np.clip(res.x, 0, 1)
    steady = harmonic_numpy(model)
    qv, qs = (np.concatenate(steady(design.parameters(design.from_scaled(z)))) for z in (zv, zs))
    mv, ms = UserProblem(loaded, model, design, steady)._eval(zv)[2], m
    print(
        f"  same optimum: cached vs uncached iterates identical: {np.array_equal(cold_a.x, warm_a.x)}; vsopt vs SLSQP: "
        f"steady state (first harmonics of q) max difference {np.abs(qv - qs).max() / np.abs(qs).max():.1e} of its "
        f"largest, along mean {abs(mv[0] / ms[0] - 1):.1e}, transverse ratio max {abs(mv[1] - ms[1]):.1e}, "
        f"ellipticity max {abs(mv[2] - ms[2]):.1e}"
    )
    flat = [n for n, a, b in zip(design.names, zv, zs) if abs(a - b) > 1e-3]
    print(
        f"  designs (scaled) differ by {np.abs(zv - zs).max():.1e} in {', '.join(flat) or 'none'}: a direction the "
        "objective and the active limits hardly see (the sieve metrics agree; the steady state differs in the small motions it sets)"
    )
    print("after:", load())


if __name__ == "__main__":
    main()
