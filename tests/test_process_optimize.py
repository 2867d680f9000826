"""The material in the optimizer (issue 13, section 3): transport objectives, Kv band and transport limits,
the inclination as a design variable, every optimum verified by the particle simulation (b).

Closed form: a purely translational deck (one sieve point at O1 of a machine whose translations decouple from
its rotations: isotropic x-y stiffness, the coupling at O1, no damping) moves along the force, at beta from the
deck; at Kv = sqrt(1 + pi^2) on a horizontal deck its material transports pi g cot(beta) / omega (0.2943 m/s at
beta = 45 deg, omega = 104.72 rad/s). Transport grows with Kv, so maximizing it with the band's max at
sqrt(1 + pi^2), or asking for that transport as a target, must land there. Cross-checks: the NLP's transport
against (a) evaluated separately (the CasADi rootfinder) and against (b).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from markupsafe import escape

import vsopt
from vsopt.analysis.material.deck import KV_ONE_PERIOD, Deck, PointMotion
from vsopt.analysis.material.particle import simulate_particle
from vsopt.analysis.pipeline import model_variant
from vsopt.analysis.sieve import surface_points
from vsopt.config import schema
from vsopt.config.units import to_si
from vsopt.errors import ConfigError
from vsopt.optimize.design import DesignSpace
from vsopt.optimize.material_check import NLP_RTOL, verify_transport
from vsopt.optimize.paths import HarmonicPath
from vsopt.optimize.problem import DesignProblem
from vsopt.workspace import Workspace

ROOT = Path(__file__).resolve().parents[1]
THROW = ROOT / "configs" / "optimize_throw.yaml"
G = 9.81
OMEGA = 104.72


def translational(objective: dict):
    """A machine whose O1 moves along the force: isotropic in x-y, coupling at O1, springs symmetric about it,
    undamped; one sieve point at O1, a horizontal deck, beta = 45 deg, e the only design variable."""
    data = yaml.safe_load(THROW.read_text())
    par = data["parameters"]
    par.update(
        kx="4801 N/m",
        ky="4801 N/m",
        kx5="9996.7 N/m",
        ky5="9996.7 N/m",
        r_c="0 m",
        z5="0 m",
        beta="45 deg",
        **{b: 0.0 for b in ("bx", "by", "bz", "bx5", "by5", "bz5")},
    )
    data["process"]["inclination"] = "0 deg"
    data["sieve"] = {"grid": None, "points": [[0.0, 0.0, 0.0]]}
    opt = data["optimize"]
    opt["variables"] = {"e": {"lower": "1 mm", "upper": "80 mm"}}
    opt["objective"] = objective
    opt["limits"].update(throw_index=[2.0, KV_ONE_PERIOD], frequency_margin=None, max_angle=None)
    opt["solver"]["multistart"] = 0
    return vsopt.load(data)


@pytest.fixture(scope="module")
def workspace():
    return Workspace()


def problem(loaded, workspace):
    cfg = loaded.config
    params = loaded.parameters()
    design = DesignSpace.from_config(cfg.optimize, params, cfg.process)
    model = workspace.model(model_variant(loaded))
    points = surface_points(params, cfg.sieve.grid, cfg.sieve.points)
    return DesignProblem(model, design, cfg.optimize, HarmonicPath(model, points)), design


def test_schema_keeps_the_one_period_throw_index():
    assert schema.KV_ONE_PERIOD == KV_ONE_PERIOD


@pytest.mark.parametrize(
    "objective",
    [
        {"kind": "max_transport"},
        {"kind": "target_transport", "transport_target": float(np.pi * G / OMEGA)},  # cot(45 deg) = 1
    ],
)
def test_translational_deck_lands_on_the_closed_form(objective, workspace):
    loaded = translational(objective)
    pr, design = problem(loaded, workspace)
    sol = pr.run(design)
    assert sol.status == "optimal"
    th = sol.throw
    # the motion is along the force, at 45 deg (a straight path: no damping; no rotation at O1), to the precision
    # of the harmonic response's unknowns: their equations, scaled to order one, hold to IPOPT's tol
    tol = loaded.config.optimize.solver.tol
    a, b = th["a"][0], th["b"][0]
    assert np.linalg.norm(a) <= tol * np.linalg.norm(b)
    assert b[1] / b[0] == pytest.approx(1.0, rel=tol) and abs(b[2]) <= tol * abs(b[0])
    v_exact = np.pi * G / np.tan(np.radians(45)) / OMEGA
    assert v_exact == pytest.approx(0.2943, abs=5e-5)
    # IPOPT holds the band's end to its tolerance (1e-8); the transport's slope there is finite
    assert th["throw_index"][0] == pytest.approx(KV_ONE_PERIOD, rel=1e-7)
    assert th["flight_fraction"][0] == pytest.approx(1.0, rel=1e-7)
    assert th["transport"][0][0] == pytest.approx(v_exact, rel=1e-7)
    assert abs(th["transport"][0][1]) <= 1e-12
    assert th["mean"] == pytest.approx(v_exact, rel=1e-7)
    # the same design by (a) separately and by (b): at this Kv the contact lasts no time, so no slip either
    check = verify_transport(th, loaded.config.process, loaded.config.optimize.verification)
    row = check["per_point"][0]
    assert row["speed_a"] == pytest.approx(v_exact, rel=1e-7)
    assert row["speed_b"] == pytest.approx(v_exact, rel=1e-6)
    assert row["flight_fraction_b"] == pytest.approx(1.0, rel=1e-6)
    assert check["nlp_vs_a_max_rel"] <= NLP_RTOL  # the NLP solved to IPOPT's tol (1e-8), (a) by Newton to rounding
    assert check["passed"], check["verdict"]


def test_nlp_transport_is_a_evaluated_separately_and_b_on_a_rocking_surface(workspace):
    """The optimize_throw problem (3 x 3 points, the inclination a design variable): the NLP's per-point transport
    is (a)'s; (b) with ample friction agrees with (a) to 1e-4 (both model no slip), at mu = 0.5 it does not: the
    optimum is reported as not verified, and why. With beta from 10 deg (the config's bound is 40 deg for this
    reason) the optimum lies at 26.7 deg, where the material slides 13 to 17 % of the period."""
    loaded = vsopt.load(THROW, overrides={"optimize.variables.beta.lower": "10 deg"})
    pr, design = problem(loaded, workspace)
    sol = pr.run(design)
    assert sol.status == "optimal"
    th = sol.throw
    lo, hi = loaded.config.optimize.limits.throw_index
    assert th["throw_index"].min() >= lo * (1 - 1e-8) and th["throw_index"].max() <= hi * (1 + 1e-8)
    alpha = sol.design_dict()["inclination"]
    assert th["gravity"] == pytest.approx(G * np.array([-np.cos(alpha), np.sin(alpha), 0.0]), rel=1e-12, abs=1e-12)
    assert sol.active[design.names.index("inclination")] == "upper"  # gravity down the slope helps the transport
    # the surface aggregates as the analysis defines them (surface.py): |mean vector|, (max - min) / mean of speeds
    v = np.asarray(th["transport"])
    s = np.linalg.norm(v, axis=1)
    assert th["mean"] == pytest.approx(np.linalg.norm(v.mean(axis=0)), rel=1e-12)
    assert th["spread"] == pytest.approx((s.max() - s.min()) / s.mean(), rel=1e-12)
    ample = loaded.config.process.model_copy(update={"friction": 1e6})
    check = verify_transport(th, ample, loaded.config.optimize.verification)
    assert check["nlp_vs_a_max_rel"] <= 1e-6
    assert check["flight_rel_max"] <= 1e-6
    assert check["transport_rel_max"] <= 1e-4  # tests/test_process.py's cross-check tolerance
    assert check["passed"], check["verdict"]
    real = verify_transport(th, loaded.config.process, loaded.config.optimize.verification)
    assert real["flight_rel_max"] <= 1e-6  # the normal motion does not feel the slip
    assert real["transport_rel_max"] > 0.05 and not real["passed"]
    assert real["verdict"].startswith("not verified") and "slip" in real["verdict"]
    assert real["slide_fraction_max_b"] > 0 and real["ample_friction_rel_max"] <= 1e-4
    # (b) by itself at one point, as the check ran it
    p = check["per_point"][4]
    pb = simulate_particle(
        PointMotion(np.asarray(th["a"][4]), np.asarray(th["b"][4]), th["omega"]),
        Deck(tuple(th["gravity"]), 0.5),
        loaded.config.process.particle,
    )
    assert real["per_point"][4]["speed_b"] == pytest.approx(pb.speed, rel=1e-12)
    assert p["speed_a"] == pytest.approx(float(np.linalg.norm(v[4])), rel=1e-9)


def test_kv_band_out_of_reach_is_infeasible_confirmed_by_restarts(workspace):
    """At beta = 10 deg even e = 30 mm gives Kv about 0.9: no design reaches the band [2, 3.29]."""
    loaded = vsopt.load(
        THROW,
        overrides={
            "optimize.variables.beta": None,
            "parameters.beta": "10 deg",
            "optimize.solver.confirm_infeasible": 4,
        },
    )
    pr, design = problem(loaded, workspace)
    sol = pr.run(design)
    assert sol.status == "infeasible"
    assert len(sol.attempts) == 4 and all(a.infeasible for a in sol.attempts)
    miss = sol.misses["throw_index_min"]
    assert miss["missed"] and miss["limit"] == 2.0
    # the Kv of the closest design by a second method: the harmonic response's normal amplitude at each point
    from vsopt.analysis.harmonic import build_harmonic_function, harmonic_response
    from vsopt.analysis.sieve import sieve_from_harmonic

    p = sol.parameters()
    h = harmonic_response(build_harmonic_function(pr.model), p)
    sv = sieve_from_harmonic(pr.model, h, p, pr.path.points)
    kv = np.hypot(sv.a[:, 0], sv.b[:, 0]) * p.omega**2 / (G * np.cos(sol.design_dict()["inclination"]))
    assert miss["value"] == pytest.approx(kv.min(), rel=1e-9)
    assert kv.max() < 2.0


BAD = [
    ({"optimize.limits.throw_index": [3.0, 2.5]}, "throw_index", "must be below max"),
    ({"optimize.limits.throw_index": [0.5, 2.5]}, "throw_index", "must be above 1"),
    ({"optimize.limits.throw_index": [2.0, 3.4]}, "throw_index", "sqrt(1 + pi^2)"),
    ({"optimize.objective": {"kind": "target_transport", "transport_target": "-0.2 m/s"}}, "transport_target", "> 0"),
    ({"optimize.objective": {"kind": "target_transport"}}, "objective", "needs transport_target"),
    (
        {"optimize.variables.inclination": {"lower": "-10 deg", "upper": "95 deg"}},
        "inclination.upper",
        "strictly between -90 and 90 deg",
    ),
    ({"optimize.limits.throw_index": None}, "throw_index", "need limits.throw_index"),
    ({"process.restitution": 0.3}, "restitution", "plastic impact"),
    (
        {"process.inclination": None, "process.gravity_direction": [-1, 0.1, 0]},
        "gravity_direction",
        "give process.inclination",
    ),
]


@pytest.mark.parametrize(("overrides", "key", "message"), BAD)
def test_bad_material_settings_are_rejected_with_a_message(overrides, key, message):
    with pytest.raises(ConfigError) as exc:
        vsopt.load(THROW, overrides=overrides)
    text = str(exc.value)
    assert key in text and message in text, text


def test_bad_material_setting_on_the_command_line_exits_2_writing_nothing(tmp_path):
    data = yaml.safe_load(THROW.read_text())
    data["optimize"]["limits"]["throw_index"] = [3.0, 2.5]
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run(
        [sys.executable, "-m", "vsopt", "run", str(cfg), "-o", str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=False,
    )
    assert r.returncode == 2
    assert "throw_index" in r.stderr and "min (3) must be below max (2.5)" in r.stderr
    assert "Traceback" not in r.stderr
    assert not out.exists()


def test_optimize_throw_run_writes_the_verification_with_its_methods(tmp_path):
    """`vsopt run` of a reduced optimize_throw (2 x 2 points): summary.json labels every material number with its
    method, the report says whether (b) verifies the optimum; at mu = 0.5 it does not, and the run exits 1."""
    data = yaml.safe_load(THROW.read_text())
    data["sieve"]["grid"] = [2, 2]
    data["optimize"]["solver"]["multistart"] = 0
    cfg = tmp_path / "throw_small.yaml"
    cfg.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run(
        [sys.executable, "-m", "vsopt", "run", str(cfg), "-o", str(out), "--figures", "png,html"],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
        check=False,
    )
    s = json.loads((out / "summary.json").read_text())
    t = s["verification"]["transport"]
    assert s["methods"]["predicted_material"]["transport_velocity"] == "throw solution"
    assert s["methods"]["verification.transport"]["speed_b"] == "particle simulation"
    assert set(s["method_descriptions"]) >= {"throw solution", "particle simulation"}
    assert t["points"] == 4 and len(t["per_point"]) == 4
    assert s["predicted_material"]["transport_velocity"]["mean"] == pytest.approx(t["mean_speed"]["nlp"], rel=1e-12)
    report = (out / "report.md").read_text()
    assert "## The material" in report and t["verdict"][1:] in report
    # report.html has the same section: its verdict and every row of its table, in report.md's words
    page = (out / "report.html").read_text()
    section = report[report.index("## The material") : report.index("## Sieve motion")]
    rows = [
        line.strip("| ").split(" | ") for line in section.splitlines() if line.startswith("| ") and "point" not in line
    ]
    assert len(rows) == 4 and escape(t["verdict"][1:]) in page and "<h2>The material</h2>" in page
    for cells in rows:
        tds = [f'<td class="text">{escape(cells[0])}</td>', *(f"<td>{escape(c)}</td>" for c in cells[1:])]
        assert "".join(tds) in page, cells
    assert r.returncode == (0 if t["passed"] else 1)
    if not t["passed"]:
        assert "slip" in r.stderr and "Traceback" not in r.stderr
    assert "inclination" in yaml.safe_load((out / "optimized.yaml").read_text())["process"]
    # the optimized design's inclination is the optimizer's, written in deg to 6 significant digits
    opt = yaml.safe_load((out / "optimized.yaml").read_text())
    assert opt["process"]["inclination"].endswith(" deg")
    assert to_si(opt["process"]["inclination"], "rad") == pytest.approx(s["design"]["inclination"]["value"], rel=5e-6)


def test_throw_angle_study_reduced(tmp_path):
    """Two cases of configs/studies/throw_angle.yaml: beta = 0 (no normal motion: infeasible) and 60 deg."""
    study = yaml.safe_load((ROOT / "configs" / "studies" / "throw_angle.yaml").read_text())
    study["base"] = str(THROW)
    study["overrides"].update(
        {"optimize.solver.confirm_infeasible": 2, "sieve.grid": [2, 2], "optimize.solver.multistart": 0}
    )
    study["grid"] = {"parameters.beta": ["0 deg", "60 deg"], "process.inclination": ["5 deg"]}
    path = tmp_path / "throw_angle_small.yaml"
    path.write_text(yaml.safe_dump(study))
    from vsopt.study.executors import ProcessPool

    run = vsopt.run_study(path, executor=ProcessPool(workers=2), out=tmp_path / "st")
    status = {json.dumps(r["overrides"], sort_keys=True): r for r in run.rows}
    zero = next(r for k, r in status.items() if '"0 deg"' in k)
    sixty = next(r for k, r in status.items() if '"60 deg"' in k)
    assert zero["status"] == "infeasible"
    m = sixty["result"]["material"]
    assert 2.0 * (1 - 1e-8) <= m["throw_index_min"] <= m["throw_index_max"] <= 3.29 * (1 + 1e-8)
    assert m["transport_mean"] > 0 and m["methods"]["transport_mean_speed_b"] == "particle simulation"
    assert sixty["status"] == ("ok" if m["transport_verified"] else "failed")
    report = (tmp_path / "st" / "report.md").read_text()
    assert "## The material's transport" in report and (tmp_path / "st" / "transport_vs_sweep.png").exists()
