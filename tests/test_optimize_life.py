"""The machine-life limits of the optimizer (issue 12, section 4) and the default problem (section 5).

Each limit is made tight enough to bind, and its value at the optimum is compared with a second
evaluation that shares nothing with the NLP's expression of it: the eigen-analysis (isolation
ratio), the foundation module's support forces (transmissibility, foundation force), the closed
form of a single mass under an unbalance force and a fine harmonic sweep (passage).

Tolerances: IPOPT stops at tol = 1e-8 on the scaled constraints; an active inequality is then met
to its complementarity, mu <= tol, i.e. within about 1e-6 relative of its bound
(NOTES-optim, "At an active band edge ..."), hence 1e-5 where a bound is compared.
"""

import numpy as np
import pytest
import yaml
from conftest import ROOT, write_config
from scipy.optimize import minimize_scalar

from vsopt.analysis.foundation import foundation_harmonic
from vsopt.analysis.modal import modal_analysis
from vsopt.analysis.pipeline import build_model
from vsopt.analysis.sieve import surface_points
from vsopt.config.loader import load_config
from vsopt.optimize.design import DesignSpace
from vsopt.optimize.limits import limit_misses, missed
from vsopt.optimize.passage import METHOD_NLP, MODE_OFFSETS, fine_sweep
from vsopt.optimize.paths import HarmonicPath
from vsopt.optimize.problem import DesignProblem
from vsopt.optimize.run import run_optimization

ACTIVE_RTOL = 1e-5


def _problem(tmp_path, name, limits, variables=None, parameters=None, base=None):
    data = yaml.safe_load((base or ROOT / "configs" / "optimize_amplitude.yaml").read_text())
    opt = data["optimize"]
    opt["limits"].update(limits)
    opt["path"] = "harmonic"
    opt["solver"]["multistart"] = 0
    if variables is not None:
        opt["variables"] = variables
    sections = {"optimize": opt}
    if parameters:
        sections["parameters"] = {**data["parameters"], **parameters}
    loaded = load_config(write_config(tmp_path, name, **sections))
    params = loaded.parameters()
    model = build_model(loaded)
    design = DesignSpace.from_config(loaded.config.optimize, params)
    points = surface_points(params, loaded.config.sieve.grid, loaded.config.sieve.points)
    problem = DesignProblem(model, design, loaded.config.optimize, HarmonicPath(model, points))
    return problem, model, loaded


def _solve(problem):
    sol = problem.run()
    assert sol.status == "optimal", f"{sol.best.status}: {sol.best.reason}"
    return sol, sol.parameters()


def test_isolation_ratio_binds_and_matches_the_eigen_analysis(tmp_path):
    # the amplitude optimum has f_drive / f1 = 2.52: a minimum of 4 binds
    problem, model, _ = _problem(tmp_path, "iso", {"isolation_ratio": 4.0})
    _, p = _solve(problem)
    f = modal_analysis(model, p).natural_frequencies_hz
    below = [fn for fn in f if fn < p.omega / (2 * np.pi)]
    ratio = p.omega / (2 * np.pi) / min(below)
    assert ratio == pytest.approx(4.0, rel=ACTIVE_RTOL), f"isolation ratio at the optimum {ratio}"
    assert ratio >= 4.0 * (1 - 1e-6)


def test_transmissibility_and_foundation_force_bind_and_match_the_support_forces(tmp_path):
    # amplitude optimum: transmissibility 0.1975, force 182 N
    problem, model, _ = _problem(tmp_path, "tr", {"transmissibility": 0.1})
    _, p = _solve(problem)
    assert foundation_harmonic(model, p).transmissibility == pytest.approx(0.1, rel=ACTIVE_RTOL)
    problem, model, loaded = _problem(tmp_path, "ff", {"foundation_force": 100.0})
    _, p = _solve(problem)
    F = foundation_harmonic(model, p)
    assert F.resultant == pytest.approx(100.0, rel=ACTIVE_RTOL)
    m = limit_misses(model, p, problem.path.points, loaded.config.optimize.limits)
    assert m["foundation_force"]["value"] == pytest.approx(F.resultant, rel=1e-12)
    per = m["foundation_force"]["per_support_N"]
    assert set(per) == {"spring1", "spring2", "spring3", "spring4", "coupling"}
    assert sum(per.values()) >= F.resultant * (1 - 1e-12)  # the peaks of the parts bound the peak of the sum


