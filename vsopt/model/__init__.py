"""Symbolic model of the separator (paper sections 3-4)."""

from .parameters import COORDINATE_UNITS, COORDINATES, PARAMETER_NAMES, PARAMETERS, Parameters
from .separator import ModelVariant, SeparatorModel

__all__ = [
    "COORDINATES",
    "COORDINATE_UNITS",
    "PARAMETERS",
    "PARAMETER_NAMES",
    "ModelVariant",
    "Parameters",
    "SeparatorModel",
]
