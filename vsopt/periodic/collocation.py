"""Direct collocation on N intervals with CasADi's collocation points (Radau or Legendre)."""

from __future__ import annotations

import casadi as ca
import numpy as np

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

    def __init__(self, model, intervals: int = 40, degree: int = 3, scheme: str = "radau"):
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

    def equations(self, w, p):
        h = 1.0 / self.N
        W = self._blocks(w)
        g = []
        for k in range(self.N):
            Xk = [W[NX * r : NX * (r + 1), k] for r in range(self.d + 1)]
            for j in range(1, self.d + 1):
                slope = sum(self.C[r, j] * Xk[r] for r in range(self.d + 1))
                tau = (k + self.tau_c[j]) * h
                g.append(slope - h * scaled_ode(self.model, Xk[j], tau, p))
            end = sum(self.D[r] * Xk[r] for r in range(self.d + 1))
            g.append(end - W[0:NX, (k + 1) % self.N])
        return ca.vertcat(*g)

    def node_states(self, w):
        return self._blocks(w)[0:NX, :]

    def guess_tau(self) -> np.ndarray:
        k = np.arange(self.N)[:, None]
        return ((k + self.tau_c[None, :]) / self.N).ravel()
