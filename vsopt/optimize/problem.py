"""The design problem as one NLP, solved by IPOPT: objective, limits, multi-start.

Formulation (README, "The design problem"): minimize

    J = -along_mean / A_ref + w_t mean(tr_i^2) + w_e mean(el_i^2) + w_s spread^2

over the scaled design z in [0, 1]^n, subject to, at every sieve point i,
tr_i <= tr_max, el_i <= el_max, along_i >= along_min, spread <= s_max (through two
auxiliary variables lo <= along_i / mean <= hi, hi - lo <= s_max: the exact
(max - min) / mean without a non-smooth max), the frequency margin
(:mod:`vsopt.optimize.margin`), |psi|, |theta|, |phi| <= max_angle, optional
coordinate amplitude and foundation-force limits. The steady motion comes from one
of the evaluation paths (:mod:`vsopt.optimize.paths`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ..analysis.harmonic import build_harmonic_function
from ..analysis.material.surface import ZERO_SPEED
from ..analysis.sieve import AGGREGATES, excitation_direction, point_metrics, surface_metrics
from ..cache import cached_nlpsol
from ..model.parameters import COORDINATES, PARAMETER_INDEX
from ..model.separator import SeparatorModel
from .design import DesignSpace
from .ipopt import design_options, refine_fallback_options
from .limits import limit_misses, worst_excess
from .margin import add_frequency_margin
from .nlp import NLPBuilder
from .passage import METHOD_NLP, QUANTITIES, add_passage
from .springs import METHOD_NLP as STRESS_METHOD
from .springs import add_spring_stress, needs_springs
from .transport import METHOD_NLP as TRANSPORT_METHOD_NLP
from .transport import add_material, transport_objective

#: How a refinement started (Solution.start): from the other path's optimum and multipliers, or the design alone.
WARM_START = "warm: the previous path's optimum and multipliers"
COLD_START = "the previous path's design alone"

#: A bound multiplier above this (relative to the objective) marks the bound active.
ACTIVE_MULTIPLIER = 1e-6

SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
INFEASIBLE = ("Infeasible_Problem_Detected",)
ITERATION_LIMIT = "Maximum_Iterations_Exceeded"

#: What IPOPT's return statuses mean for a user.
REASONS = {
    "Infeasible_Problem_Detected": "the limits cannot all be met within the bounds (IPOPT converged to a point of local infeasibility)",
    "Maximum_Iterations_Exceeded": "the iteration limit was reached (raise optimize.solver.max_iter)",
    "Restoration_Failed": "the restoration phase failed: no feasible step from the current point",
    "Search_Direction_Becomes_Too_Small": "the search direction became too small; the problem may be badly scaled",
    "Error_In_Step_Computation": "the step could not be computed (singular KKT system)",
    "Maximum_CpuTime_Exceeded": "the time limit was reached",
    "Invalid_Number_Detected": "the model returned NaN or inf at an iterate",
    "Diverging_Iterates": "the iterates diverged",
}


def confirming(attempts) -> bool:
    """Whether an infeasible verdict is being confirmed: no start converged, one at least reported local
    infeasibility, and the others did too or stopped at the iteration limit (an inconclusive start)."""
    return (
        not any(a.success for a in attempts)
        and any(a.infeasible for a in attempts)
        and all(a.infeasible or a.status == ITERATION_LIMIT for a in attempts)
    )


def infeasible_verdict(attempts) -> bool:
    """Whether the starts call the case infeasible: :func:`confirming`, and at least half of them (one at
    least) reported local infeasibility: one conclusive start among starts at the iteration limit is not
    evidence (issue 9: a single start's local infeasibility is not a verdict)."""
    n = sum(a.infeasible for a in attempts)
    return confirming(attempts) and n >= max(1, (len(attempts) + 1) // 2)


@dataclass(frozen=True)
class Attempt:
    """One IPOPT solve from one start."""

    design: DesignSpace  # the case solved (fixed parameters, bounds)
    start: np.ndarray  # scaled
    status: str
    success: bool
    iterations: int
    seconds: float
    objective: float
    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    g: np.ndarray
    violation: float
    history: dict = field(repr=False, default_factory=dict)
    bounds: dict = field(repr=False, default_factory=dict)  # lbx, ubx, lbg, ubg of this solve (start-dependent)
    side_choices: int = 1  # solves from this start (the margin's side choices tried, see solve)

    @property
    def infeasible(self) -> bool:
        return self.status in INFEASIBLE

    @property
    def reason(self) -> str:
        return REASONS.get(self.status, self.status.replace("_", " ").lower())


@dataclass(frozen=True)
class Solution:
    """The best converged attempt of one path; if none converged, the closest design found
    (least limit excess, :mod:`vsopt.optimize.limits`) when the starts call the case infeasible
    (:func:`infeasible_verdict`), else the last attempt."""

    path: str
    design: DesignSpace
    best: Attempt
    attempts: tuple[Attempt, ...]
    values: np.ndarray  # SI design values
    metrics: dict  # predicted sieve aggregates
    amplitude: dict  # predicted first-harmonic amplitude per coordinate
    constraints: dict  # name -> max violation
    active: tuple  # per variable: "lower", "upper" or None, from the bound multipliers
    misses: dict | None = None  # infeasible: the limits the closest design misses (limits.limit_misses)
    passage: dict = field(default_factory=dict)  # passage limit -> the NLP grid's largest value (passage.py)
    spring_stress: dict | None = None  # the NLP's largest leaf stress amplitude, with a spring limit (springs.py)
    throw: dict = field(
        default_factory=dict
    )  # the NLP's material prediction (transport.py): per point and over the surface
    derivatives: str = ""  # what evaluated the NLP's functions and derivatives (vsopt.cache.Lookup.method)
    layout: dict = field(repr=False, default_factory=dict)  # "x"/"g" -> {block name: slice} of the solving NLP
    start: str = ""  # how the solve started (refinements: from the other path's multipliers or not)

    @property
    def success(self) -> bool:
        return self.best.success

    @property
    def infeasible(self) -> bool:
        return not self.success and infeasible_verdict(self.attempts)

    @property
    def status(self) -> str:
        """ "optimal" (converged), "infeasible" (every start reported local infeasibility) or "failed"."""
        return "optimal" if self.success else "infeasible" if self.infeasible else "failed"

    def design_dict(self) -> dict[str, float]:
        return self.design.as_dict(self.values)

    def parameters(self):
        return self.design.parameters(self.values)

    def solver_summary(self) -> dict:
        b = self.best
        return {
            "path": self.path,
            "result": self.status,
            "status": b.status,
            "success": b.success,
            "iterations": b.iterations,
            "time_s": b.seconds,
            "time_s_all_starts": sum(a.seconds for a in self.attempts),
            "objective": b.objective,
            "starts_tried": len(self.attempts),
            "starts": [
                {
                    "status": a.status,
                    "objective": a.objective,
                    "iterations": a.iterations,
                    "side_choices": a.side_choices,
                }
                for a in self.attempts
            ],
            "max_constraint_violation": b.violation,
            "derivatives": self.derivatives,
            **({"started_from": self.start} if self.start else {}),
        }


def objective(per: dict, mean, spread, obj, material=None):
    """J = -along_mean / A_ref + w_t mean(tr_i^2) + w_e mean(el_i^2) + w_s spread^2 (README); for a transport
    kind the first term is the material's (:func:`vsopt.optimize.transport.transport_objective`)."""
    n = per["along"].shape[1]
    J = transport_objective(material, obj) if obj.transport else -mean / obj.along_reference
    if obj.transverse_weight:
        J += obj.transverse_weight * ca.sum2(per["transverse_ratio_sq"]) / n
    if obj.ellipticity_weight:
        J += obj.ellipticity_weight * ca.sum2(per["ellipticity_sq"]) / n
    if obj.spread_weight:
        J += obj.spread_weight * spread**2
    return J


class DesignProblem:
    """Builds the NLP for one evaluation path once; :meth:`solve` runs it for any case and start.

    The fixed parameters and the bounds are NLP parameters, not constants: one built
    problem serves every case with the same variables and limits (study cases,
    perturbed parameters), and IPOPT's parametric sensitivities are available.
    ``springs``: the config's ``springs:`` section, needed by the spring limits.
    """

    def __init__(self, model: SeparatorModel, design: DesignSpace, optimize, path, warm: bool = False, springs=None):
        self.model, self.design, self.settings, self.path = model, design, optimize, path
        self.springs = springs
        stress_limits = needs_springs(optimize.limits)
        if stress_limits and springs is None:
            raise ValueError(f"optimize.limits.{stress_limits[0]} needs the springs: section's leaf geometry")
        P = path.symbol.sym("nlp_parameters", design.n_nlp_parameters())
        nlp = NLPBuilder(P)
        z = path.symbol.sym("z", design.size)
        p = design.symbolic_parameters(z, P)
        nlp.add_variables("design", z, 0.0, 1.0, lambda values, case: case.to_scaled(case.start))
        resp = path.build(nlp, z, p, design)
        obj = optimize.objective
        lim = optimize.limits

        per = point_metrics(resp.a, resp.b, excitation_direction(p[PARAMETER_INDEX["beta"]]))
        agg = surface_metrics(per)
        mean = agg["along_mean"]
        spread = None
        if lim.transverse_ratio is not None:
            nlp.add_constraints("transverse_ratio", per["transverse_ratio_sq"] / lim.transverse_ratio**2, -np.inf, 1.0)
        if lim.ellipticity is not None:
            nlp.add_constraints("ellipticity", per["ellipticity_sq"] / lim.ellipticity**2, -np.inf, 1.0)
        if lim.along_min is not None:
            nlp.add_constraints("along_min", per["along"] / lim.along_min, 1.0, np.inf)
        if lim.along_mean is not None:
            nlp.add_constraints("along_mean", mean / lim.along_mean, 1.0, np.inf)
        if lim.along_spread is not None or obj.spread_weight:
            band = path.symbol.sym("spread_band", 2)  # lo, hi of along_i / mean
            ratio = per["along"] / mean
            nlp.add_variables(
                "spread_band", band, 0.0, np.inf, nlp.evaluator(ca.vertcat(ca.mmin(ratio), ca.mmax(ratio)))
            )
            nlp.add_constraints("spread_band", ca.vertcat(ratio - band[0], band[1] - ratio), 0.0, np.inf)
            if lim.along_spread is not None:
                nlp.add_constraints("along_spread", (band[1] - band[0]) / lim.along_spread, -np.inf, 1.0)
            spread = band[1] - band[0]  # the exact (max - min) / mean at the optimum, smooth
        material = add_material(nlp, resp.a, resp.b, z, p, design, optimize)
        J = objective(per, mean, spread, obj, material)
        passage = {}
        if lim.frequency_margin is not None:
            mu, c = add_frequency_margin(nlp, model, p, lim.frequency_margin, lim.isolation_ratio)
            wanted = {q: getattr(lim, q) for q in QUANTITIES if getattr(lim, q) is not None}
            if wanted:
                passage = {
                    q: ca.horzcat(v, s)
                    for q, (v, s) in add_passage(nlp, model, p, mu, c, wanted, lim.passage_method).items()
                }
        angle_limits = {c: lim.max_angle for c in ("psi", "theta", "phi")} if lim.max_angle is not None else {}
        for c, v in lim.amplitude.items():
            angle_limits[c] = min(v, angle_limits.get(c, np.inf))
        for c, v in angle_limits.items():
            path.add_amplitude_limit(nlp, COORDINATES.index(c), v, f"amplitude_{c}")
        if lim.foundation_force is not None:
            path.add_force_limit(nlp, lim.foundation_force)
        if lim.transmissibility is not None:
            path.add_force_limit(nlp, lim.transmissibility, "transmissibility", per_force=True)
        stress = add_spring_stress(nlp, model, p, path.phasors(), lim, springs) if stress_limits else None

        self.nlp = nlp
        x = nlp.x
        opts = design_options(optimize.solver, path.hessian, path.linear_solver, warm)
        self.nlp_dict = {"x": x, "f": J, "g": nlp.g, "p": P}
        self.options, self.warm = opts, warm
        #: a refinement whose warm start failed is solved again from the design alone with these
        self.cold_options = refine_fallback_options(opts)
        self._cold = None
        self.oracle = ca.Function("nlp", [x, P], [J, nlp.g], ["x", "p"], ["f", "g"])
        #: the solver and what the cache did (vsopt.cache): IPOPT on compiled derivatives, or interpreted
        self.solver, self.build = cached_nlpsol(f"design_{path.name}", self.oracle, opts)
        self._report = ca.Function("report", [x, P], [ca.vertcat(*[agg[k] for k in AGGREGATES]), resp.amplitude, nlp.g])
        #: where the scaled design variables sit in the NLP's x (the rest: periodic states, mode unknowns)
        self.design_slice = nlp.slices(nlp.variables)["design"]
        self._passage = {q: ca.Function(q, [x, P], [e]) for q, e in passage.items()}
        self._passage_method = METHOD_NLP[lim.passage_method]
        self._stress = None if stress is None else ca.Function("spring_stress", [x, P], [stress])
        self._throw = None
        if material is not None and material.transport is not None:
            m = material
            self._throw = ca.Function(
                "throw_nlp",
                [x, P],
                [
                    m.kv,
                    m.flight_fraction,
                    m.transport,
                    m.speed,
                    m.mean,
                    resp.a,
                    resp.b,
                    m.gravity,
                    p[PARAMETER_INDEX["omega"]],
                ],
            )
        elif material is not None:
            self._throw = ca.Function("throw_nlp", [x, P], [material.kv])
        self._harmonic = None  # built on first use (limit_misses of an infeasible case)

    def solver_with(self, name: str, **options):
        """Another IPOPT solver of the same NLP with ``options`` over the problem's own (the cache's library
        serves both: the derivatives do not depend on IPOPT's options, only on the Hessian's kind)."""
        return cached_nlpsol(name, self.oracle, {**self.options, **options})[0]

    def start(self, case: DesignSpace | None = None) -> np.ndarray:
        case = case or self.design
        return case.to_scaled(case.start)

    def solve(
        self, z0: np.ndarray, x0: np.ndarray | None = None, case: DesignSpace | None = None, solver=None
    ) -> Attempt:
        """Solve ``case`` (default: the config's) from the scaled design ``z0`` (or the full iterate ``x0``).

        The frequency margin's side of each mode follows the start; if the solve ends infeasible, it is
        repeated from the same start with the other side choices of the modes that started inside the band
        (:func:`vsopt.optimize.margin.side_choices`) until one is not infeasible. The attempt reports
        the last solve, with the iterations and time of all of them.
        """
        case = case or self.design
        if case.names != self.design.names:
            raise ValueError(f"case variables {case.names} differ from the problem's {self.design.names}")
        x0 = self.nlp.guess(case, design=np.asarray(z0, dtype=float)) if x0 is None else x0
        iterations = seconds = 0
        first = None
        for tried, bounds in enumerate(self.nlp.bound_choices(x0), start=1):  # noqa: B007 (tried: read after the loop)
            a = self._solve_once(np.asarray(z0, dtype=float), x0, case, bounds, solver=solver)
            iterations, seconds = iterations + a.iterations, seconds + a.seconds
            first = first or a
            if not a.infeasible:
                break
        else:
            a = first  # every side choice infeasible: the default one's end point stands for this start
        return replace(a, iterations=iterations, seconds=seconds, side_choices=tried)

    def _solve_once(self, z0, x0, case: DesignSpace, bounds: dict, solver=None, **multipliers) -> Attempt:
        solver = solver or self.solver
        given = {f"{k}0": v for k, v in multipliers.items()}  # lam_x0, lam_g0
        t0 = time.perf_counter()
        sol = solver(x0=x0, p=case.nlp_parameters(), **bounds, **given)
        seconds = time.perf_counter() - t0
        st = solver.stats()
        x = np.array(sol["x"]).ravel()
        g = np.array(sol["g"]).ravel()
        viol = float(max(np.max(bounds["lbg"] - g, initial=0.0), np.max(g - bounds["ubg"], initial=0.0)))
        it = st.get("iterations", {})
        history = {k: list(map(float, it.get(k, []))) for k in ("obj", "inf_pr", "inf_du")}
        return Attempt(
            design=case,
            start=z0,
            status=st["return_status"],
            success=bool(st["success"]) and st["return_status"] in SUCCESS,
            iterations=int(st["iter_count"]),
            seconds=seconds,
            objective=float(sol["f"]),
            x=x,
            lam_x=np.array(sol["lam_x"]).ravel(),
            lam_g=np.array(sol["lam_g"]).ravel(),
            g=g,
            violation=viol,
            history=history,
            bounds=bounds,
        )

    def run(self, case: DesignSpace | None = None, solver=None) -> Solution:
        """Solve from the case's start and the multi-start samples (``solver``: multistart, seed); keep the best.

        When no start converged and every one reported local infeasibility (or stopped at the iteration
        limit, which settles nothing, after at least one did), more seeded starts are tried, up to
        ``solver.confirm_infeasible`` in all: a single start calls some feasible cases infeasible (issue 9).
        Only if every start that concluded anything reported local infeasibility, and at least half of them
        did (:func:`infeasible_verdict`), is the case infeasible; the solution then holds the closest design
        found (least limit excess). Otherwise it is a failure with the last attempt.
        """
        case = case or self.design
        s = solver or self.settings.solver
        confirm = s.confirm_infeasible
        samples = case.samples(max(s.multistart, confirm - 1), s.seed)  # the first rows do not depend on the count
        attempts = [self.solve(z, case=case) for z in [self.start(case), *samples[: s.multistart]]]
        k = s.multistart
        while confirming(attempts) and len(attempts) < confirm:
            attempts.append(self.solve(samples[k], case=case))
            k += 1
        ok = [a for a in attempts if a.success]
        if ok:
            return self.solution(min(ok, key=lambda a: a.objective), tuple(attempts))
        if infeasible_verdict(attempts):  # no start found a design, and most reported local infeasibility
            scored = [(worst_excess(m), i, m) for i, m in enumerate(self.misses(a) for a in attempts)]
            _, i, misses = min(scored, key=lambda t: (t[0], t[1]))
            return self.solution(attempts[i], tuple(attempts), misses=misses)
        return self.solution(attempts[-1], tuple(attempts))

    def misses(self, attempt: Attempt) -> dict:
        """The limits the attempt's design misses, evaluated on the design alone (harmonic steady state, eigen-analysis)."""
        case = attempt.design
        values = case.from_scaled(attempt.x[self.design_slice])  # as Solution.values reports them
        if self._harmonic is None:
            self._harmonic = build_harmonic_function(self.model)
        gravity = None if case.gravity is None else case.gravity_at(values)
        return limit_misses(
            self.model,
            case.parameters(values),
            self.path.points,
            self.settings.limits,
            self._harmonic,
            springs=self.springs,
            gravity=gravity,
        )

    def refine(self, previous: Solution) -> Solution:
        """Solve from another path's optimum (same case).

        First warm: the blocks both NLPs share (the design, the modes, the passage responses, the spread band)
        start at the previous optimum with its multipliers (by block name; the others start from the guess
        and zero), the barrier near its end (:func:`vsopt.optimize.ipopt.design_options`, ``warm``). On
        configs/optimize.yaml that refines in 6 iterations where a start from the design alone took 47 (the
        same optimum to 1e-11 in the objective). If the warm solve does not converge, the refinement is
        solved again from the design alone with the barrier at 1e-5, as refinements were solved before
        (:func:`~vsopt.optimize.ipopt.refine_fallback_options`); :attr:`Solution.start` says which, and the
        failed warm attempt stays in the attempts.
        """
        case = previous.design
        z0 = case.to_scaled(previous.values)
        x0 = self.nlp.guess(case, design=z0)
        tried: tuple[Attempt, ...] = ()
        if self.warm and previous.layout:
            xw, lam_x, lam_g = self._warm_start(previous, x0)
            bounds = self.nlp.bound_choices(xw)[0]
            a = self._solve_once(z0, xw, case, bounds, lam_x=lam_x, lam_g=lam_g)
            if a.success:
                return replace(self.solution(a, (a,)), start=WARM_START)
            tried = (a,)  # kept: its iterations and time are part of the refinement's
        cold = self.solve(z0, x0=x0, case=case, solver=self._cold_solver() if self.warm else None)
        return replace(self.solution(cold, (*tried, cold)), start=COLD_START)

    def _warm_start(self, previous: Solution, x0: np.ndarray):
        """x0 with the blocks shared with ``previous``'s NLP taken from its optimum, and its multipliers."""
        a = previous.best
        own = {"x": self.layout()["x"], "g": self.layout()["g"]}
        xw, lam_x, lam_g = x0.copy(), np.zeros(len(x0)), np.zeros(sum(len(b.lb) for b in self.nlp.constraints))
        for kind, target, values in (("x", lam_x, a.lam_x), ("g", lam_g, a.lam_g)):
            for name, sl in own[kind].items():
                src = previous.layout[kind].get(name)
                if src is not None and src.stop - src.start == sl.stop - sl.start:
                    target[sl] = values[src]
                    if kind == "x":  # a block of the same name means the same in both paths' NLPs
                        xw[sl] = a.x[src]
        return xw, lam_x, lam_g

    def _cold_solver(self):
        if self._cold is None:  # its own complete options (solver_with would keep the warm ones)
            self._cold = cached_nlpsol(f"design_{self.path.name}_cold", self.oracle, self.cold_options)[0]
        return self._cold

    def layout(self) -> dict:
        """ "x" and "g": {block name: slice} of the NLP's unknowns and constraints."""
        return {"x": self.nlp.slices(self.nlp.variables), "g": self.nlp.slices(self.nlp.constraints)}

    def solution(self, best: Attempt, attempts: tuple[Attempt, ...], misses: dict | None = None) -> Solution:
        case = best.design
        agg, amp, g = (np.array(v).ravel() for v in self._report(best.x, case.nlp_parameters()))
        values = case.from_scaled(best.x[self.design_slice])
        return Solution(
            path=self.path.name,
            design=case,
            best=best,
            attempts=attempts,
            values=values,
            metrics=dict(zip(AGGREGATES, map(float, agg))),
            amplitude=dict(zip(COORDINATES, map(float, amp))),
            constraints=self.violations(g),
            active=self.active_bounds(best),
            misses=misses,
            passage={q: self.passage_value(best, q) for q in self._passage},
            spring_stress=self.stress_value(best),
            throw=self.throw_value(best),
            derivatives=self.build.method(),
            layout=self.layout(),
        )

    def stress_value(self, attempt: Attempt) -> dict | None:
        """The NLP's largest leaf stress amplitude at the attempt (None without a spring limit)."""
        if self._stress is None:
            return None
        v = float(self._stress(attempt.x, attempt.design.nlp_parameters()))
        return {"stress_amplitude_Pa": v, "method": f"{STRESS_METHOD} ({self.path.name} path)"}

    def throw_value(self, attempt: Attempt) -> dict:
        """The NLP's material prediction at the attempt (empty without a Kv band): the throw index per point
        and, with transport, (a)'s flight fraction and transport per point and over the surface, with the motion."""
        if self._throw is None:
            return {}
        out = [np.array(v) for v in self._throw(attempt.x, attempt.design.nlp_parameters())]
        res = {"throw_index": out[0].ravel(), "method": TRANSPORT_METHOD_NLP}
        if len(out) > 1:
            speed, a, b, omega = out[3].ravel(), out[5].T, out[6].T, float(out[8].item())
            # as the analysis reports it (surface.py): no spread where the transport is zero to rounding
            deck_speed = omega * max(np.linalg.norm(ai) + np.linalg.norm(bi) for ai, bi in zip(a, b))
            zero = speed.mean() <= ZERO_SPEED * deck_speed
            res.update(
                flight_fraction=out[1].ravel(),
                transport=out[2].T,
                speed=speed,
                mean=float(out[4].item()),
                spread=None if zero else float((speed.max() - speed.min()) / speed.mean()),
                a=a,
                b=b,
                gravity=out[7].ravel(),
                omega=omega,
                zero_speed=float(ZERO_SPEED * deck_speed),
            )
        return res

    def passage_value(self, attempt: Attempt, quantity: str) -> dict:
        """The NLP's passage bound at the attempt: the largest gated grid value and its speed."""
        vs = np.array(self._passage[quantity](attempt.x, attempt.design.nlp_parameters()))
        k = int(np.argmax(vs[:, 0]))
        return {
            "value": float(vs[k, 0]),
            "speed_rad_s": float(vs[k, 1]),
            "unit": QUANTITIES[quantity],
            "points": int(vs.shape[0]),
            "method": self._passage_method,
        }

    def active_bounds(self, attempt: Attempt) -> tuple:
        """A bound is active where its multiplier is not negligible (CasADi: < 0 lower, > 0 upper)."""
        lam = attempt.lam_x[self.design_slice]
        thr = ACTIVE_MULTIPLIER * max(1.0, abs(attempt.objective))
        return tuple("lower" if m < -thr else "upper" if m > thr else None for m in lam)

    def violations(self, g: np.ndarray) -> dict[str, float]:
        """Largest bound violation of each constraint block (0 when met), in its scaled units."""
        out = {}
        for blk, sl in zip(self.nlp.constraints, self.nlp.slices(self.nlp.constraints).values()):
            gv = g[sl]
            out[blk.name] = float(max(np.max(blk.lb - gv, initial=0.0), np.max(gv - blk.ub, initial=0.0)))
        return out
