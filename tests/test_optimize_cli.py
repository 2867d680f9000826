"""`vsopt run configs/optimize.yaml`: outputs, round trip of the optimized config, exit codes."""

import json

import numpy as np
import pytest
from conftest import OPTIMIZE, unit_problems, write_config

from vsopt.cli import main

ANALYSIS_KEYS = {"natural_frequencies_hz", "steady_amplitude", "sieve", "resonance_margin", "parameters", "meta"}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("opt") / "optimize"
    assert main(["run", str(OPTIMIZE), "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def summary(run_dir):
    return json.loads((run_dir / "summary.json").read_text())


def test_outputs(run_dir, summary):
    for f in (
        "optimized.yaml",
        "report.md",
        "convergence.png",
        "natural_frequencies.png",
        "sieve_baseline.png",
        "sieve_optimized.png",
    ):
        assert (run_dir / f).stat().st_size > 0, f
    assert ANALYSIS_KEYS <= set(summary["baseline"]) and set(summary["baseline"]) == set(summary["optimized"])
    assert {"design", "solver", "verification", "meta", "paths_difference"} <= set(summary)
    assert unit_problems(summary) == []  # every number, the analyses' and the optimizer's, has its SI unit
    assert set(summary["solver"]) == {"harmonic", "periodic"}
    for name, d in summary["design"].items():
        assert d["lower"] <= d["value"] <= d["upper"], name
        assert d["active_bound"] in (None, "lower", "upper")


def test_the_optimum_is_verified_and_better(summary):
    v = summary["verification"]
    assert v["passed"] and v["metrics_agree"] and v["frequency_margin"]["passed"]
    assert v["differences"]["along_mean_rel"] < v["tolerances"]["along_rtol"]
    b, o = summary["baseline"]["sieve"], summary["optimized"]["sieve"]
    assert o["transverse_ratio_max"] <= 0.05 * (1 + 1e-6) and o["ellipticity_max"] <= 0.05 * (1 + 1e-6)
    assert o["along_spread"] <= 0.10 * (1 + 1e-6)
    assert o["along_mean"] > b["along_mean"]
    for s in summary["solver"].values():
        assert s["success"] and s["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def test_the_paper_design_violates_the_margin(summary):
    """Issue 3: at 16.67 Hz the paper's z mode (17.51 Hz) is only 5.1 % away."""
    m = summary["baseline_frequency_margin"]
    assert not m["passed"]
    assert min(m["relative_distance"]) == pytest.approx((17.5136 - 16.6667) / 16.6667, abs=1e-3)


def test_optimized_config_round_trips_through_vsopt_run(run_dir, summary, tmp_path):
    out = tmp_path / "again"
    assert main(["run", str(run_dir / "optimized.yaml"), "--out", str(out), "--quiet"]) == 0
    again = json.loads((out / "summary.json").read_text())
    np.testing.assert_allclose(
        again["natural_frequencies_hz"], summary["optimized"]["natural_frequencies_hz"], rtol=1e-10
    )
    for k, d in summary["design"].items():  # optimized.yaml writes the design to 6 significant digits (issue 11)
        assert again["parameters"][k] == pytest.approx(d["value"], rel=5e-6), k
    assert again["sieve"]["along_mean"] == pytest.approx(summary["optimized"]["sieve"]["along_mean"], rel=1e-9)


def test_infeasible_run_reports_the_closest_design_and_exits_1(tmp_path, capsys):
    """No design meets the limits: a report that says so, with the closest design and the limits it misses
    (by name, by how much), nothing exported as optimized, exit code 1, no traceback."""
    cfg = write_config(
        tmp_path,
        "infeasible",
        optimize={
            "variables": {"kz": {"lower": "180 kN/m", "upper": "200 kN/m"}},
            "path": "harmonic",
            "solver": {"multistart": 0},
        },
    )
    out = tmp_path / "out"
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "no design within the bounds meets every limit (20 starts, all infeasible)" in err
    assert "frequency_margin by" in err and "Traceback" not in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "infeasible" and s["starts_tried"] == 20
    assert s["start_statuses"] == {"Infeasible_Problem_Detected": 20}
    kz = s["closest_design"]["kz"]
    assert kz["unit"] == "N/m" and 180e3 * (1 - 1e-8) <= kz["value"] <= 200e3 * (1 + 1e-8)
    assert "frequency_margin" in s["missed"] and set(s["missed"]) <= set(s["limits"])
    for name, m in s["limits"].items():
        upper = m["kind"] == "max"
        assert m["excess"] == pytest.approx(
            m["value"] / m["limit"] - 1 if upper else 1 - m["value"] / m["limit"], abs=1e-12
        )
        assert m["missed"] == (name in s["missed"])
    report = (out / "report.md").read_text()
    assert "INFEASIBLE" in report and "No design within the bounds meets every limit" in report
    for name in s["missed"]:
        assert f"**{name}** by" in report
    assert not (out / "optimized.yaml").exists()  # nothing is exported as optimized


def test_failed_verification_is_flagged(tmp_path, capsys):
    """Harmonic path alone vs the nonlinear simulation differ by ~1e-8: a 1e-12 tolerance must flag it."""
    cfg = write_config(
        tmp_path,
        "strict",
        optimize={
            "path": "harmonic",
            "solver": {"multistart": 0},
            "verification": {"along_rtol": 1e-12, "ratio_atol": 1e-12},
        },
    )
    out = tmp_path / "out"
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 1
    assert "failed its verification" in capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    assert not s["verification"]["passed"] and not s["verification"]["metrics_agree"]
    assert "FLAGGED" in (out / "report.md").read_text()


@pytest.mark.parametrize(
    "optimize, expected",
    [
        (
            {"variables": {"kyy": {"lower": 1, "upper": 2}}},
            ["optimize.variables", "unknown parameter 'kyy'", "did you mean 'ky'"],
        ),
        (
            {"variables": {"ky": {"lower": "20 kN/m", "upper": "2 kN/m"}}},
            ["optimize.variables.ky", "must be below upper"],
        ),
        ({"variables": {"z5": {"lower": "-400 mm", "upper": "-250 mm", "initial": "1 m"}}}, ["initial", "within"]),
        ({"variables": {"z5": {"lower": "-400 kg", "upper": "-250 mm"}}}, ["z5.lower", "expected a length"]),
        ({"path": "fast"}, ["optimize.path", "harmonic"]),
        ({"limits": {"frequency_margin": 1.5}}, ["optimize.limits.frequency_margin"]),
    ],
)
def test_bad_optimize_sections_exit_2(tmp_path, capsys, optimize, expected):
    cfg = write_config(tmp_path, "bad", optimize=optimize)
    assert main(["run", str(cfg), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    for text in expected:
        assert text in err, (text, err)
    assert "Traceback" not in err and not (tmp_path / "out").exists()


def test_optimize_needs_a_forced_section(tmp_path, capsys):
    import yaml

    data = yaml.safe_load(OPTIMIZE.read_text())
    data.pop("forced")
    cfg = tmp_path / "noforced.yaml"
    cfg.write_text(yaml.safe_dump(data))
    assert main(["run", str(cfg), "--quiet"]) == 2
    assert "needs a forced: section" in capsys.readouterr().err


def test_the_committed_optimized_design_is_the_optimizers_result(summary, tmp_path):
    """configs/optimized.yaml (base of the tolerance study) must stay what the optimizer finds."""
    from conftest import ROOT

    out = tmp_path / "committed"
    assert main(["run", str(ROOT / "configs" / "optimized.yaml"), "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    # kz5 is a flat direction (1.8 % for 7e-8 in the objective): compare what the design does
    assert s["sieve"]["along_mean"] == pytest.approx(summary["optimized"]["sieve"]["along_mean"], rel=1e-6)
    assert s["sieve"]["transverse_ratio_max"] == pytest.approx(
        summary["optimized"]["sieve"]["transverse_ratio_max"], abs=1e-4
    )
    np.testing.assert_allclose(s["natural_frequencies_hz"], summary["optimized"]["natural_frequencies_hz"], rtol=1e-4)
