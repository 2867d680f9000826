"""`vsopt run` for a config with an optimize: section: solve, refine, verify."""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..analysis.display import rows_html, rows_text
from ..analysis.modal import modal_analysis
from ..analysis.pipeline import AnalysisResult, integrator_settings, model_variant, run_analysis
from ..analysis.sieve import surface_points
from ..analysis.transient import run_transient
from ..config.loader import LoadedConfig
from ..config.schema import TransientSettings
from ..config.units import WRITTEN_DIGITS
from ..errors import OptimizationError
from ..model.separator import SeparatorModel
from ..workspace import Workspace, structure_key
from .design import DesignSpace
from .display import optimization_rows
from .export import optimized_config
from .limits import METHOD, missed
from .material_check import verify_transport
from .passage import QUANTITIES, fine_sweep
from .paths import HarmonicPath, PeriodicPath, make_transcription
from .problem import DesignProblem, Solution
from .springs import needs_springs

Progress = Callable[[str], None]

#: An eigen-analysis of the optimum may put a frequency this far (relative) inside the band: IPOPT holds a
#: mode's bound to its tolerance on the scaled eigenvalue (1e-8), far below this. The written design
#: (optimized.yaml, 6 significant digits) may move a frequency further: its bound is added (written_margin_check).
MARGIN_RTOL = 1e-6
#: The analysis' stress may exceed a spring limit by this (relative): an active inequality is met to IPOPT's
#: complementarity (tol 1e-8 on the scaled constraint, ~1e-6 relative; NOTES-optim); after a periodic
#: refinement the orbit's first harmonic and the harmonic solution the analysis uses differ by ~7e-10 relative
#: (measured on optimize_amplitude.yaml with a 60 MPa limit).
STRESS_RTOL = 1e-5


@dataclass(frozen=True)
class OptimizationResult:
    """An optimization's outcome: ``status`` "optimal" (converged; verified or flagged) or
    "infeasible" (every start, at least ``optimize.solver.confirm_infeasible``, was infeasible; ``final``
    is then the closest design found and ``final.misses`` the limits it misses; nothing is verified)."""

    loaded: LoadedConfig
    design: DesignSpace
    baseline: AnalysisResult | None  # None when skipped (studies)
    solutions: dict  # path name -> Solution, in solve order
    final: Solution
    optimized_loaded: LoadedConfig | None  # None when infeasible
    optimized: AnalysisResult | None  # the re-simulated optimum (verification); None when infeasible
    verification: dict | None
    seconds: dict  # stage -> wall time
    status: str = "optimal"

    @property
    def infeasible(self) -> bool:
        return self.status == "infeasible"

    @property
    def verified(self) -> bool:
        return not self.infeasible and bool(self.verification["passed"])

    def __repr__(self) -> str:
        return rows_text(f"OptimizationResult of {self.loaded.name}", optimization_rows(self))

    def _repr_html_(self) -> str:
        return rows_html(f"OptimizationResult of {self.loaded.name}", optimization_rows(self))


def stage_count(config) -> int:
    """Progress messages :func:`run_optimization` sends."""
    o = config.optimize
    return 2 + len(o.path.split("+")) + bool(o.objective.transport or o.limits.transport)


def require_converged(solution: Solution) -> Solution:
    """Raise unless the solution converged; the message gives status, reason and last iterate."""
    if solution.success:
        return solution
    b = solution.best
    last = ", ".join(f"{k} = {v:.6g}" for k, v in solution.design_dict().items())
    kind = "is infeasible" if solution.infeasible else "did not converge"
    tried = f" from {len(solution.attempts)} starts" if len(solution.attempts) > 1 else ""
    statuses = Counter(a.status for a in solution.attempts)
    raise OptimizationError(
        f"the optimization ({solution.path} path) {kind}{tried}: IPOPT status {b.status} - {b.reason}; "
        f"{b.iterations} iterations, objective {b.objective:.6g}, constraint violation {b.violation:.3g}; "
        f"last iterate (SI): {last}"
        + (
            f"; statuses of the starts: {', '.join(f'{k} x {n}' for k, n in statuses.items())}"
            if len(solution.attempts) > 1
            else ""
        )
    )


def _closest(solution: Solution) -> Solution:
    """An infeasible first path: its closest design must miss a limit, or the verdict is not believable."""
    if not missed(solution.misses):
        last = ", ".join(f"{k} = {v:.6g}" for k, v in solution.design_dict().items())
        raise OptimizationError(
            f"every one of {len(solution.attempts)} starts reported local infeasibility ({solution.path} path), yet the "
            f"closest design meets every limit ({METHOD}): the solver failed, not the limits; design (SI): {last}"
        )
    return solution


