"""Design variables: which parameters are free, their bounds and their scaling.

The optimizer works on z in [0, 1]^n, value = lower + (upper - lower) z, so that a
stiffness of 1e6 N/m and a position of 0.3 m are both order one for IPOPT; the
model still sees SI values through one symbolic parameter column.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.parameters import N_PARAMETERS, PARAMETER_INDEX, Parameters


@dataclass(frozen=True)
class DesignSpace:
    """Names, bounds (SI) and start of the design variables; every other parameter is fixed."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    start: np.ndarray  # SI values
    fixed: Parameters  # the config's parameters (design entries are overwritten)

    @classmethod
    def from_config(cls, optimize, params: Parameters) -> "DesignSpace":
        names = tuple(optimize.variables)
        lo = np.array([optimize.variables[n].lower for n in names])
        hi = np.array([optimize.variables[n].upper for n in names])
        given = [optimize.variables[n].initial for n in names]
        start = np.array([g if g is not None else getattr(params, n) for n, g in zip(names, given)])
        return cls(names, lo, hi, np.clip(start, lo, hi), params)

    @property
    def size(self) -> int:
        return len(self.names)

    def to_scaled(self, values) -> np.ndarray:
        return (np.asarray(values, dtype=float) - self.lower) / (self.upper - self.lower)

    def from_scaled(self, z) -> np.ndarray:
        return self.lower + (self.upper - self.lower) * np.asarray(z, dtype=float)

    def nlp_parameters(self) -> np.ndarray:
        """Numeric NLP parameters of this case: the fixed model parameters, then the bounds."""
        return np.concatenate([self.fixed.vector(), self.lower, self.upper])

    def n_nlp_parameters(self) -> int:
        return N_PARAMETERS + 2 * self.size

    def symbolic_parameters(self, z, P):
        """The model's parameter column (SX or MX) from z and the NLP parameters P (see :meth:`nlp_parameters`).

        The fixed values and the bounds are symbolic too, so one built NLP serves every
        case with the same variables (a study's cases, a sensitivity's perturbations).
        """
        n = self.size
        lower, upper = P[N_PARAMETERS : N_PARAMETERS + n], P[N_PARAMETERS + n :]
        entries = [P[i] for i in range(N_PARAMETERS)]
        for i, name in enumerate(self.names):
            entries[PARAMETER_INDEX[name]] = lower[i] + (upper[i] - lower[i]) * z[i]
        return ca.vertcat(*entries)

    def with_values(self, fixed: Parameters | None = None, lower=None, upper=None, start=None) -> "DesignSpace":
        """The same variables with other fixed parameters, bounds or start."""
        return DesignSpace(
            self.names,
            self.lower if lower is None else np.asarray(lower, dtype=float),
            self.upper if upper is None else np.asarray(upper, dtype=float),
            self.start if start is None else np.asarray(start, dtype=float),
            self.fixed if fixed is None else fixed,
        )

    def parameters(self, values) -> Parameters:
        return self.fixed.replace(**dict(zip(self.names, map(float, values))))

    def as_dict(self, values) -> dict[str, float]:
        return dict(zip(self.names, map(float, values)))

    def samples(self, count: int, seed: int) -> np.ndarray:
        """``count`` scaled starts drawn uniformly in the bounds (reproducible by ``seed``)."""
        return np.random.default_rng(seed).uniform(0.0, 1.0, size=(count, self.size))
