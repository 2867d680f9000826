"""How the optimum moves with the fixed parameters.

* The optimal objective: dJ*/dp = dL/dp at the solution (the envelope theorem; L = f +
  lam^T g with IPOPT's multipliers): exact and cheap; the tests check it against
  re-optimization.
* The optimal design: central differences of re-optimizations warm-started at the optimum
  (IPOPT warm start, tol 1e-12). Differentiating the KKT system was tried and disagreed
  with re-optimization on this NLP: IPOPT's interior-point multipliers on inactive
  constraints (1e-8 to 1e-6 here) blur the active set even with a ``min_lam``-like
  threshold, mirrored sieve points make active constraints dependent (LICQ fails), and the
  frequency margin at its band edge made its former Cholesky slack singular. A free design
  variable that neither the objective nor the constraints feel (zero gradient and
  curvature, with the harmonic response in closed form) is reported as undetermined; one on an active bound has derivative zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..analysis.sieve import surface_points
from ..config.loader import LoadedConfig
from ..model.parameters import PARAMETER_INDEX, PARAMETER_NAMES
from ..optimize.design import DesignSpace
from ..optimize.ipopt import warm_restart_options
from ..optimize.paths import HarmonicPath
from ..optimize.problem import SUCCESS, DesignProblem, Solution
from ..optimize.run import require_converged
from .local import normalization

#: Relative step of the re-optimizations (per unit for angles and coordinates).
STEP = 1e-4


@dataclass(frozen=True)
class OptimumSensitivity:
    solution: Solution
    parameters: tuple[str, ...]  # the fixed parameters
    d_design: np.ndarray  # (n_design, n_par), SI per SI; NaN where undetermined or a re-solve failed
    d_objective: np.ndarray  # (n_par,)
    undetermined: tuple = ()

    def elasticities(self) -> dict:
        """d ln v* / d ln p per design variable and the objective (per unit for angles/coordinates)."""
        sol = self.solution
        p = np.array([getattr(sol.design.fixed, n) for n in self.parameters])
        out = {
            name: {pn: _norm(self.d_design[i, k], p[k], sol.values[i], pn) for k, pn in enumerate(self.parameters)}
            for i, name in enumerate(sol.design.names)
        }
        out["objective"] = {
            pn: _norm(self.d_objective[k], p[k], sol.best.objective, pn) for k, pn in enumerate(self.parameters)
        }
        return out

    def as_dict(self) -> dict:
        sol = self.solution
        fixed = {n: getattr(sol.design.fixed, n) for n in self.parameters}
        return {
            "design": sol.design_dict(),
            "objective": sol.best.objective,
            "active_bounds": dict(zip(sol.design.names, sol.active)),
            "status": sol.best.status,
            "undetermined": list(self.undetermined),
            "normalization": {n: normalization(n, v)[0] for n, v in fixed.items()},
            "normalized": self.elasticities(),
            "derivatives_si": {
                **{n: dict(zip(self.parameters, map(float, row))) for n, row in zip(sol.design.names, self.d_design)},
                "objective": dict(zip(self.parameters, map(float, self.d_objective))),
            },
            "method": {
                "objective": "envelope theorem (dL/dp at the solution)",
                "design": "central differences of warm-started re-optimizations",
            },
        }


def _norm(d, p, y, name):
    if not np.isfinite(d) or y == 0:
        return None
    return float(d * normalization(name, p)[1] / y)


def optimum_sensitivity(loaded: LoadedConfig, model) -> OptimumSensitivity:
    cfg = loaded.config
    opt = cfg.optimize
    params = loaded.parameters()
    design = DesignSpace.from_config(opt, params, cfg.process)
    points = surface_points(params, cfg.sieve.grid, cfg.sieve.points)
    problem = DesignProblem(model, design, opt, HarmonicPath(model, points), springs=cfg.springs)
    return differentiate(problem, require_converged(problem.run()))


def differentiate(problem: DesignProblem, sol: Solution) -> OptimumSensitivity:
    """dJ*/dp (envelope) and d(design*)/dp (warm re-optimization) for every fixed parameter."""
    design = sol.design
    fixed = tuple(n for n in PARAMETER_NAMES if n not in design.names)
    nlp = problem.nlp_dict
    x, P, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
    lam = ca.SX.sym("lam", g.numel())
    lagr = f + ca.dot(lam, g)
    ds = problem.design_slice
    # flatness on the design alone: the harmonic response's unknowns replaced by their closed form (with
    # them, the objective feels the design only through their equations, which the multipliers carry)
    unknowns, closed = problem.path.closed_form()
    fc, gc = ca.substitute([f, g], [unknowns], [closed])
    lagr_c = fc + ca.dot(lam, gc)
    kkt = ca.Function("kkt", [x, P, lam], [ca.jacobian(lagr, P), ca.gradient(fc, x), ca.diag(ca.hessian(lagr_c, x)[0])])
    a = sol.best
    Pv = design.nlp_parameters()
    Lp, gf, hd = (np.array(v).ravel() for v in kkt(a.x, Pv, a.lam_g))
    cols = [PARAMETER_INDEX[n] for n in fixed]

    warm = problem.solver_with("optimum_warm", **warm_restart_options({}))
    dv = np.full((design.size, len(fixed)), np.nan)
    for k, (n, c) in enumerate(zip(fixed, cols)):
        h = STEP * abs(normalization(n, Pv[c])[1])
        ends = []
        for sign in (1.0, -1.0):
            Pk = Pv.copy()
            Pk[c] += sign * h
            r = warm(
                x0=a.x, lam_x0=a.lam_x, lam_g0=a.lam_g, p=Pk, **a.bounds
            )  # the solve's own (start-dependent) bounds
            if warm.stats()["return_status"] not in SUCCESS:
                break
            ends.append(np.array(r["x"]).ravel()[problem.design_slice])
        if len(ends) == 2:
            dv[:, k] = (design.upper - design.lower) * (ends[0] - ends[1]) / (2 * h)
    z = a.x[ds]
    interior = (z > 1e-6) & (z < 1 - 1e-6)
    flat = interior & (np.abs(gf[ds]) < 1e-10) & (np.abs(hd[ds]) < 1e-10)
    dv[flat] = np.nan
    # a bound held with a non-negligible multiplier stays held under a small change (strict
    # complementarity): exactly zero, where re-solves would show the interior point's offset
    dv[np.array([a is not None for a in sol.active])] = 0.0
    return OptimumSensitivity(sol, fixed, dv, Lp[cols], undetermined=tuple(np.array(design.names)[flat]))
