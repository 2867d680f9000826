"""What each leaf spring and the coupling passes to the foundation, as CasADi expressions.

Each elastic element joins a body point r_i to the foundation (paper section 4.2). Its
deflection in its own frame is A_i Delta_i (A_i the spring-frame rotation of eq. 10 for
the leaf springs, the identity for the coupling; Delta_i of eq. 9), and the force it puts
on the foundation, in the fixed frame, is the negative of the force on the frame:

    F_i = A_i^T diag(k_i) A_i Delta_i  +  A_i^T diag(b_i) A_i dDelta_i/dt,

the same stiffness and damping matrices that build Pi (eq. 12) and Phi (eq. 13), so that
dPi/dq = sum_i (dDelta_i/dq)^T A_i^T diag(k_i) A_i Delta_i is the elastic part. Nonlinear in q
(the kinematic variant's R(q)); its linearization at rest is what the harmonic solution uses.
"""

from __future__ import annotations

import functools

import casadi as ca

from .energies import coupling_point, par, point_displacement, spring_frame_rotation, spring_points
from .kinematics import get_kinematics
from .parameters import N_PARAMETERS
from .separator import NQ, NX, ModelVariant

#: The elements that carry the frame, in the order of the columns of every support output.
SUPPORTS: tuple[str, ...] = ("spring1", "spring2", "spring3", "spring4", "coupling")
N_SUPPORTS = len(SUPPORTS)
#: Which elements are leaf springs (their deflection is in the spring frame x_sp, y_sp, z_sp).
LEAF_SPRINGS: tuple[str, ...] = SUPPORTS[:4]


def support_expressions(q, dq, p, variant: ModelVariant):
    """Deflections (element frame) and elastic and damping forces on the foundation (fixed frame).

    Returns three 3 x 5 SX matrices, one column per element of :data:`SUPPORTS`.
    """
    kin = get_kinematics(variant.kinematics)
    Rs = spring_frame_rotation(p, variant.spring_frame)
    k_leaf = ca.vertcat(par(p, "kx"), par(p, "ky"), par(p, "kz"))
    b_leaf = ca.vertcat(par(p, "bx"), par(p, "by"), par(p, "bz"))
    k_c = ca.vertcat(par(p, "kx5"), par(p, "ky5"), par(p, "kz5"))
    b_c = ca.vertcat(par(p, "bx5"), par(p, "by5"), par(p, "bz5"))
    elements = [(r, Rs, k_leaf, b_leaf) for r in spring_points(p)]
    elements.append((coupling_point(p), ca.SX.eye(3), k_c, b_c))
    deflection, elastic, damping = [], [], []
    for r, A, k, b in elements:
        delta = A @ point_displacement(q, p, r, kin)
        ddelta = ca.jtimes(delta, q, dq)
        deflection.append(delta)
        elastic.append(A.T @ (k * delta))
        damping.append(A.T @ (b * ddelta))
    return ca.horzcat(*deflection), ca.horzcat(*elastic), ca.horzcat(*damping)


@functools.lru_cache(maxsize=8)
def build_support_function(variant: ModelVariant) -> ca.Function:
    """``supports(x, p) -> (deflection, elastic, damping)``, each 3 x 5, x = [q; dq]."""
    x = ca.SX.sym("x", NX)
    p = ca.SX.sym("p", N_PARAMETERS)
    outs = support_expressions(x[:NQ], x[NQ:], p, variant)
    return ca.Function("supports", [x, p], list(outs), ["x", "p"], ["deflection", "elastic", "damping"])
