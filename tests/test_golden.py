"""The baseline against its golden summary (tests/golden/baseline_summary.json): the README's figures cannot drift.

Regenerate the golden file with ``python -m vsopt.golden --write`` after a change meant to move them.
"""

from __future__ import annotations

import copy
import json

import pytest
from conftest import ROOT

from vsopt.golden import GOLDEN, KEYS, PRINTED, compare, printed, printed_figures, tolerance
from vsopt.report.summary import analysis_summary
from vsopt.report.writing import to_jsonable


@pytest.fixture(scope="module")
def fresh(baseline_result):
    return to_jsonable(analysis_summary(baseline_result))


@pytest.fixture(scope="module")
def golden():
    return json.loads(GOLDEN.read_text(encoding="utf-8"))


def test_fresh_baseline_agrees_with_the_golden_summary(fresh, golden):
    assert compare(fresh, golden) == []
    # the file holds what the generator writes: every key, with the tolerance of its method
    assert list(golden["values"]) == [k for k, _ in KEYS]
    for key, g in golden["values"].items():
        assert {"rtol": g["rtol"], "atol": g["atol"]} == tolerance(g["method"], g["unit"]), key
    # the printed figures are the golden values as the README prints them; a fresh run's may print one last
    # digit apart at a rounding boundary within the tolerance (compare() allows that, and no more)
    values = {k: g["value"] for k, g in golden["values"].items()}
    assert [p["text"] for p in golden["printed"]] == [printed(values[k], sc, f, af) for k, sc, f, af in PRINTED]


def test_the_readme_prints_the_golden_figures(golden):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    missing = [t for t in printed_figures(golden) if t not in readme]
    assert missing == [], f"README.md no longer prints {missing} (the golden baseline's figures)"


def test_a_drifted_value_is_caught(fresh, golden):
    # beyond each method's tolerance: 1e-8 on an eigenfrequency, 1e-5 on a simulated amplitude
    for key, scale in (("natural_frequencies_hz", 1 + 1e-8), ("steady_amplitude", 1 + 1e-5)):
        drifted = copy.deepcopy(fresh)
        block = drifted[key]
        if isinstance(block, list):
            block[1] *= scale
        else:
            block["y"] *= scale
        problems = compare(drifted, golden)
        assert problems and key in problems[0], problems
    missing = copy.deepcopy(fresh)
    del missing["sieve"]["direction_error_max"]
    assert any("sieve.direction_error_max: missing" in p for p in compare(missing, golden))
