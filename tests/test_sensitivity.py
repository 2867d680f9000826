"""Sensitivities: exact derivatives vs finite differences, closed forms, vectorized vs loop,
Sobol' indices of a known zero effect, the optimum's sensitivity vs an independent closed form."""

import json

import numpy as np
import pytest
from conftest import OPTIMIZE, unit_problems, write_config

from vsopt.analysis.sieve import surface_points
from vsopt.cli import main
from vsopt.config import load_config
from vsopt.config.schema import SensitivitySettings
from vsopt.model.parameters import PARAMETER_INDEX, PARAMETER_NAMES, PARAMETER_UNITS
from vsopt.optimize.ipopt import warm_restart_options
from vsopt.sensitivity.local import local_sensitivity, normalization
from vsopt.sensitivity.outputs import UNITS, OutputModel
from vsopt.sensitivity.units import normalized_unit
from vsopt.sensitivity.variance import parameter_ranges, sobol_indices

STIFFNESS = ("kx", "ky", "kz", "kx5", "ky5", "kz5")
INERTIA = ("M", "Jx1", "Jy1", "Jz1")


@pytest.fixture(scope="module")
def tilted():
    """The paper's design at beta = 20 deg: no symmetry, so every metric is smooth in every parameter."""
    loaded = load_config(OPTIMIZE)
    return loaded, loaded.parameters().replace(beta=np.radians(20))


@pytest.fixture(scope="module")
def outputs(model, tilted):
    loaded, params = tilted
    return OutputModel(model, surface_points(params, (5, 5)), loaded.config.optimize.objective)


def test_exact_derivatives_match_central_differences(outputs, tilted):
    _, params = tilted
    p = params.vector()
    y, J = outputs.values_and_jacobian(p)
    worst = 0.0
    for k, name in enumerate(PARAMETER_NAMES):
        # h = 1e-4 relative: truncation (h^2 ~ 1e-8) stays below the rounding of the eigen-solver
        # and of max - min, which grows as 1/h (measured: 1e-6 at h = 1e-4, 6e-4 at h = 1e-6)
        h = 1e-4 * (abs(p[k]) if p[k] != 0 else 1e-2)
        e = np.zeros_like(p)
        e[k] = h
        fd = (outputs.evaluate_loop(p + e)[0] - outputs.evaluate_loop(p - e)[0]) / (2 * h)
        # |FD - AD| <= 1e-4 |AD| (truncation) + rounding: the outputs are rounded to ~2e-14 relative
        # (eigen-solver, max - min; measured), 1e-12 |y| over h covers it fifty times
        bound = 1e-4 * np.abs(J[:, k]) + 1e-12 * np.abs(y) / h
        err = np.max(np.abs(fd - J[:, k]) / bound)
        worst = max(worst, err)
        assert err < 1, f"d/d{name}: |FD - AD| is {err:.2f} of its bound"
    assert worst > 0  # the comparison compared something


def test_frequency_elasticities_follow_dimensional_analysis(outputs, tilted):
    """Scaling every stiffness by s scales every frequency by sqrt(s); every inertia by s, by 1/sqrt(s)."""
    loc = local_sensitivity(outputs, tilted[1])
    for i in range(6):
        row = loc.normalized[loc.outputs.index(f"f{i + 1}")]
        assert sum(row[PARAMETER_INDEX[n]] for n in STIFFNESS) == pytest.approx(0.5, abs=1e-9)
        assert sum(row[PARAMETER_INDEX[n]] for n in INERTIA) == pytest.approx(-0.5, abs=1e-9)
        for n in ("bx", "by", "bz", "bx5", "by5", "bz5", "m_d", "e", "omega"):
            assert abs(row[PARAMETER_INDEX[n]]) < 1e-12  # undamped frequencies ignore damping and drive


