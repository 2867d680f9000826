"""optimized.yaml as a person writes it (issue 11): the source's text edited value by value, comments and
layout kept, the design in mm, deg and kN/m to six significant digits; loading it back gives the optimum to
that precision, and the objective moves by no more than the rounding's first-order effect."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from conftest import OPTIMIZE, ROOT

import vsopt
from vsopt.analysis.harmonic import harmonic_response
from vsopt.analysis.sieve import sieve_from_harmonic, surface_points
from vsopt.config.units import WRITTEN_DIGITS, WRITTEN_UNITS, written
from vsopt.config.yaml_io import NotEditable, edit_yaml, read_yaml
from vsopt.model.parameters import PARAMETER_UNITS
from vsopt.optimize.export import optimized_config

NUMBER = re.compile(r"^(-?[0-9.]+(?:e[-+]?\d+)?) (\S+)$")


def comments(text: str) -> list[str]:
    return [line.split("#", 1)[1].strip() for line in text.splitlines() if "#" in line]


def significant_digits(number: str) -> int:
    mantissa = number.lstrip("-").split("e")[0].replace(".", "").lstrip("0")
    return len(mantissa)


@pytest.fixture(scope="module")
def export(quick_optimization):
    """The optimum exported from the source file as it is (the quick run was loaded with overrides)."""
    best = quick_optimization
    return optimized_config(vsopt.load(OPTIMIZE), best.final.design_dict(), best.final.parameters())


def test_the_export_keeps_the_sources_comments_and_layout(export):
    source = OPTIMIZE.read_text()
    head, _, _ = source.partition("\noptimize:")
    kept = comments(head)
    written = comments(export.text)
    # every comment outside the optimize section: as it was, or quoted on a design line, whose comment now says
    # what the value is ("start; a design variable below" spoke of the start)
    assert len(kept) > 10 and all(
        c in written or any(w.endswith(f"the source's comment: {c}") for w in written) for c in kept
    )
    for line in export.text.splitlines():
        if line.strip().startswith(("ky:", "kz:", "ky5:", "kz5:", "z5:", "beta:")):
            assert "# optimized; the source had " in line, line
    assert "optimize" not in read_yaml(export.text, "x")
    assert export.text.startswith(f"# Optimized design from {OPTIMIZE} (config hash ")
    assert export.name == "optimize_amplitude_optimized"
    assert "sieve:\n  grid: [5, 5]" in export.text  # the source's flow style, not a re-dump
    untouched = [line for line in head.splitlines() if line.strip().startswith(("M:", "kx:", "bx5:", "omega:"))]
    assert len(untouched) == 4 and all(line in export.text.splitlines() for line in untouched)


def test_the_design_is_written_in_a_persons_units_and_digits(quick_optimization, export):
    data = read_yaml(export.text, "x")
    design = quick_optimization.final.design_dict()
    expected_unit = {"ky": "kN/m", "kz": "kN/m", "ky5": "kN/m", "kz5": "kN/m", "z5": "mm", "beta": "deg"}
    for name, value in design.items():
        text = data["parameters"][name]
        number, unit = NUMBER.match(text).groups()
        assert unit == expected_unit[name], text
        assert significant_digits(number) <= WRITTEN_DIGITS, text
        _, factor = WRITTEN_UNITS[PARAMETER_UNITS[name]]
        # the written number is the optimum rounded to six significant digits
        assert float(number) == float(f"{value * factor:.{WRITTEN_DIGITS}g}"), (name, text, value)


def test_loading_the_export_gives_the_optimum_to_the_written_precision(quick_optimization, export):
    design = quick_optimization.final.design_dict()
    back = vsopt.load(export.text).parameters()
    for name, value in design.items():
        assert getattr(back, name) == pytest.approx(value, rel=0.5 * 10 ** (1 - WRITTEN_DIGITS)), name


def test_re_analysing_the_export_moves_the_objective_by_the_roundings_effect(
    quick_optimization, export, model, harmonic_fn
):
    """J = -along_mean / along_reference (the amplitude problem's weights are 0). The written design differs from
    the optimum by at most half a unit in the sixth digit per variable: |dJ| <= sum |dJ/dp_i| * half unit
    (first order; the derivatives by central differences), and the re-analysed J is the optimizer's to its tol."""
    best = quick_optimization
    cfg = best.loaded.config
    reference = cfg.optimize.objective.along_reference
    opt_params = best.final.parameters()
    points = surface_points(opt_params, cfg.sieve.grid, cfg.sieve.points)

    def objective(p):
        return (
            -sieve_from_harmonic(model, harmonic_response(harmonic_fn, p), p, points).as_dict()["along_mean"]
            / reference
        )

    j_opt = objective(opt_params)
    assert j_opt == pytest.approx(best.final.best.objective, rel=1e-7)  # IPOPT's tol 1e-8 on a scaled problem
    again = vsopt.analyse(vsopt.load(export.text, overrides={"forced": None}))
    j_written = -again.sieve_harmonic.as_dict()["along_mean"] / reference
    assert j_written == pytest.approx(objective(again.params), rel=1e-12)  # the analysis is the same expression
    bound = 0.0
    for name, value in best.final.design_dict().items():
        _, factor = WRITTEN_UNITS[PARAMETER_UNITS[name]]
        half_unit = 0.5 * 10 ** (math.floor(math.log10(abs(value * factor))) - WRITTEN_DIGITS + 1) / factor
        h = 1e-4 * max(abs(value), half_unit)
        slope = (
            objective(opt_params.replace(**{name: value + h})) - objective(opt_params.replace(**{name: value - h}))
        ) / (2 * h)
        bound += abs(slope) * half_unit
    assert 0 < bound < 1e-5 * abs(j_opt)  # six digits hold the objective to better than 1e-5
    assert abs(j_written - j_opt) <= 1.01 * bound + 1e-15, (j_written - j_opt, bound)


def test_a_coupling_point_design_replaces_r_c():
    case = vsopt.load(OPTIMIZE)
    p = case.parameters().replace(x5=0.0123456789)
    out = optimized_config(case, {"x5": 0.0123456789, "kz5": 123456.789}, p)
    data = read_yaml(out.text, "x")["parameters"]
    assert "r_c" not in data and data["x5"] == written(p.coupling_point[0], "m") and data["kz5"] == "123.457 kN/m"
    assert out.config.parameters.x5 == pytest.approx(p.coupling_point[0], rel=1e-6)


def test_a_source_that_is_not_edited_in_place_is_written_fresh():
    """A flow-style parameters mapping: a value is replaced in place, but x5 (beside r_c) cannot be added to it,
    so the same content is written fresh (without the comments)."""
    import json

    data = read_yaml(OPTIMIZE.read_text(), "x")
    text = "# a comment\n" + "".join(f"{k}: {json.dumps(v)}\n" for k, v in data.items())
    case = vsopt.load(text, name="flow")
    in_place = optimized_config(case, {"ky": 5000.0}, case.parameters().replace(ky=5000.0))
    assert "# a comment" in in_place.text and in_place.config.parameters.ky == 5000.0
    assert read_yaml(in_place.text, "x")["parameters"]["ky"] == "5 kN/m" and in_place.config.optimize is None
    p = case.parameters().replace(x5=0.01)
    fresh = optimized_config(case, {"x5": 0.01}, p)
    assert "# a comment" not in fresh.text and fresh.config.optimize is None
    assert fresh.config.parameters.r_c is None and fresh.config.parameters.x5 == pytest.approx(p.coupling_point[0])
    assert fresh.name == in_place.name == "optimize_amplitude_optimized"


def test_edit_yaml_in_place():
    text = "a: 1   # one\nb:\n  c: 2  # two\n  d: {e: 3}\n# the end\nf: 4\n"
    assert edit_yaml(text, {("a",): "10 mm"}) == "a: 10 mm # one\nb:\n  c: 2  # two\n  d: {e: 3}\n# the end\nf: 4\n"
    assert (
        edit_yaml(text, {("b", "g"): "5"}) == "a: 1   # one\nb:\n  c: 2  # two\n  d: {e: 3}\n  g: 5\n# the end\nf: 4\n"
    )
    assert edit_yaml(text, {}, delete=(("b",),)) == "a: 1   # one\n# the end\nf: 4\n"
    with pytest.raises(NotEditable):
        edit_yaml(text, {("b", "d", "x"): "1"})  # into a flow-style mapping
    with pytest.raises(NotEditable):
        edit_yaml(text, {("b",): "1"})  # a mapping is not a single value


def test_committed_optimized_yaml_is_the_export_of_the_amplitude_problem():
    """configs/optimized.yaml is written by `vsopt run configs/optimize_amplitude.yaml` (results/optimize_amplitude/
    optimized.yaml, copied); the shipped example is the same file."""
    text = (ROOT / "configs" / "optimized.yaml").read_text()
    assert text.startswith("# Optimized design from configs/optimize_amplitude.yaml (config hash ")
    assert text == (ROOT / "vsopt" / "examples" / "optimized.yaml").read_text()
    params = read_yaml(text, "x")["parameters"]
    assert params["ky"].endswith(" kN/m") and params["z5"].endswith(" mm") and params["beta"].endswith(" deg")
    assert all(significant_digits(NUMBER.match(params[n]).group(1)) <= WRITTEN_DIGITS for n in ("ky", "kz5", "z5"))
    assert np.isfinite(vsopt.load(text).parameters().vector()).all()
