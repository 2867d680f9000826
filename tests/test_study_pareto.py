"""The Pareto front of a study (``pareto:``) and configs/studies/isolation.yaml, reduced.

The marking is checked against a brute-force dominance test written here from the definition (a case
is dominated when another verified case is at least as good in every criterion and better in one),
on random points with ties, on an analysis study whose designs dominate each other, and on two cases
of the isolation study run through the command line.
"""

import json

import numpy as np
import pytest
import yaml
from conftest import ROOT

from vsopt.cli import main
from vsopt.errors import ConfigError
from vsopt.study.cases import load_study
from vsopt.study.executors import ProcessPool
from vsopt.study.pareto import non_dominated
from vsopt.study.report import case_table
from vsopt.study.runner import run_study


def brute_force_front(values, senses):
    v = [[x if s == "min" else -x for x, s in zip(row, senses)] for row in values]
    out = []
    for i, a in enumerate(v):
        dominated = any(
            all(bj <= aj for aj, bj in zip(a, b)) and any(bj < aj for aj, bj in zip(a, b))
            for j, b in enumerate(v)
            if j != i
        )
        out.append(not dominated)
    return out


def test_non_dominated_equals_the_definition_on_random_points_with_ties():
    rng = np.random.default_rng(3)
    for trial in range(40):
        n, k = rng.integers(1, 30), rng.integers(2, 5)
        values = rng.integers(0, 5, size=(n, k)).astype(float)  # few levels: many ties and duplicates
        senses = list(rng.choice(["min", "max"], size=k))
        assert non_dominated(values, senses).tolist() == brute_force_front(values.tolist(), senses), trial


def test_two_criteria_front_by_hand():
    # (along, force): more along and less force is better; (1, 5) beats (1, 6) and (0.5, 6)
    values = np.array([[1.0, 5.0], [1.0, 6.0], [0.5, 6.0], [2.0, 9.0], [2.0, 9.0]])
    assert non_dominated(values, ["max", "min"]).tolist() == [True, False, False, True, True]


def _check_marking(out_dir, criteria):
    summary = json.loads((out_dir / "summary.json").read_text())
    rows = {c["id"]: c for c in summary["cases"]}
    ok = [i for i, c in rows.items() if c["status"] == "ok"]
    values = [[rows[i]["metrics"][n] for n in criteria] for i in ok]
    expected = {i for i, on in zip(ok, brute_force_front(values, list(criteria.values()))) if on}
    assert set(summary["pareto"]["front"]) == expected
    assert set(summary["pareto"]["dominated"]) == set(ok) - expected
    return summary, expected


def test_analysis_study_marks_the_dominated_designs(tmp_path):
    """Along amplitude and transverse ratio alone do not trade on this grid: stiffer leaf springs give more amplitude
    and a straighter motion (beta 0: 1.2904, 1.3036, 1.3353 mm at transverse 0.112, 0.106, 0.095), beta 30 deg
    less of both at every ky; so only ky 9000 N/m at beta 0 is non-dominated (what the foundation force would
    charge for it is left out here on purpose). A 3 x 2 grid in analysis mode (harmonic, no simulation)."""
    data = {
        "name": "trade",
        "base": str(ROOT / "configs" / "baseline.yaml"),
        "mode": "analysis",
        "overrides": {"forced": None, "free": None, "frequency_response.points": 20},
        "grid": {"parameters.ky": [3000.0, 4801.0, 9000.0], "parameters.beta": ["0 deg", "30 deg"]},
        "pareto": {"along_mean": "max", "transverse_ratio_max": "min"},
    }
    path = tmp_path / "trade.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    summary, front = _check_marking(out, data["pareto"])
    best = [c for c in summary["cases"] if c["id"] in front]
    assert len(best) == 1 and best[0]["overrides"] == {"parameters.ky": 9000.0, "parameters.beta": "0 deg"}, best
    assert (out / "pareto.png").stat().st_size > 10_000
    html = (out / "report.html").read_text()
    assert "Pareto front" in html and "non-dominated" in html
    header = (out / "cases.csv").read_text().splitlines()[0].split(",")
    assert "pareto" in header and "foundation_force_N [N]" in header
    assert "## Pareto front" in (out / "report.md").read_text()


def test_isolation_study_reduced(tmp_path):
    """configs/studies/isolation.yaml with two of its nine cases: the paper's bars and the loosest ones."""
    data = yaml.safe_load((ROOT / "configs" / "studies" / "isolation.yaml").read_text())
    data["base"] = str(ROOT / "configs" / "optimize.yaml")
    data["grid"] = {}
    data["cases"] = [
        {"optimize.limits.foundation_force": "61.86 N", "optimize.limits.passage_force": "141.4 N"},
        {"optimize.limits.foundation_force": "130 N", "optimize.limits.passage_force": "400 N"},
    ]
    path = tmp_path / "isolation.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    summary, front = _check_marking(out, data["pareto"])
    by = {c["overrides"]["optimize.limits.foundation_force"]: c["metrics"] for c in summary["cases"]}
    tight, loose = by["61.86 N"], by["130 N"]
    # each case's verified figures meet its own limits (harmonic force; the passage by the fine sweep, which the
    # NLP's grid underestimates by at most its spacing bound, see tests/test_optimize_life.py)
    assert tight["foundation_force_N"] <= 61.86 * (1 + 1e-5) and tight["passage_force_N"] <= 141.4 * (1 + 1e-3)
    assert loose["passage_force_N"] <= 400 * (1 + 1e-3)
    assert loose["along_mean"] > tight["along_mean"], "looser isolation limits buy along amplitude"
    assert front == {c["id"] for c in summary["cases"]}, "an epsilon-constraint pair: each best in something"
    assert (out / "pareto.png").exists()


@pytest.mark.parametrize(
    "pareto, message",
    [
        ({"along_mean": "max", "weight": "min"}, "unknown metric 'weight'"),
        ({"along_mean": "max"}, "at least two criteria"),
        ({"along_mean": "most", "foundation_force_N": "min"}, "min"),
    ],
)
def test_bad_pareto_entries_are_refused(tmp_path, pareto, message):
    data = {
        "name": "bad",
        "base": str(ROOT / "configs" / "baseline.yaml"),
        "grid": {"parameters.ky": [3000.0, 4801.0]},
        "pareto": pareto,
    }
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as info:
        load_study(path)
    assert message in str(info.value), str(info.value)


def test_case_table_without_pareto_has_no_pareto_column(tmp_path):
    data = {
        "name": "plain",
        "base": str(ROOT / "configs" / "baseline.yaml"),
        "mode": "analysis",
        "overrides": {"forced": None, "free": None, "frequency_response.points": 20},
        "grid": {"parameters.ky": [4801.0]},
    }
    path = tmp_path / "plain.yaml"
    path.write_text(yaml.safe_dump(data))
    with ProcessPool(1) as pool:
        run = run_study(load_study(path), pool, tmp_path / "o")
    header, rows = case_table(run)
    assert "pareto" not in header and rows[0]["foundation_force_N"] == pytest.approx(61.86, rel=1e-3)