def test_steady_elasticities_closed_form(outputs, tilted):
    """The linear response is proportional to the force m_d e w^2: amplitude elasticity 1, ratios 0."""
    loc = local_sensitivity(outputs, tilted[1])
    for n in ("m_d", "e"):
        k = PARAMETER_INDEX[n]
        assert loc.normalized[loc.outputs.index("along_mean"), k] == pytest.approx(1.0, abs=1e-9)
        for o in ("transverse_ratio_max", "ellipticity_max", "along_spread"):
            assert abs(loc.normalized[loc.outputs.index(o), k]) < 1e-8
    assert loc.units[PARAMETER_INDEX["beta"]] == "1/deg" and loc.units[PARAMETER_INDEX["z5"]] == "1/mm"


def test_vectorized_evaluation_equals_the_per_sample_loop(outputs, tilted):
    p = tilted[1].vector()
    P = p * (1 + 0.2 * np.random.default_rng(5).uniform(-1, 1, size=(40, p.size)))
    np.testing.assert_allclose(outputs.evaluate(P), outputs.evaluate_loop(P), rtol=1e-10, atol=1e-15)


def test_sobol_finds_that_damping_does_not_move_natural_frequencies(outputs, tilted):
    s = SensitivitySettings(parameters=["M", "kz", "bz", "by"], samples=256, bootstrap=50)
    ranges = parameter_ranges(s, tilted[1])
    sob = sobol_indices(outputs, tilted[1], ranges, s)["indices"]
    for f in ("f1", "f2", "f3"):
        assert abs(sob[f]["ST"]["bz"]) < 1e-12 and abs(sob[f]["ST"]["by"]) < 1e-12
    assert sob["f2"]["ST"]["kz"] > 0.1 and sob["f2"]["ST"]["M"] > 0.1
    # reproducible: the same seed gives the same indices and intervals, whatever ran before
    np.random.seed(123)
    again = sobol_indices(outputs, tilted[1], ranges, s)["indices"]
    assert again == sob


def test_optimum_sensitivity_matches_the_band_edge_closed_form(tmp_path, model, optimize_variables):
    """kz alone: the optimum puts a mode exactly on the 20 % band edge, so kz* moves with M such that
    that frequency stays put: dkz*/dM = -(df/dM)/(df/dkz), from the eigenvalue derivatives."""
    from vsopt.sensitivity.optimum import optimum_sensitivity

    cfg = write_config(
        tmp_path,
        "kz_only",
        optimize={"variables": {"kz": optimize_variables["kz"]}, "path": "harmonic", "solver": {"multistart": 0}},
    )
    loaded = load_config(cfg)
    sens = optimum_sensitivity(loaded, model)
    params = sens.solution.parameters()
    out = OutputModel(model, surface_points(params, (5, 5)), loaded.config.optimize.objective)
    y, J = out.values_and_jacobian(params.vector())
    fe = params.omega / (2 * np.pi)
    f = y[-6:]
    mode = int(np.argmin(np.abs(f - 1.2 * fe)))
    # the margin is the active constraint: the mode on the band edge, up to the interior point's offset on the
    # feasible side (IPOPT stops when multiplier x slack <= tol: the scaled eigenvalue mu lies at most
    # tol / |multiplier| above its bound mu_hi, f / f_drive at most 1.2 tol / (2 mu_hi |multiplier|) above 1.2)
    from vsopt.optimize.margin import scaled_band

    a = sens.solution.best
    mu_hi = scaled_band(0.2)[1]
    held = np.flatnonzero(a.bounds["lbx"] == mu_hi)  # the modes held above the band
    lam = np.abs(a.lam_x[held]).max()
    offset = 1.2 * loaded.config.optimize.solver.tol / (2 * mu_hi * lam)
    assert 0 <= f[mode] / fe - 1.2 <= offset, (f[mode] / fe - 1.2, offset)
    dfd = J[-6 + mode]
    expected = -dfd[PARAMETER_INDEX["M"]] / dfd[PARAMETER_INDEX["kz"]]
    got = sens.d_design[0, sens.parameters.index("M")]
    assert got == pytest.approx(expected, rel=1e-3)
    # the drive frequency moves the band edge: df/dkz dkz = 1.2 / (2 pi) domega
    got_w = sens.d_design[0, sens.parameters.index("omega")]
    assert got_w == pytest.approx(1.2 / (2 * np.pi) / dfd[PARAMETER_INDEX["kz"]], rel=1e-3)


