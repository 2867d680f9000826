"""Forces on the foundation and isolation at the operating point.

The harmonic path: the support forces of :mod:`vsopt.model.supports`, linearized at rest,
applied to the harmonic solution X of :mod:`vsopt.analysis.harmonic`. With q(t) = Re(X e^{i w t})
every support quantity g(x) has the complex amplitude G = (dg/dq + i w dg/ddq) X. Written once
as a CasADi Function of the parameters (so it can become an NLP constraint), evaluated by the
report; the simulated steady state gives the same forces by a second method (the nonlinear support
forces along the simulated motion, first harmonic fitted).

Momentum balance of the linear frame: M ddq = f sin(w t) - (forces of the elements on the frame),
so the resultant on the foundation is G = -i f + w^2 M X (translational rows), checked in the tests.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..cache import CompiledCache, batched, cached_function, compiled_batch
from ..model.parameters import PARAMETER_INDEX, Parameters
from ..model.separator import NQ, NX, SeparatorModel
from ..model.supports import N_SUPPORTS, SUPPORTS, build_support_function
from .harmonic import harmonic_expressions
from .simulate import TimeSeries
from .spectrum import harmonic_fit

AXES = ("x", "y", "z")
#: Isolation practice wants the operating frequency at least this multiple of every suspension mode.
ISOLATION_TARGET = 3.0


def ellipse_peak_sq(u, v):
    """Squared peak over t of |u cos(w t) + v sin(w t)| for 3-vectors u, v (CasADi).

    The largest eigenvalue of the 2 x 2 Gram matrix of (u, v): a closed form, no sampling.
    """
    uu, vv, uv = ca.dot(u, u), ca.dot(v, v), ca.dot(u, v)
    return 0.5 * (uu + vv) + ca.sqrt(0.25 * (uu - vv) ** 2 + uv**2)


def _linear_parts(variant):
    """dg/dq and dg/ddq at rest of the stacked support outputs (45 rows), as a Function of p."""
    fn = build_support_function(variant)
    x = ca.SX.sym("x", NX)
    p = ca.SX.sym("p", fn.size1_in(1))
    g = ca.vertcat(*[ca.vec(o) for o in fn(x, p)])
    J = ca.substitute(ca.jacobian(g, x), x, ca.SX.zeros(NX))
    return ca.Function("support_linear", [p], [J[:, :NQ], J[:, NQ:]], ["p"], ["Gq", "Gdq"])


def support_phasors(model: SeparatorModel, p, Xr, Xi) -> dict:
    """``deflection``, ``elastic``, ``damping``: (re, im) pairs of 3 x 5 complex amplitudes of the support quantities
    (:data:`SUPPORTS` columns) for coordinate amplitudes q = Re((Xr + i Xi) e^{i w t}), linearized at rest.

    The harmonic solution's X gives the operating point's; the periodic path's first harmonics of the orbit
    (Xr = qa, Xi = -qb) give the first harmonic of the linearized supports along the orbit.
    """
    Gq, Gdq = _linear_parts(model.variant)(p)
    w = p[PARAMETER_INDEX["omega"]]
    Gr = Gq @ Xr - w * (Gdq @ Xi)
    Gi = Gq @ Xi + w * (Gdq @ Xr)
    n = 3 * N_SUPPORTS
    return {
        name: (ca.reshape(Gr[k * n : (k + 1) * n], 3, N_SUPPORTS), ca.reshape(Gi[k * n : (k + 1) * n], 3, N_SUPPORTS))
        for k, name in enumerate(("deflection", "elastic", "damping"))
    }


def foundation_expressions(model: SeparatorModel, p, phasors=None):
    """Complex amplitudes (real, imaginary parts) of the support quantities for parameters ``p``; ``phasors``:
    the coordinate amplitudes (Xr, Xi) if given (an NLP's unknowns), else the harmonic solution's expressions.

    Returns a dict of SX: ``deflection``, ``elastic``, ``damping`` (each a (re, im) pair of 3 x 5),
    ``total`` ((re, im) of the resultant 3-vector), ``resultant`` (its peak magnitude over a period, N)
    and ``transmissibility`` (resultant / m_d e omega^2).
    """
    Xr, Xi = harmonic_expressions(model, p) if phasors is None else phasors
    w = p[PARAMETER_INDEX["omega"]]
    parts = support_phasors(model, p, Xr, Xi)
    tr = ca.sum2(parts["elastic"][0] + parts["damping"][0])
    ti = ca.sum2(parts["elastic"][1] + parts["damping"][1])
    parts["total"] = (tr, ti)
    # q(t) = Re(G e^{iwt}) = Gr cos - Gi sin: the ellipse with u = Gr, v = -Gi
    parts["resultant"] = ca.sqrt(ellipse_peak_sq(tr, -ti))
    F = p[PARAMETER_INDEX["m_d"]] * p[PARAMETER_INDEX["e"]] * w**2
    parts["transmissibility"] = parts["resultant"] / F
    return parts


@functools.lru_cache(maxsize=8)
def build_foundation_function(model: SeparatorModel) -> ca.Function:
    """``foundation(p) -> (deflection_re, _im, elastic_re, _im, damping_re, _im, total_re, _im, resultant, transmissibility)``."""
    p = ca.SX.sym("p", model.linear.size1_in(0))
    e = foundation_expressions(model, p)
    names, outs = [], []
    for k in ("deflection", "elastic", "damping", "total"):
        names += [f"{k}_re", f"{k}_im"]
        outs += list(e[k])
    names += ["resultant", "transmissibility"]
    outs += [e["resultant"], e["transmissibility"]]
    return ca.Function("foundation", [p], outs, ["p"], names)


def ellipse_peak(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Numeric :func:`ellipse_peak_sq`, square-rooted, for the last axis of (..., 3) arrays a, b."""
    uu, vv, uv = (a * a).sum(-1), (b * b).sum(-1), (a * b).sum(-1)
    return np.sqrt(0.5 * (uu + vv) + np.sqrt(0.25 * (uu - vv) ** 2 + uv**2))


def _peak(G: np.ndarray) -> float:
    """Peak magnitude over a period of the 3-vector phasor G (complex, (3,)): Re(G e^{iwt}) = Gr cos - Gi sin."""
    return float(ellipse_peak(G.real, -G.imag))


@dataclass(frozen=True)
class FoundationForces:
    """Complex amplitudes (q = Re(X e^{i w t}) convention) of what the supports pass to the foundation.

    ``elastic``, ``damping``, ``deflection``: (3, 5) complex, one column per support of :data:`SUPPORTS`
    (forces N in the fixed frame; deflections m in each element's own frame). ``method`` names how
    they were obtained.
    """

    omega: float
    force_amplitude: float  # m_d e omega^2, N
    elastic: np.ndarray
    damping: np.ndarray
    deflection: np.ndarray
    method: str

    @property
    def total(self) -> np.ndarray:
        """Resultant on the foundation (3,) complex, N."""
        return (self.elastic + self.damping).sum(axis=1)

    @property
    def resultant(self) -> float:
        """Peak of |resultant force| over a period, N."""
        return _peak(self.total)

    @property
    def transmissibility(self) -> float:
        return self.resultant / self.force_amplitude if self.force_amplitude > 0 else float("nan")

    def support_peak(self, j: int) -> float:
        return _peak(self.elastic[:, j] + self.damping[:, j])

    def deflection_peak(self, j: int) -> float:
        """Peak of |deflection| of support j over a period, m."""
        return _peak(self.deflection[:, j])

    def as_dict(self) -> dict:
        amp = np.abs(self.total)
        per = {}
        for j, name in enumerate(SUPPORTS):
            per[name] = {
                "elastic_N": dict(zip(AXES, map(float, np.abs(self.elastic[:, j])))),
                "damping_N": dict(zip(AXES, map(float, np.abs(self.damping[:, j])))),
                "total_N": dict(zip(AXES, map(float, np.abs(self.elastic[:, j] + self.damping[:, j])))),
                "resultant_N": self.support_peak(j),
                "deflection_m": dict(zip(AXES, map(float, np.abs(self.deflection[:, j])))),
            }
        return {
            "force_amplitude_N": {**dict(zip(AXES, map(float, amp))), "resultant": self.resultant},
            "per_support": per,
            "transmissibility": self.transmissibility,
            "exciting_force_N": self.force_amplitude,
            "method": self.method,
        }


def foundation_harmonic(model: SeparatorModel, params: Parameters) -> FoundationForces:
    """The support forces of the harmonic steady state (linearized model)."""
    out = build_foundation_function(model)(params.vector())
    c = [np.array(o) for o in out]
    cplx = lambda re, im: re + 1j * im
    return FoundationForces(
        omega=params.omega,
        force_amplitude=params.force_amplitude,
        deflection=cplx(c[0], c[1]),
        elastic=cplx(c[2], c[3]),
        damping=cplx(c[4], c[5]),
        method="harmonic",
    )


def support_rows(variant) -> ca.Function:
    """The support quantities of one sample as one column: row [x (12); p] -> [vec(deflection);
    vec(elastic); vec(damping)] (45), mapped for :class:`vsopt.cache.CompiledBatch`."""
    fn = build_support_function(variant)
    row = ca.SX.sym("row", NX + fn.size1_in(1))
    outs = fn(row[:NX], row[NX:])
    return batched(ca.Function("support_rows", [row], [ca.densify(ca.vertcat(*[ca.vec(o) for o in outs]))]))


@functools.lru_cache(maxsize=8)
def compiled_support_rows(variant, cache: CompiledCache | None):
    """(Lookup, :func:`support_rows`) from ``cache`` (None: interpreted), looked up once per process: the
    lookup (serializing, hashing and loading the library) took 17 ms, the 4,000 samples 1 ms."""
    rows = support_rows(variant)
    return cached_function(rows, cache, environment=False)[1], rows


def support_histories(model: SeparatorModel, params: Parameters, X: np.ndarray):
    """Nonlinear deflections, elastic and damping forces (n, 3, 5) along states X (n, 12): in one compiled C
    loop from numpy where a compiler works (:mod:`vsopt.cache`; the interpreted map and its conversion to
    numpy took 40 ms for the 4,000 samples of the baseline's steady window), else CasADi's map."""
    n, pv = X.shape[0], params.vector()
    lookup, rows = compiled_support_rows(model.variant, CompiledCache.from_environment())
    batch = compiled_batch(lookup, rows)  # its own work area: one per call
    if batch is not None:
        out = batch(np.hstack([X, np.broadcast_to(pv, (n, pv.size))]))  # (n, 45), column-major 3 x 5 blocks
        return tuple(out[:, k * 15 : (k + 1) * 15].reshape(n, N_SUPPORTS, 3).transpose(0, 2, 1) for k in range(3))
    fn = build_support_function(model.variant).map(n)
    d, el, dm = (np.array(o) for o in fn(X.T, pv))  # 3 x 5n each
    # mapped outputs are horizontally concatenated: column = sample * 5 + support
    shape = lambda a: a.reshape(3, N_SUPPORTS, n, order="F").transpose(2, 0, 1)
    return shape(d), shape(el), shape(dm)


def foundation_from_timeseries(model: SeparatorModel, steady: TimeSeries, params: Parameters) -> FoundationForces:
    """The second method: nonlinear support forces along a simulated steady window, first harmonic."""
    X = np.hstack([steady.q, steady.dq])
    hist = support_histories(model, params, X)
    n = len(steady.t)
    comps = []
    for h in hist:
        fit = harmonic_fit(steady.t, h.reshape(n, -1), params.omega)
        # a cos + b sin = Re((a - i b) e^{iwt})
        comps.append((fit["a"][0] - 1j * fit["b"][0]).reshape(3, N_SUPPORTS))
    return FoundationForces(
        omega=params.omega,
        force_amplitude=params.force_amplitude,
        deflection=comps[0],
        elastic=comps[1],
        damping=comps[2],
        method="simulation (nonlinear support forces, first harmonic)",
    )


def isolation_ratios(natural_hz, excitation_hz: float) -> dict:
    """Operating frequency over each natural frequency below it (mode number from 1 -> ratio)."""
    return {str(i + 1): float(excitation_hz / f) for i, f in enumerate(natural_hz) if f < excitation_hz}


def foundation_summary(harmonic: FoundationForces, natural_hz, simulated: FoundationForces | None = None) -> dict:
    """The ``foundation`` entry of summary.json."""
    f_op = harmonic.omega / (2 * np.pi)
    iso = isolation_ratios(natural_hz, f_op)
    out = harmonic.as_dict()
    out["isolation_ratio"] = iso
    out["isolation_ratio_min"] = min(iso.values()) if iso else None
    out["isolation_target"] = ISOLATION_TARGET
    if simulated is not None:
        out["cross_check"] = {
            "method": simulated.method,
            "resultant_N": simulated.resultant,
            "resultant_rel_diff": abs(simulated.resultant / harmonic.resultant - 1) if harmonic.resultant > 0 else None,
            "per_support_rel_diff": {
                name: abs(simulated.support_peak(j) / harmonic.support_peak(j) - 1)
                if harmonic.support_peak(j) > 0
                else None
                for j, name in enumerate(SUPPORTS)
            },
        }
    return out
