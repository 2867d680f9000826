"""Benchmark: whole commands as a user waits for them, beside the computation alone and `vsopt --help`.

Each command runs as its own process, several times (median wall time):

* ``vsopt run configs/baseline.yaml``, ``vsopt run configs/optimize.yaml``,
  ``vsopt sensitivity configs/optimize.yaml``, each into a fresh temporary folder;
* the analysis-only yardstick of each: a process that imports what the command needs and computes the
  same thing (``run_analysis`` / ``run_optimization`` / ``run_sensitivity``), writing nothing;
* ``vsopt --help``.

Then one instrumented process per command prints where the time goes: imports, computation, and the
writing of the results folder split into the static figures (png), the interactive page (html) and the
rest (summary, arrays, report.md), each written alone into its own folder (the figures' CPU time too, summed
over the drawing processes: what the load sways least); for the baseline, its figures drawn one after another
(each figure's wall and CPU time) against the same drawn in parallel (vsopt.report.parallel). The aims of
issue 15 are printed beside the times, and the load average before and after: on a busy machine (load near
or above the core count) every time here is inflated; rerun it on an idle one.

    python benchmarks/bench_cli.py [--quick] [--runs N] [--only baseline,optimize,sensitivity] [--root CHECKOUT]

``--root`` times another checkout of vsopt (its code and configs; e.g. the main branch, for a before and
after): every process runs in that folder, so its vsopt is the one imported.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: The checkout timed by default (its configs, and its vsopt: processes start in it).
ROOT = Path(__file__).resolve().parents[1]

#: The commands timed: name -> (vsopt arguments, config, aim for the whole command in s).
COMMANDS = {
    "baseline": (["run", "configs/baseline.yaml"], "configs/baseline.yaml", 2.0),
    "optimize": (["run", "configs/optimize.yaml"], "configs/optimize.yaml", 4.0),
    "sensitivity": (["sensitivity", "configs/optimize.yaml"], "configs/optimize.yaml", 6.0),
}
#: Aim of the baseline run against its computation alone, and of `vsopt --help` (s).
RATIO_AIM = 1.5
HELP_AIM = 0.1

#: The yardstick: the command's own imports and computation in one process, nothing written.
COMPUTE_ONLY = {
    "baseline": "from vsopt.config import load_config\nfrom vsopt.analysis.pipeline import run_analysis\n"
    "run_analysis(load_config({config!r}))",
    "optimize": "from vsopt.config import load_config\nfrom vsopt.optimize.run import run_optimization\n"
    "run_optimization(load_config({config!r}))",
    "sensitivity": "from vsopt.config import load_config\nfrom vsopt.sensitivity.run import run_sensitivity\n"
    "run_sensitivity(load_config({config!r}))",
}


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"{one:.2f} {five:.2f} {fifteen:.2f} (1, 5, 15 min) on {os.cpu_count()} cores"


def wall(argv: list[str], root: Path) -> float:
    """Wall time of one process started in ``root`` (its output discarded); a failed process stops the benchmark."""
    t0 = time.perf_counter()
    done = subprocess.run(argv, cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, check=False)
    seconds = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"bench_cli: {' '.join(argv)} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    return seconds


def median_wall(make_argv, runs: int, root: Path) -> tuple[float, list[float]]:
    times = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as tmp:
            times.append(wall(make_argv(Path(tmp)), root))
    return statistics.median(times), times


def phases(name: str, root: Path) -> dict:
    """Where one process of the command spends its time (run in a child: imports counted from a cold start)."""
    code = (
        f"import sys; sys.path.append({str(Path(__file__).resolve().parent)!r}); import bench_cli; "
        f"bench_cli.instrumented({name!r})"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f"bench_cli: the instrumented {name} run failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def cpu() -> float:
    """CPU seconds of this process and its ended children (the forked drawing processes): what the machine's
    load sways least."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def instrumented(name: str) -> None:
    """One instrumented run of command ``name``; prints its phases (s) as the last line, JSON."""
    t = {}
    t0 = time.perf_counter()
    from vsopt.cli import main  # noqa: F401  (what the entry point imports)
    from vsopt.config import load_config

    if name == "baseline":
        from vsopt.analysis.pipeline import run_analysis
        from vsopt.report import write_analysis

        compute, write = run_analysis, write_analysis
    elif name == "optimize":
        from vsopt.optimize.run import run_optimization
        from vsopt.report.optimization import write_optimization

        compute, write = run_optimization, write_optimization
    else:
        from vsopt.sensitivity.report import write_sensitivity
        from vsopt.sensitivity.run import run_sensitivity

        compute, write = run_sensitivity, None
    t["imports"] = time.perf_counter() - t0
    loaded = load_config(COMMANDS[name][1])
    t1 = time.perf_counter()
    result = compute(loaded)
    t["compute"] = time.perf_counter() - t1
    if name == "sensitivity":
        t.update({f"  {k}": v for k, v in result.seconds.items()})
    with tempfile.TemporaryDirectory() as tmp:
        if write is None:  # the sensitivity report has no switch for its figures: timed whole
            t2, c2 = time.perf_counter(), cpu()
            write_sensitivity(result, Path(tmp) / "all")
            t["report (figures, html, writing)"] = time.perf_counter() - t2
            t["  its CPU, every drawing process"] = cpu() - c2
        else:
            used = {}
            for label, kinds in (
                ("writing (summary, arrays, report.md)", ()),
                ("figures (png)", ("png",)),
                ("html", ("html",)),
            ):
                t2, c2 = time.perf_counter(), cpu()
                write(result, Path(tmp) / label.split()[0], figures=kinds)
                t[label] = time.perf_counter() - t2
                used[label] = cpu() - c2
            t["figures (png)"] -= t["writing (summary, arrays, report.md)"]
            t["  the figures' CPU, every drawing process"] = (
                used["figures (png)"] - used["writing (summary, arrays, report.md)"]
            )
            t["html"] -= t["writing (summary, arrays, report.md)"]
            if name == "baseline" and importlib.util.find_spec("vsopt.report.parallel"):
                # the alternative: the same figures drawn one after another, in this process
                from vsopt.report.figures import analysis_figure_jobs
                from vsopt.report.parallel import render, worker_count

                jobs = analysis_figure_jobs(result, Path(tmp))
                t2 = time.perf_counter()
                for key, job in jobs.items():  # each figure's wall and CPU time (CPU: less swayed by the load)
                    w, c = time.perf_counter(), time.process_time()
                    job()
                    t[f"    {key} (wall; cpu {time.process_time() - c:.2f} s)"] = time.perf_counter() - w
                t["  the same figures one after another"] = time.perf_counter() - t2
                t2 = time.perf_counter()
                render(jobs)
                t[f"  the same figures in {worker_count(len(jobs))} processes"] = time.perf_counter() - t2
    print(json.dumps(t))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="runs of each process (median; default 5)")
    ap.add_argument("--quick", action="store_true", help="2 runs each")
    ap.add_argument("--only", default=",".join(COMMANDS), help="commands to time (comma-separated)")
    ap.add_argument("--root", help="the vsopt checkout to time (default: this one)")
    args = ap.parse_args()
    root = Path(args.root).resolve() if args.root else ROOT
    runs = 2 if args.quick else args.runs
    names = [n for n in args.only.split(",") if n]
    vsopt = [sys.executable, "-m", "vsopt"]
    print(f"load average before: {load()}")
    print(f"python {sys.version.split()[0]}, {runs} runs each (median); timing {root}\n")
    help_s, help_all = median_wall(lambda _tmp: vsopt + ["--help"], max(runs, 5), root)
    print(f"vsopt --help: {help_s:.3f} s (aim {HELP_AIM} s; runs {', '.join(f'{x:.3f}' for x in help_all)})")
    results = {}
    for name in names:
        argv, config, aim = COMMANDS[name]
        cmd_s, cmd_all = median_wall(
            lambda tmp, argv=argv: vsopt + ["-q"] + argv + ["-o", str(tmp / "out")], runs, root
        )
        code = COMPUTE_ONLY[name].format(config=config)
        alone_s, alone_all = median_wall(lambda _tmp, code=code: [sys.executable, "-c", code], runs, root)
        results[name] = (cmd_s, alone_s)
        print(
            f"\nvsopt {' '.join(argv)}: {cmd_s:.2f} s (aim {aim:g} s: {'met' if cmd_s <= aim else 'not met'}; "
            f"runs {', '.join(f'{x:.2f}' for x in cmd_all)})"
        )
        ratio_note = (
            f"; aim {RATIO_AIM}x: {'met' if cmd_s <= RATIO_AIM * alone_s else 'not met'}" if name == "baseline" else ""
        )
        print(
            f"  computation alone (imports + compute, nothing written): {alone_s:.2f} s; "
            f"the command takes x{cmd_s / alone_s:.2f} of it{ratio_note} (runs {', '.join(f'{x:.2f}' for x in alone_all)})"
        )
        print("  breakdown (one instrumented process):")
        for phase, seconds in phases(name, root).items():
            print(f"    {phase:<44} {seconds:7.2f} s")
    print(f"\nload average after: {load()}")


if __name__ == "__main__":
    main()
