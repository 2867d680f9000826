"""Lagrange's equations (paper eq. 1), derived by CasADi from the energies.

With the Rayleigh dissipation function differentiated by the velocities (the
paper's eq. 1 prints dPhi/dq; README, point 3) the residual is

    E(q, dq, ddq, t) = d/dt(dT/d dq) - dT/dq + dPi/dq + dPhi/d dq - Q = 0,

where d/dt(dT/d dq) = (d p/dq) dq + (d p/d dq) ddq with p = dT/d dq. The mass
matrix is the Hessian of T in the velocities.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .energies import Energies


@dataclass(frozen=True)
class EquationsOfMotion:
    """Symbolic pieces of M(q) ddq + h(q, dq, t) = 0."""

    residual: ca.SX  # E(q, dq, ddq, t, p)
    mass: ca.SX  # M(q) = d^2 T / d dq^2
    bias: ca.SX  # h = E at ddq = 0
    ddq: ca.SX  # explicit accelerations -M^-1 h
    force: ca.SX  # generalized force Q(q, t)


def derive(energies: Energies, q, dq, ddq) -> EquationsOfMotion:
    """Apply eq. (1) to ``energies`` with generalized coordinates ``q``."""
    T, Pi, Phi, Q = energies.T, energies.Pi, energies.Phi, energies.Q
    momentum = ca.gradient(T, dq)
    mass = ca.jacobian(momentum, dq)
    dmomentum_dt = ca.jtimes(momentum, q, dq) + mass @ ddq
    residual = dmomentum_dt - ca.gradient(T, q) + ca.gradient(Pi, q) + ca.gradient(Phi, dq) - Q
    bias = ca.substitute(residual, ddq, ca.SX.zeros(ddq.shape))
    accel = -ca.solve(mass, bias)
    return EquationsOfMotion(residual=ca.simplify(residual), mass=mass, bias=bias, ddq=accel, force=Q)
