"""The design optimizer: formulation checks, a known optimum, path cross-checks, failures."""

import numpy as np
import pytest
from conftest import OPTIMIZE, write_config

from vsopt.analysis.harmonic import harmonic_response
from vsopt.analysis.modal import modal_analysis
from vsopt.analysis.sieve import sieve_from_harmonic, surface_points
from vsopt.config import load_config
from vsopt.errors import OptimizationError
from vsopt.optimize.design import DesignSpace
from vsopt.optimize.margin import band, scaled_band, scaled_pencil, side_bounds, side_choices
from vsopt.optimize.run import run_optimization


def _reduced(tmp_path, optimize_variables, names, **optimize):
    variables = {k: optimize_variables[k] for k in names}
    path = write_config(
        tmp_path,
        "reduced_" + "_".join(names),
        optimize={"variables": variables, "solver": {"multistart": 0}, **optimize},
    )
    return load_config(path)


def test_margin_unknowns_are_the_modes_and_their_bounds_the_band(model):
    """The margin's unknowns at their start are the modal analysis's modes (mu c = omega_i^2), the 42
    equations vanish there, and the side bounds admit them exactly when no mode lies in the band."""
    import casadi as ca
    from scipy.linalg import eigh

    loaded = load_config(OPTIMIZE)
    design = DesignSpace.from_config(loaded.config.optimize, loaded.parameters())
    m = 0.2
    lo_s, hi_s = scaled_band(m)  # closed form: 2 (1 -+ m)^2 / ((1 - m)^2 + (1 + m)^2)
    assert lo_s == pytest.approx(2 * 0.8**2 / (0.8**2 + 1.2**2), rel=1e-15)
    assert hi_s == pytest.approx(2 * 1.2**2 / (0.8**2 + 1.2**2), rel=1e-15)
    p = ca.SX.sym("p", 26)
    pencil = ca.Function("pencil", [p], [ca.horzcat(*scaled_pencil(model, p, m))])
    checked = clear = 0
    for z in design.samples(40, seed=3):
        params = design.parameters(design.from_scaled(z))
        lam = (2 * np.pi * np.asarray(modal_analysis(model, params).natural_frequencies_hz)) ** 2
        lo, hi = band(params.omega, m)
        c = (lo + hi) / 2
        MK = np.array(pencil(params.vector()))
        Mt, Kt = MK[:, :6], MK[:, 6:]
        mu, W = eigh(Kt, Mt)
        np.testing.assert_allclose(mu * c, np.sort(lam), rtol=1e-9)
        np.testing.assert_allclose(W.T @ Mt @ W, np.eye(6), atol=1e-10)
        np.testing.assert_allclose(W.T @ Kt @ W, np.diag(mu), atol=1e-10 * mu.max())
        lb, ub = side_bounds(mu, m)
        outside = bool(np.all((lam <= lo) | (lam >= hi)))
        assert bool(np.all((lb <= mu) & (mu <= ub))) == outside
        checked += 1
        clear += outside
    assert checked == 40 and 0 < clear < 40  # both kinds of design were sampled


def test_side_choices_put_the_modes_in_the_band_on_each_side():
    """Nearer sides first; then, for the modes inside the band, all below, all above, the mixed choices;
    no choice twice, and the modes outside the band keep their side in every choice."""
    lo, hi = scaled_band(0.2)
    mu = np.array([0.1, 0.9, 1.1, 3.0])  # modes 1 and 2 inside the band (lo 0.615, hi 1.385)
    choices = side_choices(mu, 0.2)
    above = [np.isfinite(lb) for lb, _ub in choices]
    assert [tuple(a) for a in above] == [
        (False, False, True, True),
        (False, False, False, True),
        (False, True, True, True),
        (False, True, False, True),
    ]
    for (lb, ub), a in zip(choices, above):
        np.testing.assert_array_equal(lb, np.where(a, hi, -np.inf))
        np.testing.assert_array_equal(ub, np.where(a, np.inf, lo))
    assert len(side_choices(np.array([0.1, 0.5, 2.0]), 0.2)) == 1  # none in the band: one choice


