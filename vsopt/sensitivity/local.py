"""Local sensitivities: exact derivatives of the key outputs, normalized.

For a parameter p and an output y the table holds the elasticity d ln y / d ln p
(the relative change of y per relative change of p). For parameters that are angles
or coordinates (they can be zero, and their size is arbitrary) it holds instead the
relative change of y per unit of p, d ln y / dp, per degree or per millimetre.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.parameters import PARAMETER_NAMES, Parameters
from .outputs import OutputModel

#: parameters reported per unit instead of per relative change: (unit, size of the unit in SI)
PER_UNIT = {
    "beta": ("deg", np.pi / 180),
    "x5": ("mm", 1e-3),
    "y5": ("mm", 1e-3),
    "z5": ("mm", 1e-3),
    "r_c": ("mm", 1e-3),
}


def normalization(name: str, value: float) -> tuple[str, float]:
    """(label, factor): d ln y / d ln p = dy/dp * factor / y, or per unit for angles, coordinates and zeros."""
    if name in PER_UNIT or value == 0:
        unit, size = PER_UNIT.get(name, ("SI unit", 1.0))
        return f"1/{unit}", size
    return "elasticity", value


@dataclass(frozen=True)
class LocalSensitivity:
    outputs: tuple[str, ...]
    values: np.ndarray  # (n_out,)
    parameters: tuple[str, ...]
    nominal: np.ndarray  # (26,)
    derivatives: np.ndarray  # (n_out, 26), SI
    normalized: np.ndarray  # (n_out, 26)
    units: tuple[str, ...]  # per parameter: "elasticity" or "1/deg", "1/mm"

    def as_dict(self) -> dict:
        return {
            "outputs": dict(zip(self.outputs, self.values)),
            "parameters": dict(zip(self.parameters, self.nominal)),
            "normalization": dict(zip(self.parameters, self.units)),
            "normalized": {o: dict(zip(self.parameters, row)) for o, row in zip(self.outputs, self.normalized)},
            "derivatives_si": {o: dict(zip(self.parameters, row)) for o, row in zip(self.outputs, self.derivatives)},
        }

    def top(self, output: str, n: int = 3) -> list[tuple[str, float]]:
        """The n parameters with the largest |normalized sensitivity| of ``output`` (elasticities only)."""
        i = self.outputs.index(output)
        rows = [(p, v) for p, v, u in zip(self.parameters, self.normalized[i], self.units) if u == "elasticity"]
        return sorted(rows, key=lambda pv: -abs(pv[1]))[:n]


def local_sensitivity(outputs: OutputModel, params: Parameters) -> LocalSensitivity:
    p = params.vector()
    y, J = outputs.values_and_jacobian(p)
    norm = np.zeros_like(J)
    units = []
    for k, name in enumerate(PARAMETER_NAMES):
        label, factor = normalization(name, p[k])
        norm[:, k] = J[:, k] * factor / np.where(y != 0, y, np.nan)
        units.append(label)
    return LocalSensitivity(outputs.names, y, PARAMETER_NAMES, p, J, norm, tuple(units))