def margin_check(modal, omega: float, margin: float | None, rtol: float = MARGIN_RTOL) -> dict:
    """The eigen-analysis check of the frequency margin on the final design, a frequency ``rtol`` (relative to
    the drive) inside the band still passing."""
    f = np.asarray(modal.natural_frequencies_hz)
    fe = omega / (2 * np.pi)
    rel = np.abs(f - fe) / fe
    out = {
        "excitation_hz": fe,
        "natural_frequencies_hz": f.tolist(),
        "relative_distance": rel.tolist(),
        "margin": margin,
        "margin_tolerance": rtol,
    }
    out["passed"] = True if margin is None else bool(np.all(rel >= margin - rtol))
    return out


def written_margin_check(final: Solution, optimized: AnalysisResult, margin: float | None, model) -> dict:
    """The margin of the written design (``optimized``, the exported figures) by eigen-analysis, allowed
    MARGIN_RTOL plus what writing the design to WRITTEN_DIGITS significant digits can move a mode's relative
    distance, bounded independently of the figures written: sum over the design variables of the move that
    the largest rounding error of WRITTEN_DIGITS significant digits causes (half a unit in the last digit, at
    most 0.5 10^(1 - WRITTEN_DIGITS) |v|, whatever the written unit), by an eigen-analysis per variable (first
    order). A mode the NLP put on the band edge lands
    on either side of it by the rounding (problem 13 of benchmarks/bench_robustness.py: 1.4e-6 inside, the
    measured shift 1.6e-6); an export that moved the design further than its digits can (a wrong unit) fails.
    """
    omega = optimized.params.omega
    exact = margin_check(modal_analysis(model, final.parameters()), omega, margin)
    base = np.asarray(exact["relative_distance"])
    bound = np.zeros_like(base)
    for j, value in enumerate(final.values):
        step = 0.5 * 10.0 ** (1 - WRITTEN_DIGITS) * abs(value)
        if step == 0.0:
            continue
        moved = np.array(final.values, dtype=float)
        moved[j] += step
        rel = margin_check(modal_analysis(model, final.design.parameters(moved)), omega, margin)["relative_distance"]
        bound += np.abs(np.asarray(rel) - base)
    out = margin_check(optimized.modal, omega, margin, MARGIN_RTOL + float(bound.max()))
    written = np.asarray(out["relative_distance"])
    out["rounding_bound"] = float(bound.max())
    out["rounding_shift"] = float(np.max(np.abs(written - base)))  # what the rounding did: at most the bound
    return out


def verify(final: Solution, optimized: AnalysisResult, settings, model) -> dict:
    """Re-simulated sieve metrics and natural frequencies against the optimizer's prediction."""
    tol = settings.verification
    sim = optimized.sieve.aggregates
    pred = final.metrics
    diff = {
        "along_mean_rel": abs(sim["along_mean"] / pred["along_mean"] - 1),
        "along_spread_abs": abs(sim["along_spread"] - pred["along_spread"]),
        "transverse_ratio_max_abs": abs(sim["transverse_ratio_max"] - pred["transverse_ratio_max"]),
        "ellipticity_max_abs": abs(sim["ellipticity_max"] - pred["ellipticity_max"]),
    }
    agree = diff["along_mean_rel"] <= tol.along_rtol and all(
        diff[k] <= tol.ratio_atol for k in ("along_spread_abs", "transverse_ratio_max_abs", "ellipticity_max_abs")
    )
    margin = written_margin_check(final, optimized, settings.limits.frequency_margin, model)
    lim = settings.limits
    amp = optimized.steady_amplitude
    angle_ok = lim.max_angle is None or max(amp["psi"], amp["theta"], amp["phi"]) <= lim.max_angle * (
        1 + tol.along_rtol
    )
    return {
        "predicted": pred,
        "simulated": {**optimized.sieve.as_dict(), "along_mean": sim["along_mean"]},
        "simulated_steady_amplitude": amp,
        "predicted_steady_amplitude": final.amplitude,
        "differences": diff,
        "tolerances": tol.model_dump(),
        "metrics_agree": bool(agree),
        "frequency_margin": margin,
        "angles_within_limit": bool(angle_ok),
        "passed": bool(agree and margin["passed"] and angle_ok),
    }


#: The run-down used to verify a passage limit when the config has no ramp_down transient of its own.
DEFAULT_RUNDOWN = {"duration": 10.0, "profile": {"kind": "ramp_down", "ramp": 10.0}}