# one mass on springs along y (conftest.single_mass): beta 0, coupling at O1, y decoupled with
# k = 4 ky + ky5, c = 4 by + by5; kz raised so that the z and psi modes clear the 20 % margin
SINGLE = {"beta": "0 deg", "r_c": "0 mm", "z5": "0 mm", "kz": "400000 N/m"}
KY = {"ky": {"lower": "1200.25 N/m", "upper": "19204.0 N/m"}}


def _unbalance_peak(p, quantity):
    """sup over 0 < W <= omega of the single mass's response to m_d e W^2, by a bounded scalar search."""
    k, c, M, me = 4 * p.ky + p.ky5, 4 * p.by + p.by5, p.M, p.m_d * p.e

    def value(W):
        den = abs(k - M * W**2 + 1j * c * W)
        return me * W**2 / den * (abs(k + 1j * c * W) if quantity == "passage_force" else 1.0)

    wn = np.sqrt(k / M)
    r = minimize_scalar(lambda W: -value(W), bounds=(0.5 * wn, 1.5 * wn), method="bounded", options={"xatol": 1e-10})
    return float(value(r.x)), float(r.x), value


@pytest.mark.parametrize("quantity, limit", [("passage_amplitude", 6e-3), ("passage_force", 300.0)])
@pytest.mark.parametrize("method", ["resonance", "grid"])
def test_passage_bound_binds_and_matches_the_single_mass_closed_form(tmp_path, quantity, limit, method):
    problem, model, loaded = _problem(
        tmp_path, quantity, {quantity: limit, "passage_method": method}, variables=KY, parameters=SINGLE
    )
    sol, p = _solve(problem)
    nlp = sol.passage[quantity]
    assert nlp["value"] == pytest.approx(limit, rel=ACTIVE_RTOL), f"{quantity} bound not active: {nlp}"
    assert nlp["method"] == METHOD_NLP[method]
    peak, where, value = _unbalance_peak(p, quantity)
    wn = np.sqrt((4 * p.ky + p.ky5) / p.M)
    zeta = (4 * p.by + p.by5) / (2 * np.sqrt((4 * p.ky + p.ky5) * p.M))
    assert nlp["value"] <= peak * (1 + 1e-9)  # both methods bound the sup from below
    if method == "grid":
        # the same grid in the closed form: the NLP's largest grid value to rounding
        grid = max(value(wn * r) for r in MODE_OFFSETS if wn * r <= p.omega)
        assert nlp["value"] == pytest.approx(grid, rel=1e-6)
        # within the grid's spacing (0.01 in r): relative gap <= (0.005/zeta)^2/2
        assert peak / nlp["value"] - 1 <= 0.5 * (0.005 / zeta) ** 2
    else:
        # one mode: the closed form at the single-mode peak wn / sqrt(1 - 2 zeta^2) (or the drive) to rounding
        rd = wn / np.sqrt(1 - 2 * zeta**2)
        assert nlp["value"] == pytest.approx(max(value(rd), value(p.omega)), rel=1e-6)
        if quantity == "passage_amplitude":  # the displacement's exact peak
            assert nlp["value"] == pytest.approx(peak, rel=1e-6)
        else:  # the force peaks a little above: gap 8 zeta^6 to leading order (bounded search, zeta 0.02-0.3: 7.9-9.1)
            assert 1 - nlp["value"] / peak <= 10 * zeta**6
    # the fine sweep (passage.fine_sweep, the report's second method) finds the closed-form peak and its speed
    sweep = fine_sweep(model, p, quantity)
    assert sweep["value"] == pytest.approx(peak, rel=1e-6)
    assert sweep["speed_rad_s"] == pytest.approx(where, rel=2e-4)  # the sweep's spacing near wn: 1e-4 wn
    assert (
        limit_misses(model, p, problem.path.points, loaded.config.optimize.limits)[quantity]["value"] == sweep["value"]
    )


