"""Benchmark: configs/studies/beta_sweep.yaml on the local process pool with 1 and 2 workers, one run.

Prints cases per second, the parallel efficiency and the share of the workers' time
spent building models and NLPs (the rest is solving and verifying). Each run starts
from an empty store (no resume) and includes starting the worker processes. The load
average is printed before and after: the speed-up of 2 workers on 2 cores means something
only on an otherwise idle machine (load well under 1 before), which the output says.

    python benchmarks/bench_study.py [--study configs/studies/beta_sweep.yaml]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the shared load line beside it
from bench_simulation import load  # noqa: E402

from vsopt.study.cases import load_study  # noqa: E402
from vsopt.study.executors import ProcessPool  # noqa: E402
from vsopt.study.runner import run_study  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--study", default=str(ROOT / "configs" / "studies" / "beta_sweep.yaml"))
    args = ap.parse_args()
    ls = load_study(args.study)
    before = os.getloadavg()[0]
    print("before:", load())
    rates = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp, ProcessPool(workers) as pool:
            t0 = time.perf_counter()
            run = run_study(ls, pool, Path(tmp))
            wall = time.perf_counter() - t0
        worker_s = sum(r["seconds"] or 0 for r in run.rows)
        build_s = sum(r["build_seconds"] or 0 for r in run.rows)
        rates[workers] = len(run.rows) / wall
        print(
            f"{workers} worker(s): {len(run.rows)} cases ({len(run.failed)} failed) in {wall:.1f} s = {rates[workers]:.3f} cases/s; "
            f"building {build_s:.1f} s of {worker_s:.1f} s worker time ({100 * build_s / worker_s:.0f} %)"
        )
    print(
        f"speed-up 2 vs 1 worker: x{rates[2] / rates[1]:.2f}, parallel efficiency {100 * rates[2] / (2 * rates[1]):.0f} %"
    )
    print("after:", load())
    if before > 0.5 or os.getloadavg()[0] > 2.5:
        print("the machine was busy (load above 0.5 before, or above 2.5 after two workers): rerun on an idle one")


if __name__ == "__main__":
    main()
