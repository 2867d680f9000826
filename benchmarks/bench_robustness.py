"""Benchmark: how often the optimizer converges on varied design problems (single start).

Problems are drawn, seeded, from configs/optimize.yaml: a random non-empty subset of its
six variables (the others fixed at a random value in their range), each variable's bounds
shrunk (to 30-100 % of the range, in log scale for the stiffnesses) and shifted inside the original range, beta fixed at a random angle in
0-90 deg when it is not a variable, M x U(0.8, 1.2), omega x U(0.85, 1.15); harmonic path,
the config's start clipped to the bounds, ``multistart: 0``. Two columns: the single IPOPT
solve from the config's start (what the formulation does alone), and the optimizer's result
(``DesignProblem.run``, which tries more seeded starts before it calls a case infeasible,
``optimize.solver.confirm_infeasible``). Outcomes:

* converged - IPOPT succeeded and the design passes the checks below;
* wrong - IPOPT succeeded but the eigen-analysis puts a mode inside the band, or the
  re-simulated design (the analysis pipeline: cvodes, first harmonic fitted on the steady
  window) breaks a sieve or angle limit by more than the config's verification tolerance;
* reported infeasible - IPOPT reported local infeasibility (optimizer: from every start); a
  verdict counts as *confirmed* only if the optimizer found no design either and a separate
  multi-start of ``--confirm`` starts (another seed) finds none;
* iteration limit - Maximum_Iterations_Exceeded;
* other failure - any other IPOPT status.

    python benchmarks/bench_robustness.py [--problems 40] [--seed 0] [--confirm 20]

Prints a markdown table and the machine's load average.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
import yaml

from vsopt.analysis.pipeline import model_variant, run_analysis
from vsopt.analysis.sieve import surface_points
from vsopt.config.loader import LoadedConfig, validate
from vsopt.model.parameters import PARAMETER_UNITS
from vsopt.optimize.design import DesignSpace
from vsopt.optimize.export import optimized_config
from vsopt.optimize.run import problem_for, written_margin_check
from vsopt.workspace import Workspace

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "configs" / "optimize_amplitude.yaml"
#: Variables whose bounds are shrunk and shifted in log scale (positive, spanning 16x).
LOG_SCALE = ("ky", "kz", "ky5", "kz5")
OUTCOMES = ("converged", "infeasible", "iteration limit", "other failure", "wrong")


def draw_problem(base: dict, si_bounds: dict, rng: np.random.Generator, index: int) -> LoadedConfig:
    """One varied problem (see the module docstring) as a validated config."""
    data = yaml.safe_load(yaml.safe_dump(base))
    names = list(si_bounds)
    chosen = [n for n in names if rng.random() < 0.5] or [names[rng.integers(len(names))]]
    variables = {}
    for n in chosen:
        lo, hi = si_bounds[n]
        log = n in LOG_SCALE
        a, b = (np.log(lo), np.log(hi)) if log else (lo, hi)
        width = rng.uniform(0.3, 1.0) * (b - a)
        new_lo = a + rng.uniform(0.0, 1.0) * (b - a - width)
        lo_n, hi_n = (np.exp(new_lo), np.exp(new_lo + width)) if log else (new_lo, new_lo + width)
        variables[n] = {
            "lower": f"{float(lo_n)!r} {PARAMETER_UNITS[n]}",
            "upper": f"{float(hi_n)!r} {PARAMETER_UNITS[n]}",
        }
    params = data["parameters"]
    for n in names:  # the variables left out are fixed at a random value in their range
        if n not in chosen and n != "beta":
            lo, hi = si_bounds[n]
            v = np.exp(rng.uniform(np.log(lo), np.log(hi))) if n in LOG_SCALE else rng.uniform(lo, hi)
            params[n] = f"{float(v)!r} {PARAMETER_UNITS[n]}"
    params["beta"] = f"{float(rng.uniform(0.0, 90.0))!r} deg"  # the start (clipped) when beta is a variable
    params["M"] = f"{float(67.1 * rng.uniform(0.8, 1.2))!r} kg"
    data["drive"]["omega"] = f"{float(104.72 * rng.uniform(0.85, 1.15))!r} rad/s"
    opt = data["optimize"]
    opt["variables"] = variables
    opt["path"] = "harmonic"
    opt["solver"] = {**opt["solver"], "multistart": 0}
    data["name"] = f"robustness_{index:03d}"
    text = yaml.safe_dump(data, sort_keys=False)
    return LoadedConfig(
        config=validate(yaml.safe_load(text), data["name"]), name=data["name"], source=data["name"], text=text
    )


def limits_broken(loaded: LoadedConfig, solution, model) -> list[str]:
    """Limits the converged design breaks by eigen-analysis or re-simulation (empty: none)."""
    opt = loaded.config.optimize
    lim, tol = opt.limits, opt.verification
    sim = run_analysis(optimized_config(loaded, solution.design_dict(), solution.parameters()), model=model)
    agg, amp = sim.sieve.aggregates, sim.steady_amplitude
    out = []
    if (
        lim.frequency_margin is not None
        and not written_margin_check(solution, sim, lim.frequency_margin, model)["passed"]
    ):
        out.append("frequency_margin")
    for key, limit in (
        ("transverse_ratio_max", lim.transverse_ratio),
        ("ellipticity_max", lim.ellipticity),
        ("along_spread", lim.along_spread),
    ):
        if limit is not None and agg[key] > limit + tol.ratio_atol:
            out.append(key)
    if lim.max_angle is not None and max(amp["psi"], amp["theta"], amp["phi"]) > lim.max_angle * (1 + tol.along_rtol):
        out.append("max_angle")
    return out


def classify(loaded: LoadedConfig, ws: Workspace, confirm: int) -> dict:
    """The single IPOPT solve from the config's start ("raw") and the optimizer's result with ``multistart: 0``
    (DesignProblem.run: where it tries more starts before calling a case infeasible, they count)."""
    cfg = loaded.config
    opt = cfg.optimize
    params = loaded.parameters()
    model = ws.model(model_variant(loaded))
    design = DesignSpace.from_config(opt, params)
    points = surface_points(params, cfg.sieve.grid, cfg.sieve.points)
    problem = problem_for(ws, model, design, opt, "harmonic", points, warm=False)
    raw = problem.solve(problem.start(design), case=design)
    sol = problem.run(design, opt.solver)
    row = {
        "variables": "+".join(design.names),
        "status": raw.status,
        "iterations": raw.iterations,
        "seconds": raw.seconds,
        "objective": raw.objective,
        "starts": len(sol.attempts),
        "optimizer_objective": sol.best.objective,
        "optimizer_seconds": sum(a.seconds for a in sol.attempts),
    }
    if sol.success:
        broken = limits_broken(loaded, sol, model)
        row["optimizer"] = "wrong" if broken else "converged"
        row["broken"] = broken
    elif sol.infeasible:
        row["optimizer"] = "infeasible"
        starts = design.samples(confirm, seed=12345)  # independent of the optimizer's own seeded starts
        found = [a for a in (problem.solve(z, case=design) for z in starts) if a.success]
        row["feasible_found"] = len(found)
    else:
        row["optimizer"] = "iteration limit" if sol.best.status == "Maximum_Iterations_Exceeded" else "other failure"
    if raw.success:
        row["outcome"] = row["optimizer"]  # the same solve: the optimizer's first start
    elif raw.infeasible:
        row["outcome"] = "infeasible"
    else:
        row["outcome"] = "iteration limit" if raw.status == "Maximum_Iterations_Exceeded" else "other failure"
    # an infeasible verdict stands if neither the optimizer's starts nor the independent ones found a design
    row["confirmed"] = row["optimizer"] == "infeasible" and not row["feasible_found"]
    return row


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--confirm", type=int, default=20, help="starts of the multi-start that confirms an infeasible case"
    )
    ap.add_argument("--verbose", action="store_true")
    ap.add_argument("--json", type=Path, help="also write every problem's row to this file")
    args = ap.parse_args(argv)

    base = yaml.safe_load(BASE.read_text())
    from vsopt.config.loader import load_config

    nominal = load_config(BASE).config.optimize.variables
    si_bounds = {n: (v.lower, v.upper) for n, v in nominal.items()}
    ws = Workspace()
    rows = []
    t0 = time.perf_counter()
    for i in range(args.problems):
        rng = np.random.default_rng([args.seed, i])
        loaded = draw_problem(base, si_bounds, rng, i)
        row = classify(loaded, ws, args.confirm)
        rows.append(row)
        if args.verbose:
            print(i, row, flush=True)
    wall = time.perf_counter() - t0

    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    print(
        f"{args.problems} problems (seed {args.seed}), harmonic path, multistart 0; {wall:.1f} s "
        f"(NLP builds {ws.build_seconds:.1f} s)\n"
    )
    print("| outcome | single IPOPT solve from the config's start | optimizer (`multistart: 0`) |")
    print("|---|---|---|")
    for k in OUTCOMES:
        cells = []
        for col in ("outcome", "optimizer"):
            n = sum(r[col] == k for r in rows)
            if k == "infeasible" and n:
                ok = sum(r["confirmed"] for r in rows if r[col] == k)
                cells.append(f"{n} ({ok} confirmed by {args.confirm} other starts)")
            else:
                cells.append(str(n))
        print(f"| {'reported infeasible' if k == 'infeasible' else k} | {cells[0]} | {cells[1]} |")
    iters = sorted(r["iterations"] for r in rows if r["outcome"] == "converged")
    if iters:
        print(
            f"\nSingle solves that converged: IPOPT iterations median {int(np.median(iters))}, max {iters[-1]}; "
            f"all {len(rows)} single solves: {sum(r['iterations'] for r in rows)} iterations, "
            f"{sum(r['seconds'] for r in rows):.1f} s. Optimizer: {sum(r['starts'] for r in rows)} starts, "
            f"{sum(r['optimizer_seconds'] for r in rows):.1f} s."
        )
    for i, r in enumerate(rows):
        if r["optimizer"] != "converged" and not r["confirmed"]:
            found = (
                f" feasible designs found by the other starts: {r['feasible_found']}" if "feasible_found" in r else ""
            )
            print(
                f"- problem {i} ({r['variables']}): optimizer {r['optimizer']}, single solve {r['status']} "
                f"{r.get('broken', '')}{found}"
            )
    print(f"\nload average: {' '.join(f'{x:.2f}' for x in os.getloadavg())} ({os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
