"""Design variables: which parameters are free, their bounds and their scaling.

The optimizer works on z in [0, 1]^n, value = lower + (upper - lower) z, so that a
stiffness of 1e6 N/m and a position of 0.3 m are both order one for IPOPT; the
model still sees SI values through one symbolic parameter column.

With a ``process:`` section the deck's gravity vector (frame coordinates, m/s^2) follows the
bounds among the NLP parameters, so that one built NLP serves every inclination; the deck's
inclination alpha may itself be a design variable (``inclination``, rad: gravity
g (-cos alpha, sin alpha, 0), :meth:`vsopt.analysis.material.deck.Deck.inclined`).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..analysis.material.deck import Deck
from ..config.schema import PROCESS_VARIABLES
from ..model.parameters import N_PARAMETERS, PARAMETER_INDEX, PARAMETER_UNITS, Parameters


def variable_unit(name: str) -> str:
    """The SI unit of a design variable (a model parameter's, or the inclination's rad)."""
    return PROCESS_VARIABLES.get(name) or PARAMETER_UNITS[name]


@dataclass(frozen=True)
class DesignSpace:
    """Names, bounds (SI) and start of the design variables; every other parameter is fixed."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    start: np.ndarray  # SI values
    fixed: Parameters  # the config's parameters (design entries are overwritten)
    gravity: np.ndarray | None = None  # (3,) the process's gravity on the material (frame, m/s^2); None: no process

    @classmethod
    def from_config(cls, optimize, params: Parameters, process=None) -> DesignSpace:
        names = tuple(optimize.variables)
        lo = np.array([optimize.variables[n].lower for n in names])
        hi = np.array([optimize.variables[n].upper for n in names])
        given = [optimize.variables[n].initial for n in names]
        fixed_alpha = (process.inclination or 0.0) if process is not None else 0.0
        start = np.array(
            [
                g if g is not None else fixed_alpha if n == "inclination" else getattr(params, n)
                for n, g in zip(names, given)
            ]
        )
        gravity = None if process is None else np.asarray(Deck.from_config(process).gravity, dtype=float)
        return cls(names, lo, hi, np.clip(start, lo, hi), params, gravity)

    @property
    def size(self) -> int:
        return len(self.names)

    def to_scaled(self, values) -> np.ndarray:
        return (np.asarray(values, dtype=float) - self.lower) / (self.upper - self.lower)

    def from_scaled(self, z) -> np.ndarray:
        return self.lower + (self.upper - self.lower) * np.asarray(z, dtype=float)

    def nlp_parameters(self) -> np.ndarray:
        """Numeric NLP parameters of this case: the fixed model parameters, the bounds, the gravity (with a process)."""
        extra = [] if self.gravity is None else [self.gravity]
        return np.concatenate([self.fixed.vector(), self.lower, self.upper, *extra])

    def n_nlp_parameters(self) -> int:
        return N_PARAMETERS + 2 * self.size + (0 if self.gravity is None else 3)

    def symbolic_gravity(self, z, P):
        """Gravity on the material (3 x 1, frame) from z and the NLP parameters: the process's, or, with the
        inclination a design variable, g (-cos alpha, sin alpha, 0) at the process's g."""
        if self.gravity is None:
            raise ValueError("the design problem has no process: section (no gravity on the material)")
        k = N_PARAMETERS + 2 * self.size
        g = P[k : k + 3]
        if "inclination" not in self.names:
            return g
        i = self.names.index("inclination")
        lower, upper = P[N_PARAMETERS + i], P[N_PARAMETERS + self.size + i]
        alpha = lower + (upper - lower) * z[i]
        return ca.norm_2(g) * ca.vertcat(-ca.cos(alpha), ca.sin(alpha), 0)

    def gravity_at(self, values) -> np.ndarray:
        """The numeric gravity vector of the design ``values`` (SI)."""
        if "inclination" not in self.names:
            return self.gravity
        alpha = float(np.asarray(values, dtype=float)[self.names.index("inclination")])
        return np.linalg.norm(self.gravity) * np.array([-np.cos(alpha), np.sin(alpha), 0.0])

    def symbolic_parameters(self, z, P):
        """The model's parameter column (SX or MX) from z and the NLP parameters P (see :meth:`nlp_parameters`).

        The fixed values and the bounds are symbolic too, so one built NLP serves every
        case with the same variables (a study's cases, a sensitivity's perturbations).
        """
        n = self.size
        lower, upper = P[N_PARAMETERS : N_PARAMETERS + n], P[N_PARAMETERS + n : N_PARAMETERS + 2 * n]
        entries = [P[i] for i in range(N_PARAMETERS)]
        for i, name in enumerate(self.names):
            if name in PARAMETER_INDEX:  # the inclination enters through symbolic_gravity
                entries[PARAMETER_INDEX[name]] = lower[i] + (upper[i] - lower[i]) * z[i]
        return ca.vertcat(*entries)

    def with_values(self, fixed: Parameters | None = None, lower=None, upper=None, start=None) -> DesignSpace:
        """The same variables with other fixed parameters, bounds or start."""
        return DesignSpace(
            self.names,
            self.lower if lower is None else np.asarray(lower, dtype=float),
            self.upper if upper is None else np.asarray(upper, dtype=float),
            self.start if start is None else np.asarray(start, dtype=float),
            self.fixed if fixed is None else fixed,
            self.gravity,
        )

    def parameters(self, values) -> Parameters:
        """The model parameters of the design ``values`` (the inclination is not one: :meth:`gravity_at`)."""
        return self.fixed.replace(**{n: float(v) for n, v in zip(self.names, values) if n in PARAMETER_INDEX})

    def as_dict(self, values) -> dict[str, float]:
        return dict(zip(self.names, map(float, values)))

    def samples(self, count: int, seed: int) -> np.ndarray:
        """``count`` scaled starts drawn uniformly in the bounds (reproducible by ``seed``)."""
        return np.random.default_rng(seed).uniform(0.0, 1.0, size=(count, self.size))
