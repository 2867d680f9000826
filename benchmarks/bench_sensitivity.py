"""Benchmark: the global analysis's model evaluations, vectorized vs a per-sample Python loop, one run.

The Sobol' sample of `vsopt sensitivity configs/optimize.yaml` (N = 1024 base samples over
the 23 non-zero parameters: 25,600 evaluations of the steady sieve metrics, the objective and
the six natural frequencies). Compared:

1. vsopt: one mapped call of the compiled (CasADi JIT) output Function + batched eigen-solves;
2. a per-sample loop over the same model Function (CasADi's interpreter, as built);
3. a per-sample loop over the compiled Function (the loop's overhead alone);
4. a per-sample loop over vsopt's one-design API (harmonic_response + sieve_from_harmonic +
   modal_analysis), timed on 500 samples and scaled.

All give the same numbers (checked).

    python benchmarks/bench_sensitivity.py
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from vsopt.analysis.harmonic import build_harmonic_function, harmonic_response
from vsopt.analysis.modal import modal_analysis
from vsopt.analysis.pipeline import build_model
from vsopt.analysis.sieve import sieve_from_harmonic, surface_points
from vsopt.config import load_config
from vsopt.config.schema import SensitivitySettings
from vsopt.model.parameters import Parameters
from vsopt.sensitivity.outputs import OutputModel
from vsopt.sensitivity.variance import parameter_ranges

ROOT = Path(__file__).resolve().parents[1]


def main():
    from SALib.sample import sobol as sobol_sample

    loaded = load_config(ROOT / "configs" / "optimize_amplitude.yaml")
    params = loaded.parameters()
    model = build_model(loaded)
    points = surface_points(params, (5, 5))
    out = OutputModel(model, points, loaded.config.optimize.objective)
    s = SensitivitySettings()
    ranges = parameter_ranges(s, params)
    X = sobol_sample.sample(ranges.problem(), s.samples, calc_second_order=False, seed=0)
    P = ranges.full(X, params)
    n = len(P)

    t0 = time.perf_counter()
    out.batch_function()
    t_jit = time.perf_counter() - t0
    t0 = time.perf_counter()
    Y = out.evaluate(P)
    t_vec = time.perf_counter() - t0
    t0 = time.perf_counter()
    Y_vm = out.evaluate_loop(P)
    t_loop = time.perf_counter() - t0
    t0 = time.perf_counter()
    Y_jit = out.evaluate_loop(P, out.batch_function())
    t_loop_jit = time.perf_counter() - t0

    m = 500
    hf = build_harmonic_function(model)
    t0 = time.perf_counter()
    api = []
    for p in P[:m]:
        prm = Parameters.from_vector(p)
        g = sieve_from_harmonic(model, harmonic_response(hf, prm), prm, points).aggregates
        api.append(
            [
                g["along_mean"],
                g["along_spread"],
                g["transverse_ratio_max"],
                g["ellipticity_max"],
                *modal_analysis(model, prm).natural_frequencies_hz,
            ]
        )
    t_api = (time.perf_counter() - t0) * n / m
    api = np.array(api)
    cols = [0, 1, 2, 3, *range(5, 11)]
    print(
        f"{n} evaluations ({len(ranges.names)} parameters, Sobol' N = {s.samples}); outputs agree: "
        f"loop {np.abs(Y_vm - Y).max():.1e}, compiled loop {np.abs(Y_jit - Y).max():.1e}, "
        f"API {np.max(np.abs(api - Y[:m, cols]) / np.abs(Y[:m, cols])):.1e} (relative)"
    )
    print(
        f"vsopt vectorized (compiled, mapped, batched eigen): {t_vec:.3f} s  ({1e6 * t_vec / n:.1f} us/sample; "
        f"JIT compile once {t_jit:.2f} s, evaluated by {out.compiled_with})"
    )
    print(f"per-sample loop, same Function (interpreted):       {t_loop:.3f} s  x{t_loop / t_vec:.1f}")
    print(f"per-sample loop, same Function (compiled):          {t_loop_jit:.3f} s  x{t_loop_jit / t_vec:.1f}")
    print(f"per-sample loop over the one-design API (scaled):   {t_api:.1f} s  x{t_api / t_vec:.0f}")
    print(
        f"vectorized incl. the JIT compile: {t_vec + t_jit:.2f} s, x{t_loop / (t_vec + t_jit):.1f} vs the interpreted loop"
    )


if __name__ == "__main__":
    main()
