"""Benchmark: the optimization of configs/optimize.yaml with its passage limits against the same problem without.

The passage limits by each NLP method (``optimize.limits.passage_method``: resonance, the default, and grid)
and without them, in one run; the ratios are against "without" (what a user would pick who left the limits out).

Both on the harmonic path with the config's multi-start (its start and 4 samples; the config's own start
ends infeasible in both problems, the samples converge), in one run: the NLP build once each, the
multi-start best of ``--repeat``. The aim (issue 12): with the passage bound at most 2x slower.

    python benchmarks/bench_passage.py [--repeat 1]
"""

from __future__ import annotations

import argparse
import copy
import os
import tempfile
import time
from pathlib import Path

import yaml

from vsopt.analysis.pipeline import build_model
from vsopt.analysis.sieve import surface_points
from vsopt.config.loader import load_config
from vsopt.optimize.design import DesignSpace
from vsopt.optimize.passage import fine_sweep
from vsopt.optimize.paths import HarmonicPath
from vsopt.optimize.problem import DesignProblem

ROOT = Path(__file__).resolve().parents[1]


def problem_of(data: dict, folder: Path, name: str):
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump({**data, "name": name}))
    loaded = load_config(path)
    params = loaded.parameters()
    model = build_model(loaded)
    design = DesignSpace.from_config(loaded.config.optimize, params)
    points = surface_points(params, loaded.config.sieve.grid, loaded.config.sieve.points)
    t = time.perf_counter()
    problem = DesignProblem(model, design, loaded.config.optimize, HarmonicPath(model, points))
    return problem, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())} ({os.cpu_count()} cores)")
    data = yaml.safe_load((ROOT / "configs" / "optimize.yaml").read_text())
    data["optimize"]["path"] = "harmonic"
    without = copy.deepcopy(data)
    without["optimize"]["limits"].update(passage_force=None, passage_amplitude=None)
    grid = copy.deepcopy(data)
    data["optimize"]["limits"]["passage_method"] = "resonance"
    grid["optimize"]["limits"]["passage_method"] = "grid"
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, d in (("passage, resonance method", data), ("passage, grid method", grid), ("without", without)):
            problem, build = problem_of(d, Path(tmp), "bench_passage")
            best, cpu = float("inf"), float("inf")
            for _ in range(args.repeat):
                t, c = time.perf_counter(), time.process_time()
                sol = problem.run()
                best, cpu = min(best, time.perf_counter() - t), min(cpu, time.process_time() - c)
            iters = sum(x.iterations for x in sol.attempts)
            rows.append((label, build, best, sol.best, iters, len(sol.attempts), cpu, sol, problem.nlp.x.numel()))
            if label != "without":
                nlp = {q: sol.passage[q]["value"] for q in sol.passage}
                sweep = {q: fine_sweep(problem.model, sol.parameters(), q)["value"] for q in sol.passage}
                print(
                    f"  {label}: NLP bound / fine sweep - 1 at the optimum: "
                    + ", ".join(f"{q} {nlp[q] / sweep[q] - 1:.2e} ({nlp[q]:.6g} vs {sweep[q]:.6g})" for q in nlp)
                )
                print(f"  {label}: design {sol.design_dict()}")
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(
        f"{'':26s} {'build':>9s} {'solve':>9s} {'solve CPU':>10s} {'build+solve':>12s} {'iterations':>10s} {'unknowns':>9s}"
        "  starts, best status, objective"
    )
    for label, build, solve, a, iters, n, cpu, _sol, nx in rows:
        print(
            f"{label:26s} {build:8.2f}s {solve:8.2f}s {cpu:9.2f}s {build + solve:11.2f}s {iters:10d} {nx:9d}  "
            f"{n}, {a.status}, {a.objective:.7f}"
        )
    for label, *_, sol, _nx in rows:
        print(
            f"  {label}: per start (status, iterations, side choices, wall s): "
            + "; ".join(f"{x.status}, {x.iterations}, {x.side_choices}, {x.seconds:.1f}" for x in sol.attempts)
        )
    _, b0, s0, _, i0, _, c0, *_ = rows[-1]
    for label, b1, s1, _, i1, _, c1, *_ in rows[:-1]:
        print(
            f"ratio {label} / without: solve {s1 / s0:.2f}x (CPU {c1 / c0:.2f}x), build+solve "
            f"{(b1 + s1) / (b0 + s0):.2f}x (aim: at most 2x); iterations {i1 / i0:.2f}x, "
            f"CPU per iteration {(c1 / i1) / (c0 / i0):.2f}x"
        )


if __name__ == "__main__":
    main()
