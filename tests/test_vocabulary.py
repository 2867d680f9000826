"""One table per vocabulary: the parameters, the metrics and their units agree wherever they are used."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
from conftest import unit_problems

from vsopt.config.describe import config_schema
from vsopt.config.schema import Drive, MachineParameters
from vsopt.model.parameters import PARAMETER_INDEX, PARAMETER_NAMES, PARAMETER_UNITS, PARAMETERS, Parameters


def test_parameter_fields_vector_and_symbolic_index_follow_the_table():
    assert tuple(f.name for f in dataclasses.fields(Parameters)) == PARAMETER_NAMES
    values = {n: float(i + 1) for i, n in enumerate(PARAMETER_NAMES)}  # every value distinct: a swap shows
    p = Parameters.from_mapping(values)
    v = p.vector()
    for n in PARAMETER_NAMES:
        assert v[PARAMETER_INDEX[n]] == values[n], n
    assert Parameters.from_vector(v) == p and list(p.as_dict()) == list(PARAMETER_NAMES)
    # a symbolic column indexed by name gives what the numeric object computes from its fields
    sym = ca.SX.sym("p", len(PARAMETERS))
    force = ca.Function(
        "F", [sym], [sym[PARAMETER_INDEX["m_d"]] * sym[PARAMETER_INDEX["e"]] * sym[PARAMETER_INDEX["omega"]] ** 2]
    )
    assert float(force(v)) == p.force_amplitude


def test_config_sections_are_the_parameter_table():
    fields = list(MachineParameters.model_fields) + list(Drive.model_fields)
    assert tuple(fields) == PARAMETER_NAMES
    assert {p.name for p in PARAMETERS if p.section == "drive"} == set(Drive.model_fields)
    schema = config_schema()["$defs"]
    for section in ("MachineParameters", "Drive"):
        for name, prop in schema[section]["properties"].items():
            unit = prop.get("x-unit") or next(a["x-unit"] for a in prop["anyOf"] if "x-unit" in a)
            assert unit == PARAMETER_UNITS[name], name
    required = set(schema["MachineParameters"]["required"]) | set(schema["Drive"]["required"])
    assert required == {p.name for p in PARAMETERS if not p.optional}


def test_metric_table_is_what_every_writer_uses():
    from vsopt.analysis import sieve
    from vsopt.analysis.metrics import AGGREGATES, METRICS, PER_POINT
    from vsopt.report.study_html import SWEPT
    from vsopt.sensitivity.outputs import STEADY, UNITS
    from vsopt.sensitivity.report import LABEL
    from vsopt.study.report import CASE_METRICS

    assert sieve.AGGREGATES is AGGREGATES and sieve.PER_POINT is PER_POINT
    life = {"foundation_force_N", "transmissibility", "isolation_ratio_min", "passage_force_N", "passage_amplitude_m"}
    assert set(AGGREGATES) | set(PER_POINT) | {"nearest_mode_relative", "objective"} | life == set(METRICS)
    from vsopt.study.pareto import CRITERIA

    assert all(CRITERIA[k] == (METRICS[k].heading, METRICS[k].scale) for k in CRITERIA)
    assert set(CRITERIA) <= set(CASE_METRICS)
    for key, title, scale in SWEPT:
        assert (title, scale) == (METRICS[key].heading, METRICS[key].scale)
    assert all(UNITS[k] == METRICS[k].unit for k in STEADY) and all(LABEL[k] == METRICS[k].label for k in STEADY)
    assert set(CASE_METRICS) - {"verified"} <= set(METRICS)
    # SI in every file, degrees only where a person reads them
    assert METRICS["direction_error_max"].unit == "rad" and METRICS["direction_error_max"].display(np.pi) == 180.0


def test_sieve_block_is_si_and_one_name_per_quantity(baseline_result):
    g = baseline_result.sieve.as_dict()
    assert set(g) == {"along_mean", "along_spread", "transverse_ratio_max", "ellipticity_max", "direction_error_max"}
    assert g["direction_error_max"] == baseline_result.sieve.aggregates["direction_error_max"]
    assert g["direction_error_max"] == float(np.max(baseline_result.sieve.direction_error))  # rad, per point too


def test_every_number_of_summary_json_has_a_unit(baseline_result):
    from vsopt.report.summary import analysis_summary

    s = analysis_summary(baseline_result)
    units = s["units"]
    assert len(units) > 100 and unit_problems(s) == []
    # spot checks against the quantities' definitions
    assert units["parameters.kx"] == "N/m" and units["parameters.beta"] == "rad"
    assert units["steady_amplitude.y"] == "m" and units["steady_amplitude.psi"] == "rad"
    assert units["sieve.direction_error_max"] == "rad" and units["sieve.along_spread"] == "1"
    assert units["foundation.force_amplitude_N.y"] == "N" and units["spectrum_peaks_hz.free"] == "Hz"
    assert units["modes.shape.y"] == "kg^-1/2"  # mass-normalized: v^T M v = 1