def test_optimum_objective_sensitivity_matches_reoptimization(model):
    """dJ*/dp from the envelope theorem vs re-optimizing with p perturbed (from the converged optimum)."""
    import casadi as ca

    from vsopt.sensitivity.optimum import optimum_sensitivity

    loaded = load_config(OPTIMIZE)
    sens = optimum_sensitivity(loaded, model)
    sol = sens.solution
    assert sens.undetermined == ("kz5",)  # beta = 0: the drive does not excite what kz5 holds
    from vsopt.optimize.paths import HarmonicPath
    from vsopt.optimize.problem import DesignProblem

    pr = DesignProblem(
        model, sol.design, loaded.config.optimize, HarmonicPath(model, surface_points(sol.design.fixed, (5, 5)))
    )
    warm = ca.nlpsol("warm", "ipopt", pr.nlp_dict, warm_restart_options(pr.options))
    a = sol.best
    for name in ("M", "m_d", "by", "omega"):
        k = PARAMETER_INDEX[name]
        h = 1e-4 * getattr(sol.design.fixed, name)
        J = []
        for s in (1, -1):
            P = sol.design.nlp_parameters()
            P[k] += s * h
            r = warm(x0=a.x, lam_x0=a.lam_x, lam_g0=a.lam_g, p=P, **a.bounds)  # the solve's own side bounds
            assert warm.stats()["success"]
            J.append(float(r["f"]))
        fd = (J[0] - J[1]) / (2 * h)
        got = sens.d_objective[sens.parameters.index(name)]
        assert got == pytest.approx(fd, rel=1e-5, abs=1e-10), name


@pytest.fixture(scope="module")
def sensitivity_report(tmp_path_factory):
    """`vsopt sensitivity` of the optimize config, small: its report folder."""
    out = tmp_path_factory.mktemp("sensitivity") / "sens"
    assert main(["sensitivity", str(OPTIMIZE), "--samples", "64", "--out", str(out), "--quiet"]) == 0
    return out