def run_down(optimized: AnalysisResult, model: SeparatorModel):
    """The optimized design's run-down: the config's own ramp_down transient if it has one, else DEFAULT_RUNDOWN."""
    tr = optimized.transient
    cfg = optimized.loaded.config.transient
    if tr is not None and cfg.profile is not None and cfg.profile.kind == "ramp_down":
        return tr, cfg.duration
    settings = TransientSettings.model_validate(DEFAULT_RUNDOWN)
    points = surface_points(optimized.params, optimized.loaded.config.sieve.grid, optimized.loaded.config.sieve.points)
    rep = run_transient(
        model,
        optimized.params,
        settings,
        integrator_settings(optimized.loaded),
        optimized.loaded.config.simulation.output_step,
        points,
        optimized.modal.natural_frequencies_hz,
        optimized.foundation,
    )
    return rep, settings.duration


def passage_check(final: Solution, optimized: AnalysisResult, model: SeparatorModel, limits) -> dict:
    """Each passage limit three ways: the NLP's bound, a fine harmonic sweep, and a simulated run-down.

    The run-down approaches the steady envelope from below (slow ramps rise towards it, never above); the
    reported ``value`` is the fine sweep's envelope, and the check passes when it and the simulated peak are
    within the limit (to the verification's along_rtol: the NLP's methods sample the envelope a little low).
    """
    out = {}
    rep = None
    for q in QUANTITIES:
        limit = getattr(limits, q)
        if limit is None:
            continue
        if rep is None:
            rep, duration = run_down(optimized, model)
        p = optimized.params
        if q == "passage_force":
            peak = rep.peak_foundation_force
        else:
            n = np.array([np.sin(p.beta), np.cos(p.beta), 0.0])
            peak = float(np.abs(rep.run.q[:, :3] @ n).max())
        sweep = fine_sweep(model, p, q, optimized.modal.natural_frequencies_hz)
        out[q] = {
            "limit": float(limit),
            "unit": QUANTITIES[q],
            # the reported envelope is the verified one: the fine sweep's (the NLP's bound samples a few speeds)
            "value": sweep["value"],
            "method": sweep["method"],
            "nlp": final.passage.get(q),
            "fine_sweep": sweep,
            "run_down": {
                "peak": float(peak),
                "duration_s": float(duration),
                "profile": rep.run.profile,
                "method": "time simulation of a run-down from the steady orbit, shaft angle as a state",
            },
            "run_down_over_sweep": float(peak / sweep["value"]) if sweep["value"] > 0 else None,
        }
    return out


def stress_check(final: Solution, optimized: AnalysisResult, limits) -> dict:
    """The NLP's leaf stress at the optimum against the analysis of the exported design (harmonic deflections,
    :func:`vsopt.analysis.springs.spring_report`), and each spring limit met by the analysis' value."""
    rep = optimized.springs
    tol = STRESS_RTOL
    nlp = final.spring_stress["stress_amplitude_Pa"]
    out = {
        "nlp": final.spring_stress,
        "analysis": {
            "stress_amplitude_Pa": rep.stress_amplitude,
            "goodman_safety_factor": rep.goodman_safety,
            "method": "beam closed forms on the harmonic deflections (Roark table 8.1)",
        },
        "relative_difference": abs(nlp / rep.stress_amplitude - 1) if rep.stress_amplitude > 0 else None,
    }
    ok = True
    if limits.spring_stress is not None:
        ok = ok and rep.stress_amplitude <= limits.spring_stress * (1 + tol)
    if limits.goodman_safety is not None:
        ok = ok and rep.goodman_safety >= limits.goodman_safety * (1 - tol)
    out["tolerance"] = tol
    out["passed"] = bool(ok)
    return out


def paths_difference(a: Solution, b: Solution) -> dict:
    """How far two optima (e.g. harmonic and periodic) lie apart."""
    za, zb = a.design.to_scaled(a.values), b.design.to_scaled(b.values)
    return {
        "design_rel": {n: abs(vb - va) / max(abs(va), 1e-12) for n, va, vb in zip(a.design.names, a.values, b.values)},
        "design_scaled_max": float(np.max(np.abs(zb - za))),
        "objective_rel": abs(b.best.objective - a.best.objective) / max(abs(a.best.objective), 1e-12),
        "along_mean_rel": abs(b.metrics["along_mean"] / a.metrics["along_mean"] - 1),
        "transverse_ratio_max_abs": abs(b.metrics["transverse_ratio_max"] - a.metrics["transverse_ratio_max"]),
    }


