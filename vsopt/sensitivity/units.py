"""The ``units`` block of sensitivity.json: the SI unit of every number, keyed by dotted path.

Every unit is derived from the tables: an output's from the metric table (:data:`.outputs.UNITS`), a design
variable's and a parameter's from the parameter table, a setting's from the config schema. A derivative is
its quantity's unit per its parameter's (``Hz/(N/m)``); a normalized sensitivity is an elasticity ("1") or a
relative change per unit of the parameter (``1/deg``, ``1/mm``, or 1 per its SI unit where its value is zero:
:func:`.local.normalization`). Sobol' indices are shares of variance ("1"); Morris' elementary effects are
changes of the output over the range scaled to [0, 1] (SALib's unscaled effects), so in the output's unit.
"""

from __future__ import annotations

from ..model.parameters import PARAMETER_UNITS
from ..optimize.design import variable_unit
from ..report.units import config_key_unit, numeric_paths, per
from .local import PER_UNIT
from .outputs import UNITS


def quantity_unit(name: str) -> str:
    """The SI unit of an output (a metric or a natural frequency) or of a design variable (a parameter, or the
    deck's inclination)."""
    return UNITS[name] if name in UNITS else variable_unit(name)


def normalized_unit(parameter: str, label: str) -> str:
    """The unit of a normalized sensitivity to ``parameter`` given its normalization ``label``
    (:func:`.local.normalization`): "1" for an elasticity, else 1 per the unit it is taken per."""
    if label == "elasticity":
        return "1"
    return per("1", PER_UNIT[parameter][0] if parameter in PER_UNIT else PARAMETER_UNITS[parameter])


def _derivative_block_unit(block: dict, rest: tuple[str, ...]) -> str | None:
    """A local or optimum block: values, parameters, and the derivatives of quantity ``rest[1]`` by ``rest[2]``."""
    kind = rest[0]
    if kind in ("outputs", "parameters", "design") and len(rest) == 2:
        return quantity_unit(rest[1])
    if kind == "objective" and len(rest) == 1:
        return quantity_unit("objective")
    if kind == "derivatives_si" and len(rest) == 3:
        return per(quantity_unit(rest[1]), PARAMETER_UNITS[rest[2]])
    if kind == "normalized" and len(rest) == 3:
        return normalized_unit(rest[2], block["normalization"][rest[2]])
    return None


def unit_at(summary: dict, path: tuple[str, ...]) -> str | None:
    """The SI unit of the number at ``path`` of a sensitivity summary, or None where no rule gives one."""
    head, rest = path[0], path[1:]
    if head == "settings":
        return config_key_unit(("sensitivity", *rest))
    if head == "ranges" and len(rest) == 1:
        return PARAMETER_UNITS[rest[0]]
    if head == "time_s":
        return "s"
    if head in ("sobol", "morris") and rest[0] != "indices":
        return "1"  # sample and trajectory counts
    if head == "sobol":
        return "1"
    if head in ("morris", "tornado"):  # morris.indices.<output>..., tornado.<output>...
        return quantity_unit(rest[1] if head == "morris" else rest[0])
    if head in ("local", "optimum"):
        return _derivative_block_unit(summary[head], rest)
    return None


def sensitivity_units(summary: dict, skip: tuple[str, ...] = ("meta", "units")) -> dict:
    """``{dotted path: unit}`` for every number of a sensitivity summary (list positions left out); a number
    no rule covers is listed with ``None`` (a test keeps that list empty)."""
    out = {}
    for path, _, _ in numeric_paths({k: v for k, v in summary.items() if k not in skip}):
        key = ".".join(path)
        if key not in out:
            out[key] = unit_at(summary, path)
    return out
