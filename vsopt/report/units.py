"""Display units of the reports: coordinates in mm and mrad (SI inside)."""

from ..model.parameters import COORDINATE_UNITS, COORDINATES

#: SI (m, rad) -> display (mm, mrad).
SCALE = 1e3

#: Display unit of each coordinate.
DISPLAY_UNIT = {c: "m" + u for c, u in zip(COORDINATES, COORDINATE_UNITS)}

SYMBOL = {"x": "x", "y": "y", "z": "z", "psi": "ψ", "theta": "θ", "phi": "φ"}
