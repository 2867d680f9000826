"""Symbolic model of the separator (paper sections 3-4)."""

from .parameters import COORDINATES, COORDINATE_UNITS, PARAMETERS, PARAMETER_NAMES, Parameters
from .separator import ModelVariant, SeparatorModel

__all__ = ["COORDINATES", "COORDINATE_UNITS", "PARAMETERS", "PARAMETER_NAMES", "Parameters", "ModelVariant", "SeparatorModel"]
