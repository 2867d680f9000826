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
from ..model.separator import NX, SeparatorModel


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

    def equations(self, w, p):  # pragma: no cover - interface
        raise NotImplementedError

    def node_states(self, w) -> ca.SX:  # pragma: no cover - interface
        """States (12 x n) at :meth:`node_tau` from the unknowns."""
        raise NotImplementedError

    def node_tau(self) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def guess(self, harmonic: HarmonicResponse) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    # -- shared -------------------------------------------------------------
    def solver(self) -> ca.Function:
        if self._solver is None:
            w = ca.SX.sym("w", self.n_unknowns())
            p = ca.SX.sym("p", self.model.linear.size1_in(0))
            g = ca.Function(f"periodic_{self.name}_g", [w, p], [self.equations(w, p)])
            self._solver = ca.rootfinder(f"periodic_{self.name}", "newton", g, {"abstol": 1e-12, "max_iter": 30, "error_on_fail": True})
        return self._solver

    def solve(self, params: Parameters, harmonic: HarmonicResponse) -> PeriodicOrbit:
        try:
            w = np.array(self.solver()(self.guess(harmonic), params.vector())).ravel()
        except RuntimeError as exc:
            raise SimulationError(f"the periodic orbit ({self.name}) did not converge: {str(exc).strip().splitlines()[-1]}") from None
        w_sym = ca.SX.sym("w", self.n_unknowns())
        p_sym = ca.SX.sym("p", self.model.linear.size1_in(0))
        f = ca.Function("nodes", [w_sym, p_sym], [self.node_states(w_sym), ca.norm_inf(self.equations(w_sym, p_sym))])
        X, res = f(w, params.vector())
        return PeriodicOrbit(tau=self.node_tau(), x=np.array(X).T, omega=params.omega, residual=float(res))


def harmonic_states(harmonic: HarmonicResponse, tau: np.ndarray) -> np.ndarray:
    """x = [q; dq] (n, 12) of the harmonic solution at tau."""
    t = tau * 2 * np.pi / harmonic.omega
    e = np.exp(1j * harmonic.omega * t)[:, None]
    q = np.real(e * harmonic.X[None])
    dq = np.real(1j * harmonic.omega * e * harmonic.X[None])
    return np.hstack([q, dq])