def test_one_variable_optimum_matches_a_fine_scan(tmp_path, optimize_variables, model):
    """kz alone: the best along amplitude sits on the margin (a mode at exactly 1.2 f_drive); a scan agrees."""
    loaded = _reduced(tmp_path, optimize_variables, ["kz"], path="harmonic")
    result = run_optimization(loaded)
    kz_opt = result.final.values[0]
    opt = loaded.config.optimize
    base = loaded.parameters()
    points = surface_points(base, (5, 5))
    from vsopt.analysis.harmonic import build_harmonic_function

    hf = build_harmonic_function(model)
    grid = np.linspace(opt.variables["kz"].lower, opt.variables["kz"].upper, 1501)
    best, best_kz = -np.inf, None
    for kz in grid:
        p = base.replace(kz=kz)
        f = np.asarray(modal_analysis(model, p).natural_frequencies_hz)
        fe = p.omega / (2 * np.pi)
        s = sieve_from_harmonic(model, harmonic_response(hf, p), p, points).aggregates
        feasible = (
            np.all(np.abs(f - fe) >= 0.2 * fe)
            and s["transverse_ratio_max"] <= 0.05
            and s["ellipticity_max"] <= 0.05
            and s["along_spread"] <= 0.10
        )
        if feasible and s["along_mean"] > best:
            best, best_kz = s["along_mean"], kz
    step = grid[1] - grid[0]
    assert abs(kz_opt - best_kz) <= step, f"optimizer kz = {kz_opt:.1f}, scan {best_kz:.1f} (step {step:.1f})"
    assert result.final.metrics["along_mean"] >= best * (1 - 1e-9)
    # the active constraint in closed form: one natural frequency at (1 + 0.2) f_drive, up to the interior
    # point's offset on the feasible side: IPOPT stops when every bound's multiplier x slack is <= tol, so
    # the active mode's scaled eigenvalue mu lies at most tol / |multiplier| above its bound mu_hi, and
    # f / f_drive = (1 + m) sqrt(mu / mu_hi) at most (1 + m) tol / (2 mu_hi |multiplier|) above 1 + m
    from vsopt.optimize.paths import HarmonicPath
    from vsopt.optimize.problem import DesignProblem

    nlp = DesignProblem(model, result.design, opt, HarmonicPath(model, points)).nlp  # same structure, same slices
    sl = nlp.slices(nlp.variables)["mode_eigenvalues"]
    a = result.final.best
    k = int(np.argmax(np.abs(a.lam_x[sl])))
    mu_hi = scaled_band(0.2)[1]
    assert a.bounds["lbx"][sl][k] == mu_hi  # the binding mode is held above the band
    offset = 1.2 * opt.solver.tol / (2 * mu_hi * abs(a.lam_x[sl][k]))
    rel = np.array(result.verification["frequency_margin"]["relative_distance"])
    assert 0 <= rel[np.argmin(np.abs(rel - 0.2))] - 0.2 <= offset, (rel, offset)
    assert result.verified


@pytest.fixture(scope="module")
def two_paths(tmp_path_factory, optimize_variables):
    tmp = tmp_path_factory.mktemp("paths")
    out = {}
    for tr, n in (("collocation", None), ("shooting", 10)):
        loaded = _reduced(tmp, optimize_variables, ["kz", "beta"], periodic={"transcription": tr, "intervals": n})
        out[tr] = run_optimization(loaded)
    return out


def test_collocation_and_shooting_agree_on_the_optimum(two_paths):
    """Same NLP, two transcriptions of the orbit. The objective is flat near its optimum
    (second order), so designs agree to about the square root of the objective agreement."""
    c, s = two_paths["collocation"].final, two_paths["shooting"].final
    dj = abs(c.best.objective / s.best.objective - 1)
    assert dj < 1e-6, f"objectives differ by {dj:.2e}"
    dz = np.abs(c.design.to_scaled(c.values) - s.design.to_scaled(s.values)).max()
    assert dz < 10 * np.sqrt(max(dj, 1e-12)) + 1e-4, f"designs differ by {dz:.2e} of the bound range"


def test_periodic_optima_agree_with_time_simulation_and_the_harmonic_optimum(two_paths):
    for r in two_paths.values():
        v = r.verification
        assert v["passed"], v
        assert v["differences"]["along_mean_rel"] < 1e-6
        h, p = r.solutions["harmonic"], r.solutions["periodic"]
        angles = max(p.amplitude[c] for c in ("psi", "theta", "phi"))
        # the harmonic path leaves out terms of the order of the angles
        assert abs(p.metrics["along_mean"] / h.metrics["along_mean"] - 1) < angles


