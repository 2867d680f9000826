"""The leaf springs' stress as a limit of the optimizer (issue 12, sections 3-4).

Closed form: a fixed-guided leaf deflected by delta across its thickness t carries the surface stress
sigma = 3 E t delta / L^2 (Roark table 8.1, case 1e: M_max = 6 E I delta / L^2, sigma = M (t/2) / I).
Second method: the NLP's value of the stress at the optimum against :func:`vsopt.analysis.springs.spring_report`
on the exported design's harmonic support deflections (a separate numeric evaluation, not the NLP's
expression). Tolerance where a limit binds: IPOPT's complementarity at an active inequality, ~1e-6
relative (tests/test_optimize_life.py), hence 1e-5.
"""

import casadi as ca
import numpy as np
import pytest
import yaml
from conftest import ROOT

from vsopt.analysis.foundation import foundation_harmonic
from vsopt.analysis.pipeline import build_model
from vsopt.analysis.springs import corner_stress_amplitude, corner_stress_sq, goodman, spring_report
from vsopt.cli import main
from vsopt.config.loader import load_config
from vsopt.errors import ConfigError
from vsopt.optimize.limits import limit_misses
from vsopt.optimize.run import run_optimization

ACTIVE_RTOL = 1e-5
SPRINGS = yaml.safe_load((ROOT / "configs" / "rundown.yaml").read_text())["springs"]
E, L, b, h = 206e9, 0.163, 0.0126, 0.002  # rundown.yaml's leaves


def _config(tmp_path, limits, path="harmonic", springs=True, name="stress"):
    data = yaml.safe_load((ROOT / "configs" / "optimize_amplitude.yaml").read_text())
    data["optimize"]["limits"].update(limits)
    data["optimize"]["solver"]["multistart"] = 0
    data["optimize"]["path"] = path
    if springs:
        data["springs"] = dict(SPRINGS)
    data["name"] = name
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_fixed_guided_stress_from_the_deflection_closed_form():
    """sigma = 3 E t delta / L^2 along either bending direction; the corners add both (numpy and CasADi alike)."""
    dy, dz = 1.3e-3, 0.2e-3
    assert corner_stress_amplitude(dy, 0.0, h, b, E, L, "fixed-guided") == pytest.approx(
        3 * E * h * dy / L**2, rel=1e-14
    )
    assert corner_stress_amplitude(0.0, dz, h, b, E, L, "fixed-guided") == pytest.approx(
        3 * E * b * dz / L**2, rel=1e-14
    )
    assert corner_stress_amplitude(dy, dz, h, b, E, L, "fixed-guided") == pytest.approx(
        3 * E * (h * dy + b * dz) / L**2, rel=1e-14
    )
    # complex amplitudes in quadrature: |h dy + b dz| is the modulus of the sum
    z = 3 * E / L**2 * abs(h * dy + 1j * b * dz)
    assert corner_stress_amplitude(dy, 1j * dz, h, b, E, L, "fixed-guided") == pytest.approx(z, rel=1e-14)
    s = ca.SX.sym("s", 4)
    f = ca.Function("f", [s], list(corner_stress_sq(s[0], s[1], s[2], s[3], h, b, E, L, "fixed-guided")))
    sym = max(float(v) for v in f([dy, 0.1e-3, dz, -0.3e-3]))
    num = corner_stress_amplitude(dy + 0.1e-3j, dz - 0.3e-3j, h, b, E, L, "fixed-guided") ** 2
    assert sym == pytest.approx(num, rel=1e-14), "the NLP's expression and the analysis' are one function"


@pytest.mark.parametrize("limit", [{"spring_stress": "60 MPa"}, {"goodman_safety": 8.0}], ids=["stress", "goodman"])
def test_spring_limit_binds_and_matches_the_analysis_of_the_optimum(tmp_path, limit):
    """Without the limit the amplitude optimum's leaves carry 77.7 MPa (Goodman 6.43 against 500 MPa): both bind.

    The harmonic path alone, so the analysis and the NLP evaluate the same linear model: they agree on the
    stress itself, not only at the bound, to the export's rounding (the analysis is of the written design,
    6 significant digits: 5e-7 relative per variable, and the stress is first order in each)."""
    res = run_optimization(load_config(_config(tmp_path, limit)), baseline=False)
    assert res.status == "optimal" and res.verified, res.verification
    v = res.verification["spring_stress"]
    rep = res.optimized.springs
    assert v["nlp"]["stress_amplitude_Pa"] == pytest.approx(rep.stress_amplitude, rel=5e-6)
    if "spring_stress" in limit:
        assert rep.stress_amplitude == pytest.approx(60e6, rel=ACTIVE_RTOL)
    else:
        assert rep.goodman_safety == pytest.approx(8.0, rel=ACTIVE_RTOL)
        assert rep.stress_amplitude == pytest.approx(500e6 / 8.0, rel=ACTIVE_RTOL)
    assert res.final.metrics["along_mean"] < 1.4850721e-3 * (1 - 1e-3), "the limit must cost along amplitude"
    # the infeasible case's evaluation (limits.limit_misses, of the unrounded optimum) reports the same value,
    # to the export's rounding (rep is the analysis of the written design)
    loaded = res.loaded
    m = limit_misses(
        build_model(loaded),
        res.final.parameters(),
        np.zeros((1, 3)),
        loaded.config.optimize.limits,
        springs=loaded.config.springs,
    )
    key = next(iter(limit))
    assert m[key]["value"] == pytest.approx(
        rep.stress_amplitude if key == "spring_stress" else rep.goodman_safety, rel=5e-6
    )
    assert not m[key]["missed"]


