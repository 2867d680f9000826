"""Periodic steady state x(0) = x(T), T = 2 pi / omega, as a root-finding problem.

A transcription turns the orbit into unknowns w and equations g(w, p) = 0 with the
parameters p symbolic, so the same equations can later sit inside the optimizer's
NLP. Time is scaled, tau = t / T in [0, 1], so the grid does not depend on omega.
Initial guess: the harmonic solution.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..analysis.harmonic import HarmonicResponse
from ..errors import SimulationError
from ..model.parameters import PARAMETER_INDEX, Parameters
from ..model.separator import SeparatorModel


def scaled_ode(model: SeparatorModel, x, tau, p):
    """dx/dtau = T f(T tau, x, p) with T = 2 pi / omega."""
    T = 2 * np.pi / p[PARAMETER_INDEX["omega"]]
    return T * model.ode(x, T * tau, p)


@dataclass(frozen=True)
class PeriodicOrbit:
    """States at the transcription's node times tau (fractions of the period)."""

    tau: np.ndarray  # (n,)
    x: np.ndarray  # (n, 12)
    omega: float
    residual: float

    @property
    def t(self) -> np.ndarray:
        return self.tau * 2 * np.pi / self.omega


class Transcription:
    """Base class: unknowns, equations and node times of one periodic transcription."""

    name = "base"

    def __init__(self, model: SeparatorModel):
        self.model = model
        self._solver = None

    # -- to implement -------------------------------------------------------
    def n_unknowns(self) -> int:  # pragma: no cover - interface
        raise NotImplementedError

    @property
    def intervals(self) -> int:
        return self.N

    def equations(self, w, p):  # pragma: no cover - interface
        """Residual (zero on the orbit); ``p`` one parameter column, or one per interval."""
        raise NotImplementedError

    def node_states(self, w) -> ca.SX:  # pragma: no cover - interface
        """States (12 x n) at :meth:`node_tau` from the unknowns."""
        raise NotImplementedError

    def node_tau(self) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def guess_tau(self) -> np.ndarray:  # pragma: no cover - interface
        """Scaled times of the unknowns' states, in the order of w (for the harmonic guess)."""
        raise NotImplementedError

    # -- shared -------------------------------------------------------------
    def guess(self, harmonic: HarmonicResponse) -> np.ndarray:
        """The harmonic solution at the unknowns' times, as w."""
        return harmonic.states(self.guess_tau() * 2 * np.pi / harmonic.omega).ravel()

    def _functions(self) -> tuple[ca.Function, ca.Function]:
        """(rootfinder, nodes): built once per transcription."""
        if self._solver is None:
            w = ca.SX.sym("w", self.n_unknowns())
            p = ca.SX.sym("p", self.model.linear.size1_in(0))
            g = self.equations(w, p)
            gf = ca.Function(f"periodic_{self.name}_g", [w, p], [g])
            solver = ca.rootfinder(
                f"periodic_{self.name}", "newton", gf, {"abstol": 1e-12, "max_iter": 30, "error_on_fail": True}
            )
            nodes = ca.Function(f"periodic_{self.name}_nodes", [w, p], [self.node_states(w), ca.norm_inf(g)])
            self._solver = (solver, nodes)
        return self._solver

    def solve(self, params: Parameters, harmonic: HarmonicResponse) -> PeriodicOrbit:
        solver, nodes = self._functions()
        try:
            w = np.array(solver(self.guess(harmonic), params.vector())).ravel()
        except RuntimeError as exc:
            raise SimulationError(
                f"the periodic orbit ({self.name}) did not converge: {str(exc).strip().splitlines()[-1]}"
            ) from None
        X, res = nodes(w, params.vector())
        return PeriodicOrbit(tau=self.node_tau(), x=np.array(X).T, omega=params.omega, residual=float(res))