def test_infeasible_bounds_are_a_result_confirmed_by_20_starts(tmp_path, optimize_variables, model):
    """kz within +-5 % of the paper's value cannot lift the z mode (17.5 Hz) out of the 20 % band: not an
    error but an infeasible result, after the one configured start was joined by 19 seeded ones, all
    infeasible; the closest design and the limits it misses are evaluated on the design alone."""
    loaded = _reduced(tmp_path, {"kz": {"lower": "180000 N/m", "upper": "200000 N/m"}}, ["kz"], path="harmonic")
    r = run_optimization(loaded, baseline=False)
    assert r.status == "infeasible" and r.infeasible and not r.verified
    assert r.optimized is None and r.verification is None
    sol = r.final
    assert sol.status == "infeasible"
    assert len(sol.attempts) == loaded.config.optimize.solver.confirm_infeasible == 20
    assert all(a.infeasible for a in sol.attempts)
    assert 180e3 * (1 - 1e-8) <= sol.values[0] <= 200e3 * (1 + 1e-8)
    # the misses by a second method: the modal analysis and the harmonic sieve of that design
    p = sol.parameters()
    f = np.asarray(modal_analysis(model, p).natural_frequencies_hz)
    fe = p.omega / (2 * np.pi)
    rel = np.min(np.abs(f - fe) / fe)
    fm = sol.misses["frequency_margin"]
    assert fm["missed"] and fm["value"] == pytest.approx(rel, rel=1e-9)
    assert fm["excess"] == pytest.approx(1 - rel / 0.2, rel=1e-9)
    from vsopt.analysis.harmonic import build_harmonic_function

    s = sieve_from_harmonic(
        model, harmonic_response(build_harmonic_function(model), p), p, surface_points(p, (5, 5))
    ).aggregates
    tr = sol.misses["transverse_ratio"]
    assert tr["value"] == pytest.approx(s["transverse_ratio_max"], rel=1e-9)
    assert tr["missed"] == (s["transverse_ratio_max"] > 0.05)
    # no start's design comes closer than the reported one (the least worst excess)
    from vsopt.optimize.limits import limit_misses, worst_excess

    points = surface_points(p, (5, 5))
    worst = [
        worst_excess(
            limit_misses(
                model, a.design.parameters(a.design.from_scaled(a.x[:1])), points, loaded.config.optimize.limits
            )
        )
        for a in sol.attempts
    ]
    assert worst_excess(sol.misses) == pytest.approx(min(worst), rel=1e-12)


def test_a_single_infeasible_start_is_not_a_verdict(tmp_path):
    """Issue 9: one start calls some feasible cases infeasible. In this case (problem 2 of
    benchmarks/bench_robustness.py) the config's start ends at a point of local infeasibility, side
    choices included, while other starts find designs: the optimizer tries more seeded starts before
    it concludes anything, and the result is the verified optimum. (Problem 13, this test's case before
    the harmonic response became NLP unknowns, now converges from its first start.)"""
    cfg = write_config(
        tmp_path,
        "one_start",
        parameters={"M": "63.1498 kg", "ky5": "26811.0 N/m", "beta": "34.2474 deg"},
        drive={"omega": "96.7287 rad/s"},
        optimize={
            "variables": {
                "ky": {"lower": "2287.19 N/m", "upper": "6611.30 N/m"},
                "kz": {"lower": "61677.3 N/m", "upper": "359373 N/m"},
                "kz5": {"lower": "32824.3 N/m", "upper": "192045 N/m"},
                "z5": {"lower": "-0.375258 m", "upper": "-0.262011 m"},
                "beta": {"lower": "0.890841 rad", "upper": "1.44271 rad"},
            },
            "path": "harmonic",
            "solver": {"multistart": 0},
        },
    )
    r = run_optimization(load_config(cfg), baseline=False)
    attempts = r.final.attempts
    assert attempts[0].infeasible  # the single start alone would have called the case infeasible
    assert r.status == "optimal" and r.verified
    assert 1 < len(attempts) <= 20 and attempts[-1].success and all(a.infeasible for a in attempts[:-1])


