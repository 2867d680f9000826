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
from .parameters import COORDINATES, N_PARAMETERS, PARAMETER_INDEX, Parameters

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
    def build(cls, variant: ModelVariant | None = None) -> SeparatorModel:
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
        """The model linearized at the static equilibrium: M ddq + C dq + K q = f sin(omega t).

        The matrices are Jacobians of the Lagrange residual (with the drive removed) in ddq, dq and q
        at x = 0, formed by CasADi from the energies; the force's dependence on q (eq. 15, parametric
        excitation) stays out of K.

        Parameters
        ----------
        params
            The 26 parameters (``case.parameters()``).

        Returns
        -------
        M, C, K : numpy.ndarray
            Mass, damping and stiffness matrices (6 x 6; rows and columns in the order x, y, z, psi, theta,
            phi; SI: kg, kg m, kg m^2 ...; N s/m ...; N/m, N/rad ...).
        f : numpy.ndarray
            Amplitude (6,) of the generalized drive force at the equilibrium (N for x, y, z; N m for the
            rotations): the unbalance F = m_d e omega^2 along (sin beta, cos beta, 0).

        Examples
        --------
        >>> case = vsopt.load("configs/baseline.yaml")                          # doctest: +SKIP
        >>> M, C, K, f = vsopt.build_model(case).linearize(case.parameters())  # doctest: +SKIP
        >>> M.shape, f.shape                                                   # doctest: +SKIP
        ((6, 6), (6,))
        """
        M, C, K, f = self.linear(params.vector())
        return np.array(M), np.array(C), np.array(K), np.array(f).ravel()

    def to_state_space(self, params: Parameters, inputs: str = "forces"):
        """The linearized model (:meth:`linearize`) as python-control's state space (needs vsopt[control]).

        States x = [q; dq] (12), outputs q (6, m and rad), with dx/dt = A x + B u, A = [[0, I], [-M^-1 K,
        -M^-1 C]].

        Parameters
        ----------
        params
            The 26 parameters.
        inputs
            ``"forces"``: six inputs, the generalized forces (N, N m), B = [0; M^-1].
            ``"drive"``: one input u, the drive's force f u(t) (B = [0; M^-1 f]): u = sin(omega t) is the
            unbalance drive at the operating point, so the steady amplitude is -i G(i omega) (the harmonic
            solution's X).

        Returns
        -------
        control.StateSpace
            Named states (``x`` ... ``dphi``), inputs (``Q_x`` ... or ``drive``) and outputs (``x`` ... ``phi``).

        Raises
        ------
        MissingExtraError
            Without the package ``control`` ("install vsopt[control]").
        ValueError
            For another ``inputs``.
        """
        from ..extras import require_extra

        if inputs not in ("forces", "drive"):
            raise ValueError(f"to_state_space: inputs must be 'forces' or 'drive', not {inputs!r}")
        require_extra("control")
        import control

        M, C, K, f = self.linearize(params)
        Mi = np.linalg.inv(M)
        A = np.block([[np.zeros((NQ, NQ)), np.eye(NQ)], [-Mi @ K, -Mi @ C]])
        forces = Mi if inputs == "forces" else Mi @ f[:, None]
        B = np.vstack([np.zeros_like(forces), forces])
        Cq = np.hstack([np.eye(NQ), np.zeros((NQ, NQ))])
        names = list(COORDINATES)
        return control.ss(
            A,
            B,
            Cq,
            np.zeros((NQ, B.shape[1])),
            states=names + [f"d{c}" for c in names],
            inputs=[f"Q_{c}" for c in names] if inputs == "forces" else ["drive"],
            outputs=names,
            name="separator",
        )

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