def build_path(name: str, model: SeparatorModel, points, settings):
    if name == "harmonic":
        return HarmonicPath(model, points)
    return PeriodicPath(model, points, make_transcription(model, settings.periodic))


def problem_for(
    workspace: Workspace, model: SeparatorModel, design: DesignSpace, opt, path: str, points, warm: bool, springs=None
) -> DesignProblem:
    """The built NLP for this structure (variables, limits, objective, path, surface points; the leaf geometry
    ``springs`` when a spring limit is set)."""
    settings = opt.model_dump(
        mode="json",
        exclude={"variables": True, "solver": {"multistart", "seed", "confirm_infeasible"}, "verification": True},
    )
    springs = springs if needs_springs(opt.limits) else None  # the geometry enters the NLP only through these limits
    leaf = None if springs is None else springs.model_dump(mode="json")
    key = structure_key(
        "problem",
        repr(model.variant),
        design.names,
        settings,
        path,
        points.tolist(),
        warm,
        leaf,
        design.gravity is not None,
    )
    return workspace.get(
        key, lambda: DesignProblem(model, design, opt, build_path(path, model, points, opt), warm=warm, springs=springs)
    )


def run_optimization(
    loaded: LoadedConfig, progress: Progress | None = None, workspace: Workspace | None = None, baseline: bool = True
) -> OptimizationResult:
    """Optimize the design of ``loaded`` (which has an optimize: section), then verify it.

    ``workspace`` reuses built models and NLPs across calls (a study); ``baseline=False``
    skips the analysis of the starting design.
    """
    step = progress or (lambda _msg: None)
    ws = workspace if workspace is not None else Workspace()
    cfg = loaded.config
    opt = cfg.optimize
    seconds = {}
    t0 = time.perf_counter()
    model = ws.model(model_variant(loaded))
    base = None
    if baseline:
        step("baseline analysis")
        base = run_analysis(loaded, model=model)
        seconds["baseline"] = time.perf_counter() - t0
    params = loaded.parameters()
    design = DesignSpace.from_config(opt, params, cfg.process)
    points = surface_points(params, cfg.sieve.grid, cfg.sieve.points)

    solutions: dict[str, Solution] = {}
    previous: Solution | None = None
    for name in opt.path.split("+"):
        step(f"optimizing on the {name} path")
        t = time.perf_counter()
        problem = problem_for(ws, model, design, opt, name, points, warm=previous is not None, springs=cfg.springs)
        sol = problem.run(design, opt.solver) if previous is None else problem.refine(previous)
        seconds[name] = time.perf_counter() - t
        if previous is None and sol.status == "infeasible":  # a result: no design meets the limits
            solutions[name] = _closest(sol)
            return OptimizationResult(
                loaded=loaded,
                design=design,
                baseline=base,
                solutions=solutions,
                final=sol,
                optimized_loaded=None,
                optimized=None,
                verification=None,
                seconds=seconds,
                status="infeasible",
            )
        solutions[name] = require_converged(sol)  # a refinement from a converged optimum must converge too
        previous = sol
    final = previous

    step("verifying the optimum by simulation")
    t = time.perf_counter()
    opt_loaded = optimized_config(loaded, final.design_dict(), final.parameters())
    optimized = run_analysis(opt_loaded, model=model)
    verification = verify(final, optimized, opt, model)
    passage = passage_check(final, optimized, model, opt.limits)
    if passage:
        tol = opt.verification.along_rtol
        for v in passage.values():
            # the limit is on the steady envelope (the fine sweep), which the run-down approaches from below
            v["passed"] = bool(max(v["run_down"]["peak"], v["value"]) <= v["limit"] * (1 + tol))
        verification["passage"] = passage
        verification["passed"] = bool(verification["passed"] and all(v["passed"] for v in passage.values()))
    if final.spring_stress is not None:
        verification["spring_stress"] = stress_check(final, optimized, opt.limits)
        verification["passed"] = bool(verification["passed"] and verification["spring_stress"]["passed"])
    if final.throw.get("transport") is not None:
        step("verifying the transport by the particle simulation")
        verification["transport"] = verify_transport(final.throw, cfg.process, opt.verification)
        verification["passed"] = bool(verification["passed"] and verification["transport"]["passed"])
    seconds["verification"] = time.perf_counter() - t
    return OptimizationResult(
        loaded=loaded,
        design=design,
        baseline=base,
        solutions=solutions,
        final=final,
        optimized_loaded=opt_loaded,
        optimized=optimized,
        verification=verification,
        seconds=seconds,
    )