def test_an_inconclusive_start_does_not_end_the_confirmation():
    """A start at the iteration limit settles nothing: after a start reported local infeasibility, the
    confirmation goes on through it (problem 19 of benchmarks/bench_robustness.py: 19 starts infeasible, one at
    the iteration limit, reported infeasible with the closest design rather than failed); the verdict needs
    at least half of the starts conclusive."""
    from types import SimpleNamespace

    from vsopt.optimize.problem import ITERATION_LIMIT, confirming, infeasible_verdict

    def start(status):
        return SimpleNamespace(success=status == "ok", infeasible=status == "inf", status=status)

    assert confirming([start("inf"), start(ITERATION_LIMIT)])
    assert confirming([start(ITERATION_LIMIT), start("inf")])
    assert not confirming([start(ITERATION_LIMIT)])  # no start concluded anything: a failure, not a verdict
    assert not confirming([start("inf"), start("ok")])
    assert not confirming([start("inf"), start("Restoration_Failed")])
    # the verdict needs most starts conclusive: 19 infeasible and one at the limit (problem 19) is infeasible,
    # one infeasible among 19 at the limit is a failure
    assert infeasible_verdict([start("inf")] * 19 + [start(ITERATION_LIMIT)])
    assert not infeasible_verdict([start("inf")] + [start(ITERATION_LIMIT)] * 19)
    assert infeasible_verdict([start("inf"), start(ITERATION_LIMIT)])  # half
    assert infeasible_verdict([start("inf")])  # confirm_infeasible: 1 asks for no more


def test_iteration_limit_is_a_failure_with_the_last_iterate(tmp_path, optimize_variables):
    loaded = _reduced(
        tmp_path, optimize_variables, list(optimize_variables), path="harmonic", solver={"max_iter": 3, "multistart": 0}
    )
    with pytest.raises(
        OptimizationError, match=r"did not converge.*Maximum_Iterations_Exceeded.*last iterate \(SI\): ky = "
    ):
        run_optimization(loaded)


