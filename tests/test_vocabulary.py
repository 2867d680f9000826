"""One table per vocabulary: the parameters, the metrics and their units agree wherever they are used."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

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
    force = ca.Function("F", [sym], [sym[PARAMETER_INDEX["m_d"]] * sym[PARAMETER_INDEX["e"]]
                                     * sym[PARAMETER_INDEX["omega"]] ** 2])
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
