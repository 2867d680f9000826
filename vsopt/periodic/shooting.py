"""Multiple shooting: CasADi integrators over N equal slices of the period."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..config.schema import DEFAULT_INTERVALS
from ..model.separator import NX
from .base import Transcription, scaled_ode


class MultipleShooting(Transcription):
    """Unknowns: the states at tau = k / N, k = 0..N-1; equations: continuity and x(1) = x(0)."""

    name = "shooting"

    def __init__(
        self,
        model,
        intervals: int = DEFAULT_INTERVALS["shooting"],
        plugin: str = "cvodes",
        abstol: float = 1e-12,
        reltol: float = 1e-10,
    ):
        super().__init__(model)
        self.N = intervals
        x = ca.SX.sym("x", NX)
        tau = ca.SX.sym("tau")
        p = ca.SX.sym("p", model.linear.size1_in(0))
        tau0 = ca.SX.sym("tau0")
        dae = {"x": x, "t": tau, "p": ca.vertcat(p, tau0), "ode": scaled_ode(model, x, tau0 + tau, p)}
        opts = {"abstol": abstol, "reltol": reltol} if plugin in ("cvodes", "idas") else {}
        self.step = ca.integrator("shooting_step", plugin, dae, 0.0, 1.0 / intervals, opts)

    def n_unknowns(self) -> int:
        return NX * self.N

    def node_tau(self) -> np.ndarray:
        return np.arange(self.N) / self.N

    def equations(self, w, p):
        X = ca.reshape(w, NX, self.N)
        taus = ca.DM(self.node_tau()).T
        P = ca.vertcat(p if p.shape[1] == self.N else ca.repmat(p, 1, self.N), taus)
        end = self.step.map(self.N)(x0=X, p=P)["xf"]
        nxt = ca.horzcat(X[:, 1:], X[:, 0])
        return ca.vec(end - nxt)

    def node_states(self, w):
        return ca.reshape(w, NX, self.N)

    def guess_tau(self) -> np.ndarray:
        return self.node_tau()
