"""Every natural frequency at least a margin away from the excitation: the modes as unknowns, one bound each.

With lambda_i = omega_i^2 the eigenvalues of the pencil (K, M), the band
|omega_i - omega| < m omega is lambda in (lambda_lo, lambda_hi), lambda_lo = ((1-m) omega)^2,
lambda_hi = ((1+m) omega)^2, centre c = (lambda_lo + lambda_hi) / 2. The NLP carries the
generalized eigen-decomposition as unknowns, W (6 x 6) and mu (6):

    W^T M~ W = I,   W^T K~ W = diag(mu),   M~ = D M D,  K~ = D K D / c,  D = diag(M)^-1/2

(order-one entries; mu_i = lambda_i / c). These are 42 equations in 42 unknowns whose
Jacobian is regular wherever the natural frequencies are distinct. Each mode then gets
one bound, mu_i <= lambda_lo / c (below the band) or mu_i >= lambda_hi / c (above); both are
constants of the margin alone, 2 (1 -+ m)^2 / ((1 - m)^2 + (1 + m)^2). A mode's side is
chosen per solve from the start design: the side its frequency is nearer to (in lambda); a start
that ends infeasible is solved again with the other sides for the modes that started inside the band
(:func:`side_choices`, a continuation over the sides).

Why not a matrix inequality: "no mode in the band" is also B = (K - c M) M^-1 (K - c M) - d^2 M
positive semidefinite, imposed as B = L L^T with a Cholesky slack L (the formulation before
issue 9). At a design with a mode near a band edge B is nearly singular, the slack's pivot
for that mode is small and the entries below it are large and ill-determined; IPOPT then
stalled at its iteration limit with the objective converged (the 3-variable case of
``test_one_built_problem_serves_other_cases``), or needed hundreds of iterations. Here a
mode on the band edge is one active bound on one variable whose value the regular
equations above fix: the constraint qualification holds there. A single solve cannot carry
a mode across the band (while feasible no path can); the multi-start's other starts put
modes on the other side. No eigenvalue function is differentiated, so crossing modes on the
same side cost nothing but conditioning near the crossing; the result is checked by an
eigen-analysis (:func:`vsopt.optimize.run.margin_check`).
"""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np

from ..analysis.modal import undamped_modes
from ..model.parameters import PARAMETER_INDEX
from ..model.separator import NQ, SeparatorModel
from .nlp import NLPBuilder


def band(omega, margin: float):
    """(lambda_lo, lambda_hi) of the forbidden band, in (rad/s)^2."""
    return ((1 - margin) * omega) ** 2, ((1 + margin) * omega) ** 2


def scaled_band(margin: float, isolation: float | None = None) -> tuple[float, float]:
    """The band's edges over its centre c: the bounds of mu = lambda / c (independent of omega).

    With ``isolation`` (a minimum ratio r = omega / omega_i for every mode below the drive) the lower
    edge is min(lambda_lo, (omega / r)^2) / c: an isolation ratio is a wider lower side of the band, one
    bound on the same mode unknowns (the centre c, hence the scaling, stays that of the margin).
    """
    lo, hi = band(1.0, margin)
    c = (lo + hi) / 2
    if isolation is not None:
        lo = min(lo, 1.0 / isolation**2)
    return lo / c, hi / c


def scaled_pencil(model: SeparatorModel, p, margin: float):
    """(M~, K~) of the module docstring, symbolic in p: the pencil whose eigenvalues are lambda_i / c."""
    M, _C, K, _f = model.linear(p)
    lo, hi = band(p[PARAMETER_INDEX["omega"]], margin)
    c = (lo + hi) / 2
    D = _scaling(M)
    Mt, Kt = D @ M @ D, D @ K @ D / c
    return 0.5 * (Mt + Mt.T), 0.5 * (Kt + Kt.T)


def _scaling(M):
    """D = diag(M)^-1/2: the pencil's order-one scaling (physical mode shapes are D W)."""
    return ca.diag(1 / ca.sqrt(ca.diag(M)))