def test_one_built_problem_serves_other_cases(tmp_path, optimize_variables, model):
    """Fixed parameters and bounds are NLP parameters: solving a changed case with the built
    problem equals building the problem for that case."""
    from vsopt.optimize.paths import HarmonicPath
    from vsopt.optimize.problem import DesignProblem

    loaded = _reduced(tmp_path, optimize_variables, ["ky", "kz", "kz5"], path="harmonic")
    opt = loaded.config.optimize
    params = loaded.parameters()
    points = surface_points(params, (5, 5))
    design = DesignSpace.from_config(opt, params)
    built = DesignProblem(model, design, opt, HarmonicPath(model, points))
    case = design.with_values(fixed=params.replace(beta=np.radians(20), M=70.0), upper=design.upper * 0.9)
    fresh = DesignProblem(model, case, opt, HarmonicPath(model, points))
    a = built.solve(built.start(case), case=case)
    b = fresh.solve(fresh.start())
    assert a.success and b.success
    np.testing.assert_allclose(a.x, b.x, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(built.solution(a, (a,)).values, fresh.solution(b, (b,)).values, rtol=1e-9)


def test_amplitude_and_foundation_force_limits_bind(tmp_path, optimize_variables, model, harmonic_fn):
    """Limits below the unconstrained optimum's values are met with equality at the new optimum."""
    free = run_optimization(_reduced(tmp_path, optimize_variables, ["ky", "kz", "ky5"], path="harmonic"))
    p = free.final.parameters()
    M, C, K, _f = model.linearize(p)
    X = harmonic_response(harmonic_fn, p).X
    Fc = ((K + 1j * p.omega * C) @ X)[:3]
    t = np.linspace(0, 2 * np.pi, 20001)
    force = np.linalg.norm(np.real(np.outer(np.exp(1j * t), Fc)), axis=1).max()  # peak of the resultant
    y_amp = abs(X[1])
    limits = {"foundation_force": f"{0.9 * force} N", "amplitude": {"y": f"{0.95 * y_amp * 1e3} mm"}}
    bound = run_optimization(
        _reduced(tmp_path, optimize_variables, ["ky", "kz", "ky5"], path="harmonic", limits=limits)
    )
    q = bound.final.parameters()
    M, C, K, _f = model.linearize(q)
    X = harmonic_response(harmonic_fn, q).X
    Fq = np.linalg.norm(np.real(np.outer(np.exp(1j * t), ((K + 1j * q.omega * C) @ X)[:3])), axis=1).max()
    assert Fq <= 0.9 * force * (1 + 1e-6) and abs(X[1]) <= 0.95 * y_amp * (1 + 1e-6)
    # at least one of them binds (the optimum wants more amplitude, which needs more force)
    assert min(abs(Fq / (0.9 * force) - 1), abs(abs(X[1]) / (0.95 * y_amp) - 1)) < 1e-5
    assert bound.final.metrics["along_mean"] < free.final.metrics["along_mean"]


def test_periodic_path_alone_finds_the_harmonic_optimum_up_to_nonlinear_terms(tmp_path, optimize_variables):
    h = run_optimization(_reduced(tmp_path, optimize_variables, ["kz"], path="harmonic"))
    p = run_optimization(_reduced(tmp_path, optimize_variables, ["kz"], path="periodic"))
    assert list(p.solutions) == ["periodic"] and p.verified
    angles = max(p.final.amplitude[c] for c in ("psi", "theta", "phi"))
    assert abs(p.final.best.objective / h.final.best.objective - 1) < angles
    assert abs(p.final.values[0] / h.final.values[0] - 1) < angles


def test_a_failed_warm_refinement_falls_back_to_the_design_alone(tmp_path, optimize_variables):
    """The periodic refinement's warm start (the harmonic optimum's multipliers) made to fail (its solver
    limited to one iteration): the refinement is solved again from the design alone with the fallback's own
    options (no warm-start keys left over), converges to the warm refinement's optimum, says so, and keeps
    the failed attempt."""
    from vsopt.analysis.sieve import surface_points
    from vsopt.optimize.ipopt import FALLBACK_MU
    from vsopt.optimize.problem import COLD_START, WARM_START
    from vsopt.optimize.run import model_variant, problem_for
    from vsopt.workspace import Workspace

    loaded = _reduced(tmp_path, optimize_variables, ["ky", "kz"], path="harmonic+periodic")
    opt, params = loaded.config.optimize, loaded.parameters()
    ws = Workspace()
    model = ws.model(model_variant(loaded))
    design = DesignSpace.from_config(opt, params)
    points = surface_points(params, (5, 5))
    harmonic = problem_for(ws, model, design, opt, "harmonic", points, warm=False).run(design, opt.solver)
    periodic = problem_for(ws, model, design, opt, "periodic", points, warm=True)
    assert not any(k.startswith("ipopt.warm_start") for k in periodic.cold_options)
    assert periodic.cold_options["ipopt.mu_init"] == FALLBACK_MU
    warm = periodic.refine(harmonic)
    assert warm.success and warm.start == WARM_START and len(warm.attempts) == 1
    periodic.solver = periodic.solver_with("one_iteration", **{"ipopt.max_iter": 1})
    cold = periodic.refine(harmonic)
    assert cold.start == COLD_START and cold.success
    assert [a.success for a in cold.attempts] == [False, True]
    assert cold.attempts[0].status == "Maximum_Iterations_Exceeded"
    # the same optimum: both converged to IPOPT's tol (1e-8) on the same NLP
    assert cold.best.objective == pytest.approx(warm.best.objective, rel=1e-7)


def test_written_margin_allows_the_rounding_and_no_more(tmp_path, optimize_variables, model):
    """kz alone puts a mode on the 20 % band edge. The written design (6 significant digits) may move it by
    the rounding: allowed, within the first-order bound; a design moved 1e-4 (an export error, far beyond what
    6 digits can do) pushes the mode into the band on one side: refused."""
    from types import SimpleNamespace

    from vsopt.analysis.modal import modal_analysis
    from vsopt.config.units import WRITTEN_DIGITS
    from vsopt.optimize.run import run_optimization, written_margin_check

    loaded = _reduced(tmp_path, optimize_variables, ["kz"], path="harmonic")
    r = run_optimization(loaded, baseline=False)
    final = r.final
    m = loaded.config.optimize.limits.frequency_margin
    written = written_margin_check(final, r.optimized, m, model)
    assert written["passed"] and written["rounding_shift"] <= written["rounding_bound"]
    assert written["rounding_bound"] > 0  # the edge mode moves with kz
    kz = final.values[0]
    assert float(f"{kz:.{WRITTEN_DIGITS}g}") != kz  # the figure written is a rounding
    verdicts = []
    for sign in (1, -1):
        params = final.design.parameters(np.array([kz * (1 + sign * 1e-4)]))
        moved = SimpleNamespace(modal=modal_analysis(model, params), params=params)
        verdicts.append(written_margin_check(final, moved, m, model)["passed"])
    assert verdicts.count(False) == 1  # into the band on one side, away from it on the other
