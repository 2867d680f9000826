"""Direct collocation on N intervals with CasADi's collocation points (Radau or Legendre)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..config.schema import DEFAULT_INTERVALS, Periodic, default
from ..model.separator import NX
from .base import Transcription, scaled_ode


def collocation_coefficients(degree: int, scheme: str):
    """Points tau_j (with 0), derivative matrix C[r, j] and end weights D[r] of the Lagrange basis."""
    tau = np.append(0.0, ca.collocation_points(degree, scheme))
    C = np.zeros((degree + 1, degree + 1))
    D = np.zeros(degree + 1)
    for r in range(degree + 1):
        poly = np.poly1d([1.0])
        for s in range(degree + 1):
            if s != r:
                poly *= np.poly1d([1.0, -tau[s]]) / (tau[r] - tau[s])
        D[r] = poly(1.0)
        dpoly = np.polyder(poly)
        C[r] = dpoly(tau)
    return tau, C, D


class Collocation(Transcription):
    """Unknowns per interval: the start state and the states at the collocation points."""

    name = "collocation"

    def __init__(
        self,
        model,
        intervals: int = DEFAULT_INTERVALS["collocation"],
        degree: int = default(Periodic, "degree"),
        scheme: str = default(Periodic, "scheme"),
    ):
        super().__init__(model)
        if scheme not in ("radau", "legendre"):
            raise ValueError(f"unknown collocation scheme {scheme!r}; expected 'radau' or 'legendre'")
        self.N, self.d, self.scheme = intervals, degree, scheme
        self.tau_c, self.C, self.D = collocation_coefficients(degree, scheme)

    def n_unknowns(self) -> int:
        return NX * self.N * (self.d + 1)

    def node_tau(self) -> np.ndarray:
        return np.arange(self.N) / self.N

    def _blocks(self, w):
        return ca.reshape(w, NX * (self.d + 1), self.N)

    def _interval(self) -> ca.Function:
        """Residual of one interval: collocation equations and continuity into the next start."""
        if getattr(self, "_interval_fn", None) is None:
            h = 1.0 / self.N
            Wk = ca.SX.sym("Wk", NX * (self.d + 1))
            nxt = ca.SX.sym("next", NX)
            k = ca.SX.sym("k")
            p = ca.SX.sym("p", self.model.linear.size1_in(0))
            Xk = [Wk[NX * r : NX * (r + 1)] for r in range(self.d + 1)]
            g = []
            for j in range(1, self.d + 1):
                slope = sum(self.C[r, j] * Xk[r] for r in range(self.d + 1))
                g.append(slope - h * scaled_ode(self.model, Xk[j], (k + self.tau_c[j]) * h, p))
            g.append(sum(self.D[r] * Xk[r] for r in range(self.d + 1)) - nxt)
            self._interval_fn = ca.Function("collocation_interval", [Wk, nxt, k, p], [ca.vertcat(*g)])
        return self._interval_fn

    def equations(self, w, p):
        W = self._blocks(w)
        nxt = ca.horzcat(W[0:NX, 1:], W[0:NX, 0])
        ks = ca.DM(np.arange(self.N)).T
        P = p if p.shape[1] == self.N else ca.repmat(p, 1, self.N)
        return ca.vec(self._interval().map(self.N)(W, nxt, ks, P))

    def node_states(self, w):
        return self._blocks(w)[0:NX, :]

    def guess_tau(self) -> np.ndarray:
        k = np.arange(self.N)[:, None]
        return ((k + self.tau_c[None, :]) / self.N).ravel()