def test_periodic_refinement_keeps_the_stress_limit(tmp_path):
    """The periodic path bounds the orbit's first-harmonic deflections; the exported design's harmonic analysis
    meets the limit (the two differ by ~7e-10 relative on this design)."""
    res = run_optimization(
        load_config(_config(tmp_path, {"spring_stress": "60 MPa"}, path="harmonic+periodic")), baseline=False
    )
    assert res.status == "optimal" and res.verified, res.verification
    v = res.verification["spring_stress"]
    assert "periodic path" in v["nlp"]["method"]
    assert res.optimized.springs.stress_amplitude == pytest.approx(60e6, rel=ACTIVE_RTOL)
    assert v["relative_difference"] < 1e-6, v


def test_stress_of_the_paper_design_against_the_support_deflections(model, params):
    """The spring report's stress is 3 E (h |dy| ...) / L^2 of the largest leaf, recomputed here from the deflections."""
    from vsopt.config.schema import LeafSprings

    F = foundation_harmonic(model, params)
    rep = spring_report(LeafSprings.model_validate(SPRINGS), params, F)
    by_hand = max(
        3 * E / L**2 * max(abs(h * F.deflection[1, j] + s * b * F.deflection[2, j]) for s in (1, -1)) for j in range(4)
    )
    assert rep.stress_amplitude == pytest.approx(by_hand, rel=1e-13)
    assert rep.goodman_safety == pytest.approx(goodman(by_hand, 0.0, 500e6, 1500e6), rel=1e-13)


@pytest.mark.parametrize(
    "limits, springs, message",
    [
        ({"spring_stress": "60 MPa"}, False, "optimize.limits.spring_stress needs a springs: section"),
        ({"goodman_safety": 3}, False, "optimize.limits.goodman_safety needs a springs: section"),
        ({"spring_stress": "60 m"}, True, "spring_stress"),
        ({"goodman_safety": -1}, True, "goodman_safety"),
    ],
    ids=["stress-no-springs", "goodman-no-springs", "unit", "negative"],
)
def test_bad_spring_limits_are_refused(tmp_path, limits, springs, message):
    path = _config(tmp_path, limits, springs=springs)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert message in str(info.value), str(info.value)


def test_unreachable_goodman_limit_is_refused_on_the_command_line(tmp_path, capsys):
    """A mean stress of 600 MPa leaves 1500 / 600 = 2.5 before any vibration: a limit of 3 cannot be met."""
    path = _config(tmp_path, {"goodman_safety": 3})
    data = yaml.safe_load(path.read_text())
    data["springs"]["mean_stress"] = "600 MPa"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "goodman_safety (3) cannot be met by any design" in err and "2.5" in err, err
    assert "Traceback" not in err
    assert not out.exists(), "nothing written for a refused config"


def test_reports_show_the_nlp_stress_beside_the_analysis(tmp_path):
    """report.md and report.html show verification.spring_stress: the NLP's value and the analysis' of the exported
    design, each with its method, in the same words (vsopt.report.verification)."""
    import json

    from markupsafe import escape  # the page's escaping (jinja2's)

    out = tmp_path / "out"
    assert (
        main(["run", str(_config(tmp_path, {"spring_stress": "60 MPa"})), "-o", str(out), "--figures", "html", "-q"])
        == 0
    )
    v = json.loads((out / "summary.json").read_text())["verification"]["spring_stress"]
    nlp, ana = v["nlp"]["stress_amplitude_Pa"], v["analysis"]["stress_amplitude_Pa"]
    row = f"| largest stress amplitude [MPa] | {nlp / 1e6:.4f} | {ana / 1e6:.4f} | {v['relative_difference']:.2e} |"
    report = (out / "report.md").read_text()
    assert "## The leaf springs' stress" in report and row in report, report
    assert v["nlp"]["method"] in report and v["analysis"]["method"] in report
    assert "stress amplitude at most 60 MPa" in report and "relative): yes." in report
    page = (out / "report.html").read_text()
    cells = "".join(f"<td>{c}</td>" for c in row.strip("| ").split(" | ")[1:])
    assert escape("The leaf springs' stress") in page and cells in page
    assert escape(v["nlp"]["method"]) in page and escape(v["analysis"]["method"]) in page