def test_passage_method_must_be_known(tmp_path):
    from vsopt.errors import ConfigError

    data = yaml.safe_load((ROOT / "configs" / "optimize.yaml").read_text())
    data["optimize"]["limits"]["passage_method"] = "peaks"
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match="passage_method") as err:
        load_config(path)
    assert "resonance" in str(err.value) and "grid" in str(err.value)


def test_passage_limits_need_a_frequency_margin(tmp_path):
    from vsopt.errors import ConfigError

    data = yaml.safe_load((ROOT / "configs" / "optimize.yaml").read_text())
    data["optimize"]["limits"]["frequency_margin"] = None
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match="frequency_margin"):
        load_config(path)


def test_default_problem_converges_and_meets_every_limit(tmp_path):
    data = yaml.safe_load((ROOT / "configs" / "optimize.yaml").read_text())
    data["optimize"]["path"] = "harmonic"
    data["optimize"]["solver"]["multistart"] = 0
    path = tmp_path / "optimize.yaml"
    path.write_text(yaml.safe_dump(data))
    loaded = load_config(path)
    res = run_optimization(loaded, baseline=False)
    assert res.status == "optimal" and res.verified, res.verification
    lim = loaded.config.optimize.limits
    m = limit_misses(
        build_model(loaded),
        res.final.parameters(),
        surface_points(res.final.parameters(), loaded.config.sieve.grid, loaded.config.sieve.points),
        lim,
    )
    assert not missed(m), missed(m)
    for name in ("along_mean", "foundation_force", "isolation_ratio", "passage_force", "passage_amplitude"):
        assert name in m, f"the default problem has no {name} limit"
    # the run-down approaches the steady envelope from below and stays within each passage limit
    for q, v in res.verification["passage"].items():
        assert v["run_down"]["peak"] <= v["fine_sweep"]["value"], (q, v)
        assert v["nlp"]["value"] <= v["fine_sweep"]["value"] * (1 + 1e-9)
        # the resonance method's bound (the default) within the verification's tolerance of the fine sweep: the
        # single-mode peaks are exact for the amplitude, 8 zeta^6 low for the force (zeta_1 0.138: 5.5e-5)
        assert v["nlp"]["method"] == METHOD_NLP["resonance"]
        assert v["value"] == v["fine_sweep"]["value"] and v["method"] == v["fine_sweep"]["method"]  # reported: verified
        rtol = loaded.config.optimize.verification.along_rtol
        assert 1 - v["nlp"]["value"] / v["fine_sweep"]["value"] <= rtol, (q, v)
        assert v["passed"] and v["value"] <= v["limit"] * (1 + rtol)


def test_periodic_refinement_keeps_the_foundation_force_limit(tmp_path):
    """The periodic path bounds the first harmonic's peak, as the analysis reports it (not the nodes' largest value,
    which sampled the peak low and let the refined design exceed the limit by 0.2 %)."""
    data = yaml.safe_load((ROOT / "configs" / "optimize_amplitude.yaml").read_text())
    data["optimize"]["limits"]["foundation_force"] = 100.0
    data["optimize"]["solver"]["multistart"] = 0
    data["optimize"]["path"] = "harmonic+periodic"
    path = tmp_path / "ffp.yaml"
    path.write_text(yaml.safe_dump(data))
    loaded = load_config(path)
    res = run_optimization(loaded, baseline=False)
    assert res.status == "optimal" and res.verified
    F = res.optimized.foundation.resultant  # the analysis of the exported design (harmonic)
    assert F == pytest.approx(100.0, rel=ACTIVE_RTOL), f"refined design's force on the foundation {F} N"
