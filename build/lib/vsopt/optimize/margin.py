"""Every natural frequency at least a margin away from the excitation: one smooth matrix inequality.

With lambda_i = omega_i^2 the eigenvalues of the pencil (K, M), the band
|omega_i - omega| < m omega is lambda in (lambda_lo, lambda_hi), lambda_lo = ((1-m) omega)^2,
lambda_hi = ((1+m) omega)^2. With centre c and half-width d of that interval, every
eigenvalue lies outside it iff (lambda_i - c)^2 >= d^2 for all i, iff

    B = (K - c M) M^-1 (K - c M) - d^2 M  is positive semidefinite,

whose pencil (B, M) has the eigenvalues (lambda_i - c)^2 - d^2. B is scaled by
D = diag(M)^-1/2 and 1/c^2 (a congruence: same inertia) and imposed as B = L L^T with
L lower triangular, a slack of the NLP. No eigenvalue is differentiated, so the
constraint stays smooth when modes cross; the result is checked by an eigen-analysis.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..model.parameters import PARAMETER_INDEX
from ..model.separator import NQ, SeparatorModel
from .nlp import NLPBuilder

_NL = NQ * (NQ + 1) // 2


def band(omega, margin: float):
    """(lambda_lo, lambda_hi) of the forbidden band, in (rad/s)^2."""
    return ((1 - margin) * omega) ** 2, ((1 + margin) * omega) ** 2


def margin_matrix(model: SeparatorModel, p, margin: float):
    """The scaled matrix B~ (6 x 6, symbolic in p): PSD iff the band is clear."""
    M, _C, K, _f = model.linear(p)
    lo, hi = band(p[PARAMETER_INDEX["omega"]], margin)
    c, d = (lo + hi) / 2, (hi - lo) / 2
    A = K - c * M
    B = A @ ca.solve(M, A) - d**2 * M
    D = ca.diag(1 / ca.sqrt(ca.diag(M)))
    B = D @ B @ D / c**2
    return 0.5 * (B + B.T)


def _lower(v):
    """Lower-triangular 6 x 6 matrix from its 21 entries, row by row (SX or MX)."""
    rows, k = [], 0
    for i in range(NQ):
        rows.append(ca.horzcat(v[k : k + i + 1].T, ca.DM.zeros(1, NQ - i - 1)))
        k += i + 1
    return ca.vertcat(*rows)


def add_frequency_margin(nlp: NLPBuilder, model: SeparatorModel, p, margin: float) -> None:
    """Add the slack L and the constraint B~(p) = L L^T (lower triangle)."""
    Bs = margin_matrix(model, p, margin)
    B_of = nlp.evaluator(Bs)
    v = type(p).sym("chol", _NL)
    L = _lower(v)
    R = Bs - L @ L.T
    tril = [R[i, j] for i in range(NQ) for j in range(i + 1)]
    diag_idx = [i * (i + 1) // 2 + i for i in range(NQ)]
    lb = np.full(_NL, -np.inf)
    lb[diag_idx] = 0.0

    def guess(values, design):
        B0 = B_of(values, design)
        shift = max(0.0, -np.linalg.eigvalsh(B0).min()) + 1e-6 * max(1.0, np.abs(B0).max())
        L0 = np.linalg.cholesky(B0 + shift * np.eye(NQ))
        return np.concatenate([L0[i, : i + 1] for i in range(NQ)])

    nlp.add_variables("frequency_margin_slack", v, lb, np.inf, guess)
    nlp.add_constraints("frequency_margin", ca.vertcat(*tril), 0.0, 0.0)
