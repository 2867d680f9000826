"""Every IPOPT option vsopt sets, in one place: the design solves and the sensitivity's warm re-solves."""

from __future__ import annotations

__all__ = ["design_options", "refine_fallback_options", "warm_restart_options"]

#: The barrier parameter and bound pushes of a solve warm-started from a converged neighbour: at the design
#: tolerance's order (1e-6 left the objective 4e-7 from the cold refinement's; 1e-8 agrees to 1e-11).
WARM_MU = 1e-8
#: The same for the sensitivity's re-solves after a small change of the parameters (tolerance 1e-12).
RESTART_MU = 1e-9


def design_options(solver, hessian: str, linear_solver: str, warm: bool = False) -> dict:
    """``nlpsol`` options of a design solve: ``solver`` is an ``optimize.solver`` section; ``hessian`` and
    ``linear_solver`` the path's; ``warm`` for a solve started from a converged neighbour."""
    opts = {
        "print_time": False,
        "ipopt.print_level": solver.print_level,
        "ipopt.sb": "yes",
        "ipopt.max_iter": solver.max_iter,
        "ipopt.tol": solver.tol,
        "ipopt.hessian_approximation": hessian,
        "ipopt.linear_solver": linear_solver,
        # bound multipliers start from mu / slack: fewer iterations and fewer spurious local
        # infeasibilities than the constant default, over the starts of tests/benchmarks
        "ipopt.bound_mult_init_method": "mu-based",
    }
    if warm:
        # started from a converged neighbour (the other path's optimum) with its multipliers: the barrier at
        # the end of the central path and the start kept where it is (a push off the bounds of 1e-2, the
        # default, undoes the warm start: 47 iterations against 6 on configs/optimize.yaml)
        opts.update(
            {
                "ipopt.warm_start_init_point": "yes",
                "ipopt.mu_init": WARM_MU,
                "ipopt.warm_start_bound_push": WARM_MU,
                "ipopt.warm_start_mult_bound_push": WARM_MU,
            }
        )
    return opts


#: The barrier a refinement starts with when it starts from the other path's design alone (no multipliers):
#: near the end of the central path, as refinements did before they were warm-started with multipliers.
FALLBACK_MU = 1e-5


def refine_fallback_options(options: dict) -> dict:
    """``options`` of a warm-started problem (:func:`design_options` with ``warm``) without the multiplier warm
    start: a refinement solved again from the design alone, with the barrier at FALLBACK_MU."""
    cold = {k: v for k, v in options.items() if not k.startswith("ipopt.warm_start")}
    return {**cold, "ipopt.mu_init": FALLBACK_MU}


def warm_restart_options(options: dict) -> dict:
    """``options`` for re-solving from a converged optimum with its multipliers after a small change of
    the parameters (finite differences of the optimum): a tiny barrier, no push off the bounds, and a
    tolerance far below the step so that the difference is the optimum's move, not the solver's noise."""
    return {
        **options,
        "ipopt.warm_start_init_point": "yes",
        "ipopt.mu_init": RESTART_MU,
        "ipopt.warm_start_bound_push": RESTART_MU,
        "ipopt.warm_start_mult_bound_push": RESTART_MU,
        "ipopt.bound_mult_init_method": "constant",
        "ipopt.tol": 1e-12,
        "ipopt.max_iter": 3000,
    }