def test_cli_writes_a_self_contained_report(sensitivity_report):
    out = sensitivity_report
    for f in (
        "report.md",
        "report.html",
        "sensitivity.json",
        "elasticities.csv",
        "sobol.csv",
        "morris.csv",
        "tornado.csv",
        "optimum.csv",
        "elasticities.png",
        "sobol.png",
        "optimum.png",
        "tornado_along_mean.png",
    ):
        assert (out / f).stat().st_size > 0, f
    page = (out / "report.html").read_text()
    # self-contained: images embedded, nothing loaded from outside (plotly.js is embedded and names URLs in its
    # own source, so the page is opened in a browser with its requests observed: tests/test_html_report.py)
    assert page.count("data:image/png;base64,") >= 8 and "<script src" not in page and "<link" not in page
    s = json.loads((out / "sensitivity.json").read_text())
    assert {"local", "sobol", "morris", "tornado", "optimum", "findings"} <= set(s)
    assert len(s["findings"]) >= 4 and "transverse ratio" in " ".join(s["findings"])
    rows = (out / "elasticities.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 26


@pytest.mark.parametrize(
    "section, args, expected",
    [
        ({"parameters": ["kyy"]}, [], ["sensitivity.parameters", "unknown parameter 'kyy'", "did you mean 'ky'"]),
        ({"samples": 1000}, [], ["sensitivity", "power of 2"]),
        ({"parameters": ["beta", "ky"]}, [], ["beta is 0", "sensitivity.ranges.beta"]),
        ({"ranges": {"ky": ["2 kN/m", "1 kN/m"]}}, [], ["sensitivity.ranges", "must be below"]),
        (None, ["--samples", "100"], ["--samples", "power of 2"]),
    ],
)
def test_bad_sensitivity_input_exits_2(tmp_path, capsys, section, args, expected):
    cfg = write_config(tmp_path, "bad", **({"sensitivity": section} if section is not None else {}))
    assert main(["sensitivity", str(cfg), "--out", str(tmp_path / "out"), "--quiet", *args]) == 2
    err = capsys.readouterr().err
    for text in expected:
        assert text in err, (text, err)
    assert "Traceback" not in err and not (tmp_path / "out").exists()


def test_sobol_estimator_is_salibs_and_the_ishigami_closed_form():
    """The count-weighted bootstrap (variance.sobol_first_total) against SALib's own analysis of the same
    sample and resamples: the same numbers to rounding (the sums run in another order); and both against
    the Ishigami function's closed-form indices (a = 7, b = 0.1: S1 = 0.3139, 0.4424, 0; ST = 0.5576,
    0.4424, 0.2437), within the 95 % bootstrap interval's half-width times 2."""
    from SALib.analyze import sobol as salib_analyze
    from SALib.sample import sobol as salib_sample

    from vsopt.sensitivity.variance import sobol_first_total

    problem = {"num_vars": 3, "names": ["x1", "x2", "x3"], "bounds": [[-np.pi, np.pi]] * 3}
    X = salib_sample.sample(problem, 2048, calc_second_order=False, seed=3)
    Y = np.sin(X[:, 0]) + 7 * np.sin(X[:, 1]) ** 2 + 0.1 * X[:, 2] ** 4 * np.sin(X[:, 0])
    ref = salib_analyze.analyze(problem, Y, calc_second_order=False, num_resamples=200, conf_level=0.95, seed=3)
    got = sobol_first_total(Y, 3, 200, 0.95, 3)
    for k in ("S1", "ST", "S1_conf", "ST_conf"):
        np.testing.assert_allclose(got[k], ref[k], rtol=1e-11, atol=1e-15)
    pi4 = np.pi**4
    var = 0.5 + 7**2 / 8 + 0.1 * pi4 / 5 + 0.1**2 * pi4**2 / 18
    s1 = np.array([0.5 * (1 + 0.1 * pi4 / 5) ** 2, 7**2 / 8, 0.0]) / var
    st = s1 + np.array([1, 0, 1]) * 0.1**2 * pi4**2 * (1 / 18 - 1 / 50) / var
    assert np.all(np.abs(got["S1"] - s1) <= 2 * got["S1_conf"])
    assert np.all(np.abs(got["ST"] - st) <= 2 * got["ST_conf"])


def test_every_number_of_sensitivity_json_has_a_unit(sensitivity_report):
    from vsopt.config.units import registry

    s = json.loads((sensitivity_report / "sensitivity.json").read_text())
    assert unit_problems(s) == []
    units = s["units"]
    # an output per a parameter, from the metric and parameter tables
    assert units["local.derivatives_si.f2.ky"] == "Hz/(N/m)" and units["local.derivatives_si.along_mean.M"] == "m/kg"
    assert units["local.derivatives_si.along_mean.Jx1"] == "m/(kg*m^2)"
    assert (
        units["optimum.derivatives_si.ky.M"] == "N/m/kg" and units["optimum.derivatives_si.objective.kx"] == "1/(N/m)"
    )
    # normalized: elasticities are dimensionless, angles and coordinates per degree and per millimetre
    assert units["local.normalized.along_mean.ky"] == "1" and units["local.normalized.f2.beta"] == "1/deg"
    assert units["local.normalized.along_mean.z5"] == "1/mm" and units["optimum.normalized.objective.M"] == "1"
    assert units["tornado.f2.low.ky"] == "Hz" and units["morris.indices.along_mean.mu_star.ky"] == "m"
    assert units["sobol.indices.f2.ST.ky"] == "1" and units["ranges.ky"] == "N/m" and units["optimum.design.z5"] == "m"
    assert units["settings.samples"] == "1" and units["time_s.optimum"] == "s"
    # dimensional analysis: derivative x parameter / quantity is a plain number, for every derivative
    ureg = registry()
    for key, unit in units.items():
        block, kind, *rest = key.split(".")
        if kind == "derivatives_si":
            quantity, parameter = rest
            q_unit = UNITS.get(quantity) or PARAMETER_UNITS[quantity]
            ratio = ureg.Quantity(1, unit) * ureg.Quantity(1, PARAMETER_UNITS[parameter]) / ureg.Quantity(1, q_unit)
            assert ratio.dimensionless, (key, unit)


def test_a_sensitivity_to_a_zero_parameter_is_per_its_si_unit():
    label, size = normalization("bx", 0.0)  # a damping of zero: no relative change of it
    assert size == 1.0 and normalized_unit("bx", label) == "1/(N*s/m)"
    assert normalized_unit("ky", normalization("ky", 1e5)[0]) == "1"


THROW = OPTIMIZE.parent / "optimize_throw.yaml"
#: optimize_throw.yaml made small: 2 x 2 sieve points, one start, few samples (the settings by --set)
THROW_SMALL = {
    "sieve.grid": "[2, 2]",
    "optimize.solver.multistart": "0",
    "sensitivity.morris_trajectories": "4",
    "sensitivity.bootstrap": "10",
}


def test_sensitivity_of_a_transport_problem(tmp_path, capsys):
    """`vsopt sensitivity` of optimize_throw.yaml (objective max_transport): the transport objective is the throw
    solution's, held by the NLP's unknowns, so it is left out of the local and global outputs, and the report says
    why; the optimum's sensitivity covers it, the deck's inclination among the design variables."""
    out = tmp_path / "sens"
    sets = [a for k, v in THROW_SMALL.items() for a in ("--set", f"{k}={v}")]
    assert main(["sensitivity", str(THROW), "--samples", "64", *sets, "--out", str(out), "--quiet"]) == 0
    assert "Traceback" not in capsys.readouterr().err
    s = json.loads((out / "sensitivity.json").read_text())
    assert "objective" not in s["local"]["outputs"] and "objective" not in s["sobol"]["indices"]
    assert any("max_transport" in f and "not among the local and global outputs" in f for f in s["findings"])
    opt = s["optimum"]
    assert "inclination" in opt["design"] and s["units"]["optimum.design.inclination"] == "rad"
    assert opt["objective"] < 0 and s["units"]["optimum.derivatives_si.objective.M"] == "1/kg"
    assert unit_problems(s) == []
    assert "not among the local and global outputs" in (out / "report.md").read_text()


def test_transport_optimum_objective_sensitivity_matches_reoptimization(model):
    """The envelope theorem's dJ*/dp on the transport NLP (its throw unknowns and landing equalities) vs warm
    re-optimizations with p perturbed, as for the amplitude problem."""
    from vsopt.config.overrides import parse_assignment
    from vsopt.optimize.paths import HarmonicPath
    from vsopt.optimize.problem import DesignProblem
    from vsopt.sensitivity.optimum import optimum_sensitivity

    loaded = load_config(THROW).with_overrides(dict(parse_assignment(f"{k}={v}") for k, v in THROW_SMALL.items()))
    sens = optimum_sensitivity(loaded, model)
    sol, opt = sens.solution, loaded.config.optimize
    points = surface_points(loaded.parameters(), loaded.config.sieve.grid, loaded.config.sieve.points)
    pr = DesignProblem(model, sol.design, opt, HarmonicPath(model, points), springs=loaded.config.springs)
    warm = pr.solver_with("check_warm", **warm_restart_options({}))
    a = sol.best
    for name in ("M", "y1", "kx", "omega"):
        k = PARAMETER_INDEX[name]
        h = 1e-4 * getattr(sol.design.fixed, name)
        J = []
        for s in (1, -1):
            P = sol.design.nlp_parameters()
            P[k] += s * h
            r = warm(x0=a.x, lam_x0=a.lam_x, lam_g0=a.lam_g, p=P, **a.bounds)
            assert warm.stats()["success"]
            J.append(float(r["f"]))
        fd = (J[0] - J[1]) / (2 * h)
        got = sens.d_objective[sens.parameters.index(name)]
        assert got == pytest.approx(fd, rel=1e-5, abs=1e-10), name
    # closed form: the eccentricity e is free (off its bounds) and the force is m_d e omega^2, so the optimum takes
    # any m_d by its e and J* does not depend on m_d: zero, to the solver's tolerance (an elasticity below tol)
    assert dict(zip(sol.design.names, sol.active))["e"] is None
    k = sens.parameters.index("m_d")
    assert abs(sens.d_objective[k] * sol.design.fixed.m_d / a.objective) < opt.solver.tol
