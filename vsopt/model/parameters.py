"""The separator's parameter vector: names, units and order.

Every model Function takes the parameters as one symbolic column ``p`` in the
order of :data:`PARAMETERS`, so that any of them can be a design variable or a
sensitivity input without rebuilding the model. Inside vsopt everything is SI.

:data:`PARAMETERS` is the one table of the parameters: the fields of
:class:`Parameters` (and so :meth:`Parameters.vector`) and the config's
``parameters:`` and ``drive:`` sections (:mod:`vsopt.config.schema`) are derived
from it, so their names, order and units cannot disagree with the symbolic index.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, make_dataclass
from typing import Literal

import numpy as np


@dataclass(frozen=True)
class ParameterInfo:
    """Name, SI unit, meaning and plausible range of one model parameter.

    ``low``/``high`` bound what vsopt accepts (closed; ``positive`` makes 0 itself
    refused): far beyond any vibration separator, but inside the range where the
    model's products of masses, stiffnesses and squared frequencies stay finite
    (``kx: 1e308`` or ``M: 1e-308`` would overflow it). ``section`` is the config
    section that holds the parameter; ``optional`` ones (the coupling position: r_c,
    or x5 and y5) may be left out of it.
    """

    name: str
    unit: str
    desc: str
    nonnegative: bool = True
    positive: bool = False
    low: float = 0.0
    high: float = math.inf
    section: Literal["parameters", "drive"] = "parameters"
    optional: bool = False

    def problem(self, value: float) -> str | None:
        """Why ``value`` (SI) cannot be this parameter, or None.

        Examples
        --------
        >>> PARAMETERS[0].problem(-3.0)
        'must be > 0 kg'
        >>> PARAMETERS[0].problem(67.1) is None
        True
        """
        if self.positive and value <= 0:
            return f"must be > 0 {self.unit}"
        if self.nonnegative and value < 0:
            return f"must be >= 0 {self.unit}"
        slack = 1e-12 * max(abs(self.low), abs(self.high), 1.0)  # 90 deg converted to rad and back
        if not self.low - slack <= value <= self.high + slack:
            return f"{value:.6g} {self.unit} is outside the plausible range {self.range_text}"
        return None

    @property
    def range_text(self) -> str:
        text = f"{self.low:g} to {self.high:g} {self.unit}"
        if self.unit == "rad":
            text += f" ({math.degrees(self.low):g} to {math.degrees(self.high):g} deg)"
        return text


_MASS = dict(positive=True, low=1e-3, high=1e6)  # 1 g to 1000 t
_INERTIA = dict(positive=True, low=1e-6, high=1e7)
_STIFFNESS = dict(high=1e10)  # N/m; 0 allowed (a direction without a spring)
_DAMPING = dict(high=1e8)  # N s/m
_SPACING = dict(positive=True, low=1e-4, high=100.0)  # m
_OFFSET = dict(nonnegative=False, low=-100.0, high=100.0)  # m

#: The model parameters in the order of the symbolic vector ``p``.
PARAMETERS: tuple[ParameterInfo, ...] = (
    ParameterInfo("M", "kg", "mass of the vibrating frame", **_MASS),
    ParameterInfo("Jx1", "kg*m^2", "principal moment of inertia about x1", **_INERTIA),
    ParameterInfo("Jy1", "kg*m^2", "principal moment of inertia about y1", **_INERTIA),
    ParameterInfo("Jz1", "kg*m^2", "principal moment of inertia about z1", **_INERTIA),
    ParameterInfo("kx", "N/m", "leaf-spring stiffness along x_sp (each of four)", **_STIFFNESS),
    ParameterInfo("ky", "N/m", "leaf-spring stiffness along y_sp (each of four)", **_STIFFNESS),
    ParameterInfo("kz", "N/m", "leaf-spring stiffness along z_sp (each of four)", **_STIFFNESS),
    ParameterInfo("bx", "N*s/m", "leaf-spring damping along x_sp (each of four)", **_DAMPING),
    ParameterInfo("by", "N*s/m", "leaf-spring damping along y_sp (each of four)", **_DAMPING),
    ParameterInfo("bz", "N*s/m", "leaf-spring damping along z_sp (each of four)", **_DAMPING),
    ParameterInfo("kx5", "N/m", "flexible-coupling stiffness along x", **_STIFFNESS),
    ParameterInfo("ky5", "N/m", "flexible-coupling stiffness along y", **_STIFFNESS),
    ParameterInfo("kz5", "N/m", "flexible-coupling stiffness along z", **_STIFFNESS),
    ParameterInfo("bx5", "N*s/m", "flexible-coupling damping along x", **_DAMPING),
    ParameterInfo("by5", "N*s/m", "flexible-coupling damping along y", **_DAMPING),
    ParameterInfo("bz5", "N*s/m", "flexible-coupling damping along z", **_DAMPING),
    ParameterInfo("y1", "m", "leaf-spring attachment half-spacing along y1 (points at +-y1)", **_SPACING),
    ParameterInfo("z1", "m", "leaf-spring attachment half-spacing along z1 (points at +-z1)", **_SPACING),
    ParameterInfo("r_c", "m", "distance of the coupling point from O1 along the shaft line", high=100.0, optional=True),
    ParameterInfo("x5", "m", "coupling point x offset (added to -r_c cos beta)", optional=True, **_OFFSET),
    ParameterInfo("y5", "m", "coupling point y offset (added to r_c sin beta)", optional=True, **_OFFSET),
    ParameterInfo("z5", "m", "coupling point z coordinate", **_OFFSET),
    # The paper's range of the separator's position (section 2); the spring frame conventions are tested there.
    ParameterInfo("beta", "rad", "inclination of the excitation force from O1y1 towards O1x1", high=math.pi / 2),
    ParameterInfo("m_d", "kg", "unbalanced mass of the shafts", high=1e4, section="drive"),
    ParameterInfo("e", "m", "eccentricity of the unbalanced mass", high=10.0, section="drive"),
    ParameterInfo(
        "omega",
        "rad/s",
        "angular velocity of the shafts (excitation frequency)",
        positive=True,
        low=1e-2,
        high=1e4,
        section="drive",
    ),
)

PARAMETER_NAMES: tuple[str, ...] = tuple(p.name for p in PARAMETERS)
#: SI unit of each parameter, by name.
PARAMETER_UNITS: dict[str, str] = {p.name: p.unit for p in PARAMETERS}
#: The table entry of each parameter, by name.
PARAMETER_INFO: dict[str, ParameterInfo] = {p.name: p for p in PARAMETERS}
PARAMETER_INDEX: dict[str, int] = {n: i for i, n in enumerate(PARAMETER_NAMES)}
N_PARAMETERS = len(PARAMETERS)

#: Generalized coordinates, in the order of q.
COORDINATES: tuple[str, ...] = ("x", "y", "z", "psi", "theta", "phi")
COORDINATE_UNITS: tuple[str, ...] = ("m", "m", "m", "rad", "rad", "rad")


class ParameterValues:
    """Methods of :class:`Parameters`, whose fields are the names of :data:`PARAMETERS`, in its order."""

    @classmethod
    def from_mapping(cls, values: Mapping[str, float]) -> Parameters:
        unknown = set(values) - set(PARAMETER_NAMES)
        if unknown:
            raise KeyError(f"unknown parameter(s): {sorted(unknown)}")
        return cls(**{n: float(values[n]) for n in PARAMETER_NAMES})

    @classmethod
    def from_vector(cls, vector) -> Parameters:
        v = np.asarray(vector, dtype=float).ravel()
        if v.size != N_PARAMETERS:
            raise ValueError(f"expected {N_PARAMETERS} parameters, got {v.size}")
        return cls(*map(float, v))

    def vector(self) -> np.ndarray:
        """The parameters as the column the CasADi Functions take (the order of :data:`PARAMETERS`)."""
        return np.array([getattr(self, n) for n in PARAMETER_NAMES], dtype=float)

    def as_dict(self) -> dict[str, float]:
        return {n: getattr(self, n) for n in PARAMETER_NAMES}

    def replace(self, **changes: float) -> Parameters:
        d = self.as_dict()
        for k, v in changes.items():
            if k not in d:
                raise KeyError(f"unknown parameter {k!r}")
            d[k] = float(v)
        return type(self)(**d)

    @property
    def force_amplitude(self) -> float:
        """Amplitude F = m_d e omega^2 of the excitation force (eq. 14), N."""
        return self.m_d * self.e * self.omega**2

    @property
    def coupling_point(self) -> tuple[float, float, float]:
        """Effective coupling point (x5, y5, z5) in the body frame, m."""
        return (
            self.x5 - self.r_c * np.cos(self.beta),
            self.y5 + self.r_c * np.sin(self.beta),
            self.z5,
        )


#: Numeric values of every model parameter, SI units: one float field per entry of :data:`PARAMETERS`,
#: in its order, so that ``Parameters(*vector)`` and :meth:`~ParameterValues.vector` are inverses.
Parameters = make_dataclass("Parameters", [(p.name, float) for p in PARAMETERS], bases=(ParameterValues,), frozen=True)
Parameters.__module__ = __name__  # pickled by reference (the study's worker processes)
Parameters.__doc__ = """Numeric values of every model parameter, SI units (fields: :data:`PARAMETER_NAMES`).

Examples
--------
>>> p = Parameters.from_mapping({n: 1.0 for n in PARAMETER_NAMES})
>>> p.replace(beta=0.5).beta
0.5
"""
