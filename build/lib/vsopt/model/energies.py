"""The energies of the separator (paper section 4) as CasADi SX expressions.

Built from sums over the five connection points (eq. 9-13), never from the
paper's expanded forms, so that the same code serves both kinematic variants
and both spring-frame conventions.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .kinematics import Kinematics
from .parameters import PARAMETER_INDEX

#: Spring-frame conventions (README, "Conventions"): ``corrected`` turns the
#: leaf-spring frame by -beta so that the force of eq. (14) stays perpendicular to
#: the springs' longitudinal axis at every beta; ``paper`` is eq. (10) literally.
SPRING_FRAMES = ("corrected", "paper")


def par(p, name: str):
    """The symbol of parameter ``name`` inside the parameter column ``p``."""
    return p[PARAMETER_INDEX[name]]


@dataclass(frozen=True)
class Energies:
    """T, Pi, Phi and the generalized force Q of one model variant."""

    T: ca.SX
    Pi: ca.SX
    Phi: ca.SX
    Q: ca.SX


def spring_points(p) -> list[ca.SX]:
    """Leaf-spring attachment points 1-4 of table 1 in the body frame."""
    y1, z1 = par(p, "y1"), par(p, "z1")
    return [ca.vertcat(0, sy * y1, sz * z1) for sy, sz in ((1, 1), (1, -1), (-1, -1), (-1, 1))]


def coupling_point(p) -> ca.SX:
    """Coupling point 5: (-r_c cos beta, r_c sin beta, z5) plus the offsets x5, y5.

    The paper's table prints y5 = r_c cos(beta); the shaft axes lie on the line
    through O1 perpendicular to the force (sin beta, cos beta, 0), so the point on
    that line at distance r_c is (-r_c cos beta, r_c sin beta) (README, point 1).
    """
    beta, rc = par(p, "beta"), par(p, "r_c")
    return ca.vertcat(par(p, "x5") - rc * ca.cos(beta), par(p, "y5") + rc * ca.sin(beta), par(p, "z5"))


def spring_frame_rotation(p, convention: str) -> ca.SX:
    """R_beta^T of eq. (10) (``paper``) or R_(-beta)^T (``corrected``)."""
    if convention not in SPRING_FRAMES:
        raise ValueError(f"unknown spring frame {convention!r}; expected one of {SPRING_FRAMES}")
    b = par(p, "beta") if convention == "paper" else -par(p, "beta")
    c, s = ca.cos(b), ca.sin(b)
    return ca.vertcat(ca.horzcat(c, s, 0), ca.horzcat(-s, c, 0), ca.horzcat(0, 0, 1))


def point_displacement(q, p, r, kin: Kinematics) -> ca.SX:
    """Eq. (9): displacement r_O1 + R r - r of a body point r in the fixed frame."""
    R = kin.rotation(q[3], q[4], q[5])
    return q[0:3] + R @ r - r


def build_energies(q, dq, t, p, kin: Kinematics, spring_frame: str) -> Energies:
    """Kinetic, potential and dissipative energy and the excitation Q."""
    M = par(p, "M")
    J = ca.vertcat(par(p, "Jx1"), par(p, "Jy1"), par(p, "Jz1"))
    w = kin.angular_velocity(q[3], q[4], q[5], dq[3], dq[4], dq[5])
    T = 0.5 * M * ca.dot(dq[0:3], dq[0:3]) + 0.5 * ca.dot(J, w**2)  # eq. (2)/(8)

    Rs = spring_frame_rotation(p, spring_frame)
    k_leaf = ca.vertcat(par(p, "kx"), par(p, "ky"), par(p, "kz"))
    b_leaf = ca.vertcat(par(p, "bx"), par(p, "by"), par(p, "bz"))
    k_c = ca.vertcat(par(p, "kx5"), par(p, "ky5"), par(p, "kz5"))
    b_c = ca.vertcat(par(p, "bx5"), par(p, "by5"), par(p, "bz5"))

    Pi = 0
    Phi = 0
    elements = [(r, Rs, k_leaf, b_leaf) for r in spring_points(p)]
    elements.append((coupling_point(p), ca.SX.eye(3), k_c, b_c))
    for r, frame, k, b in elements:
        delta = frame @ point_displacement(q, p, r, kin)  # eq. (9)-(10)
        ddelta = ca.jtimes(delta, q, dq)  # velocity of the connection point
        Pi += 0.5 * ca.dot(k, delta**2)  # eq. (12)
        Phi += 0.5 * ca.dot(b, ddelta**2)  # eq. (13)

    beta = par(p, "beta")
    F = par(p, "m_d") * par(p, "e") * par(p, "omega") ** 2  # eq. (14)
    P = F * ca.sin(par(p, "omega") * t) * ca.vertcat(ca.sin(beta), ca.cos(beta), 0)
    R = kin.rotation(q[3], q[4], q[5])
    Q = ca.vertcat(R @ P, 0, 0, 0)  # eq. (15): force at O1, no moment about O1
    return Energies(T=T, Pi=Pi, Phi=Phi, Q=Q)
