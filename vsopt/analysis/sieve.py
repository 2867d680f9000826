"""Motion of the sifting surface and the metrics of "rectilinear, equal" motion.

A point's steady displacement is reduced to its first harmonic
d(t) = a cos(omega t) + b sin(omega t) (a, b in the fixed frame), an ellipse.
With e the excitation direction (sin beta, cos beta, 0) at equilibrium:

* along amplitude: amplitude of e . d(t), ``sqrt((e.a)^2 + (e.b)^2)``;
* transverse ratio: largest excursion of d(t) perpendicular to e over the along amplitude;
* ellipticity: minor / major semi-axis of the ellipse (0 for a straight line);
* direction error: angle between the ellipse's major axis and e;
* spread: (max - min) / mean of the along amplitude over the surface points.

These expressions are written once with CasADi operations, so the reports
(numeric) and the optimizer (symbolic) use the very same code. The small Functions
built from them are memoized (pure builders of immutable Functions), so evaluating one
design after another does not rebuild them.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..config.schema import SieveGrid, default
from ..model.parameters import Parameters
from ..model.separator import NQ, SeparatorModel
from .harmonic import HarmonicResponse
from .metrics import AGGREGATES, METRICS, PER_POINT, column
from .simulate import TimeSeries
from .spectrum import harmonic_fit
from .tables import sieve_frame

#: Relative regularization of the square roots, so that the metrics stay smooth
#: (twice differentiable, for the optimizer) on an exactly straight or a vanishing
#: path; it biases a squared ratio by at most this much.
_EPS = 1e-12
#: Absolute floor (m^2) under every square root: keeps y^(3/2) in second derivatives
#: from underflowing to zero (a NaN in IPOPT's Hessian) when a motion is exactly zero.
_TINY = 1e-100


def surface_points(
    params: Parameters, grid: tuple[int, int] | None = default(SieveGrid, "grid"), points=None
) -> np.ndarray:
    """Body-frame points (n, 3) of the sifting surface.

    Default: an ny x nz grid over the rectangle spanned by the leaf-spring
    attachment points, x = 0, |y| <= y1, |z| <= z1 (table 1).
    """
    if points is not None:
        return np.asarray(points, dtype=float).reshape(-1, 3)
    ny, nz = grid
    Y, Z = np.meshgrid(np.linspace(-params.y1, params.y1, ny), np.linspace(-params.z1, params.z1, nz), indexing="ij")
    return np.column_stack([np.zeros(Y.size), Y.ravel(), Z.ravel()])


def excitation_direction(beta):
    """Unit direction of the force (eq. 14) in the fixed frame at equilibrium."""
    if isinstance(beta, (ca.SX, ca.MX)):
        return ca.vertcat(ca.sin(beta), ca.cos(beta), 0)
    return np.array([np.sin(beta), np.cos(beta), 0.0])


def _dot(u, v):
    return ca.sum1(u * v)


def _cross_norm2(u, v):
    c0 = u[1, :] * v[2, :] - u[2, :] * v[1, :]
    c1 = u[2, :] * v[0, :] - u[0, :] * v[2, :]
    c2 = u[0, :] * v[1, :] - u[1, :] * v[0, :]
    return c0**2 + c1**2 + c2**2


def _major_sq(u, v, floor):
    """Squared major semi-axis of the ellipse u cos + v sin (columns are points).

    ``floor`` (same units as |u|^4) regularizes the inner square root, which has a
    kink where the ellipse is a circle or vanishes.
    """
    S = _dot(u, u) + _dot(v, v)
    P2 = _cross_norm2(u, v)
    return 0.5 * (S + ca.sqrt(ca.fmax(S**2 - 4 * P2, 0) + floor))


def point_metrics(a, b, e):
    """Per-point metrics (1 x n rows) for first-harmonic coefficients a, b (3 x n).

    The ratios are also given squared (``*_sq``): smooth even where the path is exactly
    straight, which is how the optimizer constrains them.
    """
    n = a.shape[1]
    E = ca.repmat(e, 1, n)
    ea, eb = _dot(E, a), _dot(E, b)
    total = _dot(a, a) + _dot(b, b)
    floor = (_EPS * total) ** 2 + _TINY
    along_sq = ea**2 + eb**2 + _TINY
    a_t, b_t = a - E * ca.repmat(ea, 3, 1), b - E * ca.repmat(eb, 3, 1)
    transverse_sq = _major_sq(a_t, b_t, floor)
    major2 = _major_sq(a, b, floor)
    tr_sq = transverse_sq / along_sq
    el_sq = _cross_norm2(a, b) / major2**2
    g11, g22, g12 = _dot(a, a), _dot(b, b), _dot(a, b)
    v1 = ca.if_else(g11 >= g22, major2 - g22, g12)
    v2 = ca.if_else(g11 >= g22, g12, major2 - g11)
    u = a * ca.repmat(v1, 3, 1) + b * ca.repmat(v2, 3, 1)
    eu = _dot(E, u)
    u_t = u - E * ca.repmat(eu, 3, 1)
    direction_error = ca.atan2(ca.sqrt(_dot(u_t, u_t) + 1e-24 * _dot(u, u) + _TINY), ca.fabs(eu))  # report only
    return {
        "along": ca.sqrt(along_sq),
        "transverse_ratio": ca.sqrt(tr_sq),
        "ellipticity": ca.sqrt(el_sq + 1e-30),  # finite derivative on an exactly straight path
        "direction_error": direction_error,
        "transverse_ratio_sq": tr_sq,
        "ellipticity_sq": el_sq,
    }


def surface_metrics(per_point: dict) -> dict:
    """Aggregates over the surface, from :func:`point_metrics`."""
    along = per_point["along"]
    mean = ca.sum2(along) / along.shape[1]
    return {
        "along_mean": mean,
        "along_spread": (ca.mmax(along) - ca.mmin(along)) / mean,
        "transverse_ratio_max": ca.mmax(per_point["transverse_ratio"]),
        "ellipticity_max": ca.mmax(per_point["ellipticity"]),
        "direction_error_max": ca.mmax(per_point["direction_error"]),
    }


@functools.lru_cache(maxsize=16)
def build_metrics_function(n_points: int) -> ca.Function:
    """``sieve_metrics(a, b, e)`` -> per-point rows and surface aggregates."""
    a = ca.SX.sym("a", 3, n_points)
    b = ca.SX.sym("b", 3, n_points)
    e = ca.SX.sym("e", 3)
    pp = point_metrics(a, b, e)
    agg = surface_metrics(pp)
    outs = [pp[k] for k in PER_POINT] + [agg[k] for k in AGGREGATES]
    return ca.Function("sieve_metrics", [a, b, e], outs, ["a", "b", "e"], list(PER_POINT + AGGREGATES))


@functools.lru_cache(maxsize=8)
def build_jacobian_function(model: SeparatorModel) -> ca.Function:
    """``sieve_jacobian(p, r) -> S``: linear map q -> displacement of point r at equilibrium."""
    q = ca.SX.sym("q", NQ)
    p = ca.SX.sym("p", model.linear.size1_in(0))
    r = ca.SX.sym("r", 3)
    S = ca.jacobian(model.displacement_point(q, p, r), q)
    S = ca.substitute(S, q, ca.SX.zeros(NQ))
    return ca.Function("sieve_jacobian", [p, r], [S], ["p", "r"], ["S"])


def harmonic_sieve(model: SeparatorModel, p, points: np.ndarray, jacobian: ca.Function | None = None):
    """Symbolic (Xr, Xi, a, b) of the linear steady state for parameter expressions ``p``.

    a, b (3 x n) are the cos and sin coefficients of each point's displacement:
    a = S Xr, b = -S Xi with S the point's displacement Jacobian at equilibrium.
    """
    from .harmonic import harmonic_expressions

    J = jacobian if jacobian is not None else build_jacobian_function(model)
    Xr, Xi = harmonic_expressions(model, p)
    return (Xr, Xi, *sieve_coefficients(p, points, Xr, Xi, J))


def sieve_coefficients(p, points: np.ndarray, Xr, Xi, jacobian: ca.Function):
    """(a, b), 3 x n: the cos and sin coefficients of each point's displacement for the coordinate amplitudes
    q = Re((Xr + i Xi) e^{i w t}) (expressions or unknowns): a = S Xr, b = -S Xi, S the point's displacement
    Jacobian at equilibrium (``jacobian``, :func:`build_jacobian_function`)."""
    S = [jacobian(p, ca.DM(r)) for r in np.asarray(points)]
    return ca.horzcat(*[Si @ Xr for Si in S]), ca.horzcat(*[-(Si @ Xi) for Si in S])


@dataclass(frozen=True)
class SieveMetrics:
    """Sieve-surface metrics: per point (n,) and over the surface."""

    points: np.ndarray  # (n, 3) body frame, m
    a: np.ndarray  # (n, 3) cos coefficient of the displacement, m
    b: np.ndarray  # (n, 3) sin coefficient, m
    along: np.ndarray
    transverse_ratio: np.ndarray
    ellipticity: np.ndarray
    direction_error: np.ndarray  # rad
    aggregates: dict

    def as_dict(self) -> dict:
        """The surface aggregates (:data:`~vsopt.analysis.metrics.AGGREGATES`), SI: the direction error in rad."""
        return {k: float(self.aggregates[k]) for k in AGGREGATES}

    def point_table(self) -> tuple[list[str], list[list[float]]]:
        """Per-point rows for a CSV: position, first-harmonic coefficients a, b and the metrics, SI, with the
        unit in every header (``along [m]``)."""
        header = [column(f"{q}_{k}", "m") for q in ("point", "a", "b") for k in "xyz"]
        header += [column(k, METRICS[k].unit) for k in PER_POINT]
        data = np.column_stack([self.points, self.a, self.b, *(getattr(self, k) for k in PER_POINT)])
        return header, data.tolist()

    def to_dataframe(self):
        """Per-point metrics as a pandas DataFrame (one row per point; needs pandas: vsopt[dataframe])."""
        return sieve_frame(self)


def evaluate_metrics(points: np.ndarray, a: np.ndarray, b: np.ndarray, beta: float) -> SieveMetrics:
    """Numeric metrics from first-harmonic coefficients a, b (n, 3)."""
    f = build_metrics_function(len(points))
    out = f(a.T, b.T, excitation_direction(beta))
    vals = [np.array(o).ravel() for o in out]
    per = dict(zip(PER_POINT, vals[: len(PER_POINT)]))
    agg = {k: float(v[0]) for k, v in zip(AGGREGATES, vals[len(PER_POINT) :])}
    return SieveMetrics(points=points, a=a, b=b, aggregates=agg, **per)


@functools.lru_cache(maxsize=16)
def _mapped_jacobian(model: SeparatorModel, n: int) -> ca.Function:
    return build_jacobian_function(model).map(n)


def sieve_from_harmonic(model: SeparatorModel, response: HarmonicResponse, params: Parameters, points) -> SieveMetrics:
    """Metrics of the linear steady state: a = S Xr, b = -S Xi for each point."""
    J = _mapped_jacobian(model, len(points))
    S = np.array(J(params.vector(), np.asarray(points).T))  # 3 x 6n
    S = S.reshape(3, NQ, len(points), order="F").transpose(2, 0, 1)  # n x 3 x 6
    a = S @ response.X.real
    b = -(S @ response.X.imag)
    return evaluate_metrics(np.asarray(points), a, b, params.beta)


def sieve_from_timeseries(model: SeparatorModel, steady: TimeSeries, params: Parameters, points) -> SieveMetrics:
    """Metrics of a simulated steady window: the nonlinear displacement, first harmonic fitted."""
    d = model.displacement(steady.q, params, points)  # (nt, n, 3)
    fit = harmonic_fit(steady.t, d.reshape(len(steady.t), -1), params.omega)
    a = fit["a"][0].reshape(len(points), 3)
    b = fit["b"][0].reshape(len(points), 3)
    return evaluate_metrics(np.asarray(points), a, b, params.beta)
