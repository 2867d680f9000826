"""The symbolic separator model: one object holding every CasADi Function.

All Functions take the parameter column ``p`` (order of
:data:`vsopt.model.parameters.PARAMETERS`) as a symbolic input, so the
simulator, the optimizer and the sensitivities differentiate through one graph.
SX is chosen here, once, for the whole model.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .energies import SPRING_FRAMES, build_energies, point_displacement
from .kinematics import get_kinematics, rotation_function
from .lagrange import derive
from .parameters import N_PARAMETERS, PARAMETER_INDEX, Parameters

NQ = 6
NX = 2 * NQ


@dataclass(frozen=True)
class ModelVariant:
    """The structural choices that change the equations (not the parameters)."""

    kinematics: str = "small_angle"
    spring_frame: str = "corrected"

    def __post_init__(self):
        get_kinematics(self.kinematics)
        if self.spring_frame not in SPRING_FRAMES:
            raise ValueError(f"unknown spring frame {self.spring_frame!r}; expected one of {SPRING_FRAMES}")


@dataclass(frozen=True, eq=False)
class SeparatorModel:
    """CasADi Functions of the 6-DOF rigid-body separator.

    Functions (all named):

    ``residual(q, dq, ddq, t, p) -> E``
        Lagrange residual, zero on the motion.
    ``ode(x, t, p) -> dx``
        First-order form with x = [q; dq].
    ``energy(x, p) -> (T, Pi, Phi)``
        Kinetic and potential energy and the Rayleigh dissipation function.
    ``linear(p) -> (M, C, K, f)``
        Linearization at the static equilibrium x = 0; the force at equilibrium
        is f sin(omega t).
    ``displacement(q, p, r) -> d``
        Fixed-frame displacement of body point r (3 x n, one point a column).

    Examples
    --------
    >>> model = SeparatorModel.build()
    >>> model.ode.name()
    'ode'
    """

    variant: ModelVariant
    residual: ca.Function
    ode: ca.Function
    energy: ca.Function
    linear: ca.Function
    displacement_point: ca.Function

    @classmethod
    def build(cls, variant: ModelVariant | None = None) -> "SeparatorModel":
        variant = variant or ModelVariant()
        kin = get_kinematics(variant.kinematics)
        q = ca.SX.sym("q", NQ)
        dq = ca.SX.sym("dq", NQ)
        ddq = ca.SX.sym("ddq", NQ)
        t = ca.SX.sym("t")
        p = ca.SX.sym("p", N_PARAMETERS)
        en = build_energies(q, dq, t, p, kin, variant.spring_frame)
        eom = derive(en, q, dq, ddq)

        residual = ca.Function("residual", [q, dq, ddq, t, p], [eom.residual], ["q", "dq", "ddq", "t", "p"], ["E"])
        x = ca.vertcat(q, dq)
        ode = ca.Function("ode", [x, t, p], [ca.vertcat(dq, eom.ddq)], ["x", "t", "p"], ["dx"])
        energy = ca.Function("energy", [x, p], [en.T, en.Pi, en.Phi], ["x", "p"], ["T", "Pi", "Phi"])

        # M, C, K from the unforced residual; the force's dependence on q (R(q) P(t),
        # eq. 15) is parametric excitation, not stiffness, and stays out of K.
        free = eom.residual + eom.force
        zeros = ca.SX.zeros(3 * NQ)
        at_rest = lambda e: ca.substitute(e, ca.vertcat(q, dq, ddq), zeros)
        omega = p[PARAMETER_INDEX["omega"]]
        f_expr = ca.substitute(eom.force, t, (np.pi / 2) / omega)  # Q = f sin(omega t) at rest
        lin_exprs = [at_rest(ca.jacobian(free, v)) for v in (ddq, dq, q)] + [at_rest(f_expr)]
        linear = ca.Function("linear", [p], lin_exprs, ["p"], ["M", "C", "K", "f"])

        r = ca.SX.sym("r", 3)
        disp = ca.Function("displacement", [q, p, r], [point_displacement(q, p, r, kin)], ["q", "p", "r"], ["d"])
        return cls(variant, residual, ode, energy, linear, disp)

    # numeric conveniences -------------------------------------------------
    def linearize(self, params: Parameters) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Numeric (M, C, K, f) at the static equilibrium."""
        M, C, K, f = self.linear(params.vector())
        return np.array(M), np.array(C), np.array(K), np.array(f).ravel()

    def displacement(self, q, params: Parameters, points) -> np.ndarray:
        """Displacements (n_t, n_points, 3) of body points for states q (n_t, 6)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        # eq. (9), r_O1 + R r - r (as displacement_point), with R from the variant's own expression once an
        # instant and the points in bulk: the CasADi map over every (instant, point) pair took 50x longer.
        nt = q.shape[0]
        R = np.array(rotation_function(self.variant.kinematics).map(nt)(q[:, 3:6].T))  # 3 x 3 nt
        R = R.reshape(3, 3, nt, order="F").transpose(2, 0, 1)  # (nt, 3, 3)
        return (q[:, None, 0:3] + np.einsum("tij,pj->tpi", R, pts)) - pts[None, :, :]
