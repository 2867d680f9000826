"""Evaluation paths: how the steady motion enters the NLP (strategy objects).

Both return the same :class:`Response` (sieve first-harmonic coefficients and
coordinate amplitudes as expressions of the design), so the objective and limits
are written once (:mod:`vsopt.optimize.problem`).

* :class:`HarmonicPath` - the linearized model's harmonic steady state: its amplitudes are
  unknowns of the NLP, tied to the design by the 12 linear equations of the harmonic solution.
* :class:`PeriodicPath` - the nonlinear model's periodic orbit; the transcription's
  unknowns join the NLP and its equations are equality constraints.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..analysis.foundation import ellipse_peak_sq, foundation_expressions
from ..analysis.harmonic import (
    amplitude_reference,
    build_harmonic_function,
    harmonic_expressions,
    harmonic_residual,
    harmonic_response,
)
from ..analysis.sieve import build_jacobian_function, sieve_coefficients
from ..model.parameters import PARAMETER_INDEX
from ..model.separator import NQ, NX, SeparatorModel
from ..periodic import Collocation, MultipleShooting, Transcription
from .design import DesignSpace
from .nlp import NLPBuilder


@dataclass
class Response:
    """Steady motion as expressions of the NLP variables."""

    a: ca.SX  # (3, n) cos coefficient of each surface point's displacement, m
    b: ca.SX  # (3, n) sin coefficient
    amplitude: ca.SX  # (6,) first-harmonic amplitude of each coordinate


class HarmonicPath:
    """The harmonic steady state of the linearized model: its 12 real amplitudes are NLP unknowns with the
    12 bilinear equations of :func:`vsopt.analysis.harmonic.harmonic_residual`.

    The closed-form solve of the 12 x 12 system as an expression of the design made every derivative of
    the NLP pass through it: its generated C was 18.7 MB, too large to compile, so IPOPT ran interpreted
    (issue 15). With the unknowns the equations are sparse (7.1 MB of C, compiled and cached) and the
    optimum is the same: the unknowns' equations hold at every solution, so the KKT points are the same.
    """

    name = "harmonic"
    hessian = "exact"
    symbol = ca.SX  # sparse scalar expressions: SX builds and evaluates fastest
    linear_solver = "mumps"

    def __init__(self, model: SeparatorModel, points: np.ndarray):
        self.model, self.points = model, np.asarray(points)
        self.jacobian = build_jacobian_function(model)
        self.harmonic = build_harmonic_function(model)

    def build(self, nlp: NLPBuilder, z, p, design: DesignSpace) -> Response:
        Y = self.symbol.sym("harmonic_response", 2 * NQ)  # X / (m_d e / M): order one
        ref = amplitude_reference(p)
        Xr, Xi = Y[:NQ] * ref, Y[NQ:] * ref

        def guess(values, case):
            params = case.parameters(case.from_scaled(values["design"]))
            h = harmonic_response(self.harmonic, params)
            return np.concatenate([h.X.real, h.X.imag]) / float(amplitude_reference(params.vector()))

        nlp.add_variables("harmonic_response", Y, -np.inf, np.inf, guess)
        nlp.add_constraints("harmonic_response", harmonic_residual(self.model, p, Xr, Xi), 0.0, 0.0)
        a, b = sieve_coefficients(p, self.points, Xr, Xi, self.jacobian)
        self._X, self._p, self._Y = (Xr, Xi), p, Y
        return Response(a=a, b=b, amplitude=ca.sqrt(Xr**2 + Xi**2 + 1e-300))

    def closed_form(self):
        """(the response's unknowns, their closed form in the design and the NLP parameters): what substitutes
        them where a quantity of the design alone is wanted (the flat directions of vsopt.sensitivity.optimum)."""
        Xr, Xi = harmonic_expressions(self.model, self._p)
        return self._Y, ca.vertcat(Xr, Xi) / amplitude_reference(self._p)

    def phasors(self):
        """Complex coordinate amplitudes (Xr, Xi), q = Re((Xr + i Xi) e^{i w t}), as expressions."""
        return self._X

    def add_amplitude_limit(self, nlp: NLPBuilder, i: int, limit: float, name: str) -> None:
        Xr, Xi = self._X
        nlp.add_constraints(name, (Xr[i] ** 2 + Xi[i] ** 2) / limit**2, -np.inf, 1.0)

    def add_force_limit(
        self, nlp: NLPBuilder, limit: float, name: str = "foundation_force", per_force: bool = False
    ) -> None:
        """Peak over a period of the resultant force on the foundation (:mod:`vsopt.analysis.foundation`);
        ``per_force``: over the exciting force m_d e omega^2 (the transmissibility)."""
        e = foundation_expressions(self.model, self._p, self._X)
        value = e["transmissibility"] if per_force else e["resultant"]
        nlp.add_constraints(name, value**2 / limit**2, -np.inf, 1.0)


def make_transcription(model: SeparatorModel, settings) -> Transcription:
    """The transcription named by an ``optimize.periodic`` section."""
    if settings.transcription == "shooting":
        return MultipleShooting(model, intervals=settings.interval_count())
    return Collocation(model, intervals=settings.interval_count(), degree=settings.degree, scheme=settings.scheme)


class PeriodicPath:
    """The periodic orbit of the nonlinear model, transcribed into the NLP."""

    name = "periodic"
    symbol = ca.SX
    linear_solver = "spral"  # on this KKT system (~2000 unknowns) 2-3x faster than MUMPS (measured)

    def __init__(self, model: SeparatorModel, points: np.ndarray, transcription: Transcription):
        self.model, self.points, self.transcription = model, np.asarray(points), transcription
        # integrator steps inside the NLP: second derivatives would need second-order sensitivities
        self.hessian = "limited-memory" if isinstance(transcription, MultipleShooting) else "exact"
        self.harmonic = build_harmonic_function(model)
        self.jacobian = build_jacobian_function(model)
        q, p, r = ca.SX.sym("q", NQ), ca.SX.sym("p", model.linear.size1_in(0)), ca.SX.sym("r", 3)
        d = model.displacement_point(q, p, r)
        self.linear_displacement = not ca.depends_on(ca.jacobian(d, q), ca.vertcat(q, p))

    def _scale(self, design: DesignSpace) -> np.ndarray:
        """Nominal state magnitudes (12,) from the harmonic response at the start design."""
        params = design.parameters(design.start)
        X = np.abs(harmonic_response(self.harmonic, params).X)
        ref = max(X[:3].max(), 1e-9)
        length = max(params.y1, params.z1)
        floor = np.array([ref, ref, ref, ref / length, ref / length, ref / length]) * 1e-2
        q = np.maximum(X, floor)
        return np.concatenate([q, q * params.omega])

    def build(self, nlp: NLPBuilder, z, p, design: DesignSpace) -> Response:
        tr = self.transcription
        n = tr.n_unknowns()
        scale = np.tile(self._scale(design), n // NX)
        ws = self.symbol.sym("orbit", n)
        w = ws * ca.DM(scale)

        def guess(values, case):
            h = harmonic_response(self.harmonic, case.parameters(case.from_scaled(values["design"])))
            return tr.guess(h) / scale

        # One copy of the design per interval, tied to z by linear equalities: every
        # interval then depends on its own few variables, which keeps the derivatives
        # (and their symbolic construction) block-sparse instead of dense in z.
        N = tr.intervals
        Z = self.symbol.sym("design_copies", design.size, N)
        nlp.add_variables(
            "design_copies",
            Z,
            0.0,
            1.0,
            lambda values, case: np.tile(values["design"][:, None], (1, N)).ravel(order="F"),
        )
        nlp.add_constraints("design_copies", Z - ca.repmat(z, 1, N), 0.0, 0.0)
        P = ca.horzcat(*[design.symbolic_parameters(Z[:, k], nlp.parameters) for k in range(N)])
        nlp.add_variables("orbit", ws, -np.inf, np.inf, guess)
        nlp.add_constraints("periodic_orbit", tr.equations(w, P) / ca.DM(scale), 0.0, 0.0)

        X = tr.node_states(w)  # 12 x N
        tau = tr.node_tau()
        N = len(tau)
        self._nodes, self._p = X, p
        cos = ca.DM(np.cos(2 * np.pi * tau)) * (2.0 / N)
        sin = ca.DM(np.sin(2 * np.pi * tau)) * (2.0 / N)
        # First harmonics are variables tied to the nodes by linear equalities, so that the
        # metrics couple a few numbers rather than every node state with every other.
        ref = float(scale[:3].max())
        qscale = ca.DM(scale[:NQ])
        H = self.symbol.sym("orbit_harmonics", NQ, 2)
        h_of = nlp.evaluator(ca.horzcat(X[:NQ, :] @ cos, X[:NQ, :] @ sin) / qscale)
        nlp.add_variables(
            "orbit_harmonics", H, -np.inf, np.inf, lambda values, case: h_of(values, case).ravel(order="F")
        )
        nlp.add_constraints("orbit_harmonics", H - ca.horzcat(X[:NQ, :] @ cos, X[:NQ, :] @ sin) / qscale, 0.0, 0.0)
        qa, qb = H[:, 0] * qscale, H[:, 1] * qscale
        self._harmonics = (qa, qb)
        if self.linear_displacement:
            # small-angle kinematics: d = S q exactly, so d's first harmonic is S (qa, qb)
            S = [self.jacobian(ca.DM.zeros(self.model.linear.size1_in(0)), ca.DM(r)) for r in self.points]
            a = ca.horzcat(*[Si @ qa for Si in S])
            b = ca.horzcat(*[Si @ qb for Si in S])
        else:
            npts = len(self.points)
            Q = ca.repmat(X[:NQ, :], 1, npts)  # node-major within each point block
            R = ca.DM(np.repeat(self.points, N, axis=0).T)
            d = self.model.displacement_point.map(N * npts)(Q, p, R)  # 3 x (n N)
            D = ca.reshape(d, 3 * N, npts)  # column j: point j, rows 3 k + c (node k, component c)
            ab = ca.horzcat((D.T @ ca.kron(cos, ca.DM.eye(3))).T, (D.T @ ca.kron(sin, ca.DM.eye(3))).T) / ref
            AB = self.symbol.sym("sieve_harmonics", 3, 2 * npts)
            ab_of = nlp.evaluator(ab)
            nlp.add_variables(
                "sieve_harmonics", AB, -np.inf, np.inf, lambda values, case: ab_of(values, case).ravel(order="F")
            )
            nlp.add_constraints("sieve_harmonics", AB - ab, 0.0, 0.0)
            a, b = AB[:, :npts] * ref, AB[:, npts:] * ref
        return Response(a=a, b=b, amplitude=ca.sqrt(qa**2 + qb**2 + 1e-300))

    def phasors(self):
        """The orbit's first harmonics as complex amplitudes: q1 = qa cos + qb sin = Re((qa - i qb) e^{i w t})."""
        qa, qb = self._harmonics
        return qa, -qb

    def add_amplitude_limit(self, nlp: NLPBuilder, i: int, limit: float, name: str) -> None:
        nlp.add_constraints(name, self._nodes[i, :] / limit, -1.0, 1.0)

    def add_force_limit(
        self, nlp: NLPBuilder, limit: float, name: str = "foundation_force", per_force: bool = False
    ) -> None:
        """Peak over a period of the first harmonic of K q + C dq (translations) on the orbit, the quantity
        the analysis reports (:mod:`vsopt.analysis.foundation`); ``per_force``: over m_d e omega^2.

        Not the largest value at the orbit's nodes: 24 nodes sample the peak of a near-sinusoid 0.9 % low,
        which let the refined optimum exceed a foundation-force limit by 0.2 % (measured).
        """
        p = self._p
        _M, C, K, _f = self.model.linear(p)
        w = p[PARAMETER_INDEX["omega"]]
        qa, qb = self._harmonics  # q = qa cos(wt) + qb sin(wt), dq = w (qb cos - qa sin)
        u, v = (K @ qa + w * (C @ qb))[:3], (K @ qb - w * (C @ qa))[:3]
        peak_sq = ellipse_peak_sq(u, v)
        if per_force:
            peak_sq = peak_sq / (p[PARAMETER_INDEX["m_d"]] * p[PARAMETER_INDEX["e"]] * w**2) ** 2
        nlp.add_constraints(name, peak_sq / limit**2, -np.inf, 1.0)
