"""One case, run in a worker process: validate, analyse or optimize, return a plain outcome.

Each worker process keeps one :class:`~vsopt.workspace.Workspace` (built models and
NLPs) for all the cases it runs: a per-process memo, created on first use.
"""

from __future__ import annotations

import functools
import os
import time
import traceback

import numpy as np

from ..analysis.foundation import isolation_ratios
from ..analysis.modal import resonance_margin
from ..config.loader import LoadedConfig, read_yaml, validate
from ..errors import VsoptError
from ..optimize.passage import QUANTITIES
from ..report.writing import to_jsonable
from ..workspace import Workspace


@functools.lru_cache(maxsize=1)
def workspace() -> Workspace:
    """This process's workspace (one per worker process)."""
    return Workspace()


def _analysis_metrics(result) -> dict:
    amp, sieve = result.steady()  # simulated with a forced: section, else harmonic
    f = result.modal.natural_frequencies_hz
    out = {
        **sieve.as_dict(),
        "natural_frequencies_hz": list(f),
        "nearest_mode_relative": resonance_margin(f, result.params.omega / (2 * np.pi))["relative"],
    }
    out["steady_amplitude"] = amp
    out.update(_life_metrics(result))
    return out


def _life_metrics(result, passage: dict | None = None) -> dict:
    """The machine-life figures a study trades (vsopt.study.pareto.CRITERIA): the harmonic force on the foundation,
    transmissibility and isolation ratio at the drive and, when the optimization verified passage limits, their
    fine-sweep envelopes (the sweep is not repeated for cases without them: ~1 s each)."""
    iso = isolation_ratios(result.modal.natural_frequencies_hz, result.params.omega / (2 * np.pi))
    out = {
        "foundation_force_N": result.foundation.resultant,
        "transmissibility": result.foundation.transmissibility,
        "isolation_ratio_min": min(iso.values()) if iso else None,
    }
    for q, v in (passage or {}).items():
        out[f"{q}_{QUANTITIES[q]}"] = v["fine_sweep"]["value"]
    return out


def _solver(r) -> dict:
    return {k: {kk: v for kk, v in s.solver_summary().items() if kk != "starts"} for k, s in r.solutions.items()}


def _optimization_outcome(r) -> tuple[str, str | None, dict]:
    """(status, error, result) of an optimization: ok, infeasible (a result, issue 9) or failed (flagged)."""
    if r.infeasible:
        sol = r.final
        result = {
            "closest_design": sol.design_dict(),
            "limits": sol.misses,
            "missed": {k: m["excess"] for k, m in sol.misses.items() if m["missed"]},
            "starts": len(sol.attempts),
            "solver": _solver(r),
        }
        return "infeasible", None, result
    metrics = _analysis_metrics(r.optimized)
    metrics.update(_life_metrics(r.optimized, r.verification.get("passage")))
    metrics.update(objective=r.final.best.objective, verified=r.verified)
    result = {
        "metrics": metrics,
        "predicted": r.final.metrics,
        "design": r.final.design_dict(),
        "active": dict(zip(r.design.names, r.final.active)),
        "solver": _solver(r),
        "verification_differences": r.verification["differences"],
    }
    error = "the optimum failed its verification by simulation"
    if r.final.throw:
        result["material"] = _material_outcome(r)
        t = r.verification.get("transport")
        if t is not None and not t["passed"]:
            error = f"the optimum failed its verification by the particle simulation (b): {t['verdict']}"
    return ("ok", None, result) if r.verified else ("failed", error, result)


def _material_outcome(r) -> dict:
    """The material's figures of an optimum: the NLP's (throw solution (a)) and the particle simulation's (b)."""
    th = r.final.throw
    out = {"throw_index_min": float(th["throw_index"].min()), "throw_index_max": float(th["throw_index"].max())}
    t = r.verification.get("transport")
    if t is not None:
        speeds_b = np.array([p["speed_b"] for p in t["per_point"]])
        out.update(
            transport_mean=th["mean"],
            transport_spread=th["spread"],
            transport_mean_speed_b=float(speeds_b.mean()),
            transport_spread_b=float((speeds_b.max() - speeds_b.min()) / speeds_b.mean())
            if th["spread"] is not None
            else None,
            transport_rel_max=t["transport_rel_max"],
            flight_rel_max=t["flight_rel_max"],
            transport_verified=t["passed"],
            verdict=t["verdict"],
            methods={
                "transport_mean": "throw solution",
                "transport_spread": "throw solution",
                "transport_mean_speed_b": "particle simulation",
                "transport_spread_b": "particle simulation",
            },
        )
    return out


def run_case(payload: dict) -> dict:
    """Run one case; never raises. ``payload``: id, mode, text (the case's config YAML), baseline."""
    from ..analysis.pipeline import model_variant, run_analysis
    from ..optimize.run import run_optimization

    t0 = time.perf_counter()
    ws = workspace()
    built0 = ws.build_seconds
    out = {"id": payload["id"], "worker": os.getpid()}
    try:
        source = f"case {payload['id']}"
        loaded = LoadedConfig(
            validate(read_yaml(payload["text"], source), source), payload["id"], source, payload["text"]
        )
        if payload["mode"] == "optimize":
            r = run_optimization(loaded, workspace=ws, baseline=payload.get("baseline", False))
            status, error, result = _optimization_outcome(r)
        else:
            model = ws.model(model_variant(loaded))
            result = {"metrics": _analysis_metrics(run_analysis(loaded, model=model))}
            status, error = "ok", None
    except VsoptError as exc:
        status, error, result = "failed", str(exc), None
    except Exception as exc:  # noqa: BLE001 - one case's bug must not stop the study; recorded with its trace
        status, result = "failed", None
        error = f"internal error: {exc!r}\n{traceback.format_exc(limit=5)}"
    out.update(
        status=status,
        error=error,
        result=to_jsonable(result),
        seconds=time.perf_counter() - t0,
        build_seconds=ws.build_seconds - built0,
    )
    return out