def modal_damping_ratios(nlp: NLPBuilder, M, C, mu, c):
    """zeta_i = (Phi^T C Phi)_ii / (2 omega_i) on the mode unknowns of :func:`add_frequency_margin` (symbolic).

    M and C are the linearization's matrices (symbolic in the NLP's parameters).
    Phi = D W are the mass-normalized mode shapes (Phi^T M Phi = W^T M~ W = I) and omega_i = sqrt(mu_i c);
    the modal damping ratio, exact for a single mode or proportional damping and the off-diagonal
    modal damping neglected otherwise (what it is used for says how much that costs: passage.py).
    """
    W = ca.reshape(next(b.sym for b in nlp.variables if b.name == "mode_shapes"), NQ, NQ)
    D = _scaling(M)
    Ct = W.T @ (D @ C @ D) @ W
    return ca.vertcat(*[Ct[i, i] for i in range(NQ)]) / (2 * ca.sqrt(ca.fmax(mu, 0.0) * c + 1e-12))


def mode_sides(mu: np.ndarray, edges: tuple[float, float] = (0.0, 2.0)) -> np.ndarray:
    """True where a mode goes above the band: its scaled eigenvalue is at or beyond the middle of the
    scaled band ``edges`` (1, the centre, for the plain margin)."""
    return np.asarray(mu, dtype=float) >= 0.5 * (edges[0] + edges[1])


#: Modes inside the band at a start whose every side combination is tried (2^k solves at most);
#: beyond this only "all below" and "all above".
MAX_COMBINED = 3


def _bounds_of(above: np.ndarray, margin: float, isolation: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = scaled_band(margin, isolation)
    return np.where(above, hi, -np.inf), np.where(above, np.inf, lo)


def side_bounds(mu: np.ndarray, margin: float, isolation: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the scaled eigenvalues that keep each mode on the side of the band it starts nearer to."""
    return _bounds_of(mode_sides(mu, scaled_band(margin, isolation)), margin, isolation)


def side_choices(mu: np.ndarray, margin: float, isolation: float | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """Side bounds to try from a start, in order: each mode on its nearer side first; then, for the modes
    inside the band at the start, all below, all above and (up to MAX_COMBINED of them) the mixed choices.

    The continuation of a start that ends infeasible: on the 40 benchmark problems the nearer side
    was wrong where two modes started in the band, and the ones that converged put both on one side.
    """
    mu = np.asarray(mu, dtype=float)
    lo, hi = scaled_band(margin, isolation)
    nearer = mode_sides(mu, (lo, hi))
    inside = np.flatnonzero((mu > lo) & (mu < hi))
    combos = [np.zeros(len(inside), bool), np.ones(len(inside), bool)]
    if len(inside) <= MAX_COMBINED:
        combos += [np.array(c) for c in itertools.product([False, True], repeat=len(inside))]
    out, seen = [_bounds_of(nearer, margin, isolation)], {tuple(nearer)}
    for c in combos:
        above = nearer.copy()
        above[inside] = c
        if tuple(above) not in seen:
            seen.add(tuple(above))
            out.append(_bounds_of(above, margin, isolation))
    return out


def add_frequency_margin(nlp: NLPBuilder, model: SeparatorModel, p, margin: float, isolation: float | None = None):
    """Add the mode unknowns (W, mu), their 42 equations and the per-solve side bounds of mu (with
    ``isolation``, the lower side at most omega / isolation); returns (mu, c): lambda_i = mu_i c."""
    Mt, Kt = scaled_pencil(model, p, margin)
    pencil_of = nlp.evaluator(ca.horzcat(Mt, Kt))
    W = type(p).sym("mode_shapes", NQ, NQ)
    mu = type(p).sym("mode_eigenvalues", NQ)
    G, H = W.T @ Mt @ W, W.T @ Kt @ W
    orthonormal = [G[i, j] - (1.0 if i == j else 0.0) for i in range(NQ) for j in range(i + 1)]
    diagonal = [H[i, j] for i in range(NQ) for j in range(i)] + [H[i, i] - mu[i] for i in range(NQ)]

    def decomposition(values, case):
        MK = pencil_of(values, case)
        return undamped_modes(MK[:, :NQ], MK[:, NQ:])  # ascending eigenvalues, W^T M~ W = I

    nlp.add_variables(
        "mode_shapes", W, -np.inf, np.inf, lambda values, case: decomposition(values, case)[1].ravel(order="F")
    )
    nlp.add_variables(
        "mode_eigenvalues",
        mu,
        -np.inf,
        np.inf,
        lambda values, case: decomposition(values, case)[0],
        bounds=lambda start: side_choices(start, margin, isolation),
    )
    nlp.add_constraints("frequency_margin", ca.vertcat(*orthonormal, *diagonal), 0.0, 0.0)
    lo, hi = band(p[PARAMETER_INDEX["omega"]], margin)
    return mu, (lo + hi) / 2
