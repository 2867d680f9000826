"""The passage through resonance as an NLP limit: the steady response at the speeds below the drive.

A slow start or stop approaches, at every speed Omega it passes, the steady response to the
unbalance force m_d e Omega^2 (the run-down test of tests/test_transient.py: the peak rises towards
the steady resonance peak as the ramp slows, never above). The limit bounds that envelope,
sup over 0 < Omega <= omega of the steady amplitude, by its values at a few speeds, by one of two
methods (``optimize.limits.passage_method``):

``resonance`` (the default): one speed per mode, at the peak of a single lightly damped mode under an
Omega^2 force, Omega_i = omega_i / sqrt(1 - 2 zeta_i^2), with omega_i = sqrt(mu_i c) and the modal damping
ratio zeta_i = (Phi^T C Phi)_ii / (2 omega_i) both expressions of the frequency margin's mode unknowns
(:mod:`vsopt.optimize.margin`), and the drive itself. For one mode (a single mass) Omega_i is the
displacement's exact peak; the natural frequency itself would be low by 1 / sqrt(1 - zeta^2) - 1 ~ zeta^2 / 2
(0.9 % at the paper machine's first mode, zeta 0.134: measured 0.93 % for the amplitude, 1.06 % for the
force, above the verification's 2e-3). The single mass's transmitted force peaks at r^2 = 1 + 2 zeta^2 + O(zeta^4)
too, a little above: Omega_i is low on it by 8 zeta^6 to leading order (bounded search, zeta 0.02-0.3: 7.9-9.1
zeta^6; 5.5e-5 at zeta 0.138, 5.1e-4 at 0.2, 6.6e-3 at 0.3, past the verification's 2e-3 from zeta ~0.25 on:
there the grid is the safer method). Measured on the six-mode machine (NOTES-passage.md), where the modes'
coupling and the neglected off-diagonal modal damping add to that: the paper design's envelopes are low at
Omega_i by 1.7e-6 (amplitude) and 6.7e-5 (force), the machine-life optimum's by 4.9e-6 and 9.4e-5.
Between the resonances the envelope falls and rises again towards the next mode, so below the drive
its largest value is a resonance peak or the drive's own response.

``grid`` (the method before): a grid of speeds

* around every natural frequency omega_i, Omega = omega_i r_k, r_k in :data:`MODE_OFFSETS` (dense, 0.01
  apart, in 0.97-1.05, where the peaks lie: for a single mass the displacement's at r = 1 / sqrt(1 - 2 zeta^2),
  the transmitted force's near 1), so the points follow the resonances as the design moves;
* an even background grid over (0, omega] (its last point the drive itself, where the gate below is
  1/2: the operating response enters with 0.71 of its amplitude; the points at 7/8 omega and below in full).

  Between points the response may rise by up to about (h / 2 zeta)^2 / 2 relative, h the local spacing of
  r. 7.5 times the resonance method's unknowns (1010 against 134 in configs/optimize.yaml) and, by the
  benchmark, the slower; kept for designs whose modes the single-mode peak would not describe (strongly
  coupled, heavily damped modes), where its denser sampling is the safer lower bound.

Speeds that follow a mode above the drive do not count: each such point's squared value is multiplied by
the smooth gate (1 - tanh((Omega / omega - 1) / GATE_WIDTH)) / 2, 1 to 1e-8 below 0.95 omega (where the
margin puts a mode below the drive) and 0 to 1e-8 above 1.05 omega. Both methods give a lower bound of the
sup, which is why the report adds a fine sweep (:func:`fine_sweep`) and the verification a simulated
run-down, and the verified figure is the fine sweep's (tests/test_optimize_life.py checks each method
against the single-mass closed form and the resonance method against the fine sweep).

Two quantities, each a limit of ``optimize.limits``: ``passage_amplitude`` (the peak over a period of
O1's displacement along the excitation direction n, |n . X_xyz|) and ``passage_force`` (the peak
over a period of the resultant force on the foundation, by the momentum balance -i f + Omega^2 M X of
:mod:`vsopt.analysis.foundation`; the fine sweep evaluates the support forces themselves).
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from ..analysis.foundation import ellipse_peak_sq, foundation_expressions
from ..analysis.harmonic import amplitude_reference, build_harmonic_function, harmonic_expressions, harmonic_residual
from ..analysis.modal import modal_analysis
from ..analysis.sieve import excitation_direction
from ..cache import batch_evaluator
from ..model.parameters import PARAMETER_INDEX, Parameters
from ..model.separator import NQ, SeparatorModel
from .margin import modal_damping_ratios
from .nlp import NLPBuilder

#: Offsets r = Omega / omega_i around each natural frequency: dense where the peaks lie (0.97-1.05 for
#: damping ratios up to 0.2), a few further out; and the background points up to the drive.
MODE_OFFSETS = np.concatenate([[0.85, 0.93], np.linspace(0.97, 1.05, 9), [1.1]])
BACKGROUND_POINTS = 8
GATE_WIDTH = 0.005

QUANTITIES = {"passage_amplitude": "m", "passage_force": "N"}

#: zeta^2 at most 1/4 in the resonance speed omega_i / sqrt(1 - 2 zeta^2): a mode damped beyond zeta = 0.71
#: has no peak (the response under Omega^2 rises to the drive, whose own point covers it).
ZETA2_MAX = 0.25

#: ``optimize.limits.passage_method`` -> the NLP's method, as the report names it
METHOD_NLP = {
    "resonance": "harmonic solution (unknowns of the NLP) at each mode's single-mode peak "
    "omega_i / sqrt(1 - 2 zeta_i^2) (natural frequency and modal damping ratio from the mode unknowns) and at the drive",
    "grid": (
        f"harmonic solution (unknowns of the NLP) on {len(MODE_OFFSETS)} speeds around each natural frequency "
        f"(r = Omega / omega_i in {MODE_OFFSETS[0]}-{MODE_OFFSETS[-1]}, spacing 0.01 in 0.97-1.05) and "
        f"{BACKGROUND_POINTS} evenly up to the drive"
    ),
}
METHOD_SWEEP = "harmonic solution on a fine sweep of speeds below the drive (refined at the natural frequencies)"


def grid_speeds(mu, c, omega):
    """The NLP's speeds: around each omega_i = sqrt(mu_i c), then evenly over (0, omega] (symbolic or numeric)."""
    wi = ca.sqrt(ca.fmax(mu, 0.0) * c + 1e-12)
    parts = [wi[i] * ca.DM(MODE_OFFSETS) for i in range(mu.shape[0])]
    parts.append(omega * ca.DM(np.arange(1, BACKGROUND_POINTS + 1) / BACKGROUND_POINTS))
    return ca.vertcat(*parts)


def resonance_speeds(mu, c, zeta):
    """Each mode's single-mode peak under an Omega^2 force, omega_i / sqrt(1 - 2 zeta_i^2) (symbolic or numeric)."""
    wi = ca.sqrt(ca.fmax(mu, 0.0) * c + 1e-12)
    return wi / ca.sqrt(1 - 2 * ca.fmin(zeta**2, ZETA2_MAX))


def gate(speeds, omega):
    """Smooth 1 below the drive, 0 above (module docstring)."""
    return 0.5 * (1 - ca.tanh((speeds / omega - 1) / GATE_WIDTH))


def add_passage(nlp: NLPBuilder, model: SeparatorModel, p, mu, c, limits: dict, method: str = "resonance") -> dict:
    """The steady responses at the method's speeds (module docstring) as NLP unknowns and the passage limits on them.

    Each speed's complex amplitude X_k = Y_k ref (ref = m_d e / M, the amplitude far above every
    resonance) is a block of 12 unknowns with the 12 linear equations (K - W^2 M + i W C) X = -i f(W),
    f(W) = f (W / omega)^2 (the unbalance force m_d e W^2), divided by m_d e omega^2: sparse and bilinear,
    where closed-form solves at every speed made the exact Hessian 25x costlier to build (measured).
    ``limits``: {quantity: limit}; ``method``: a key of :data:`METHOD_NLP`. Returns {quantity: (values (n,),
    speeds (n,))} for the report.
    """
    if method not in METHOD_NLP:
        raise ValueError(f"passage method {method!r}: expected one of {', '.join(METHOD_NLP)}")
    linear = model.linear(p)  # once: each call on the symbols copies the whole linearization into the graph
    M, C, _K, f = linear
    w = p[PARAMETER_INDEX["omega"]]
    ref = amplitude_reference(p)
    if method == "grid":
        W = grid_speeds(mu, c, w)
        g = gate(W, w)
    else:  # the drive's own point is below it by definition: not gated
        res = resonance_speeds(mu, c, modal_damping_ratios(nlp, M, C, mu, c))
        W, g = ca.vertcat(res, w), ca.vertcat(gate(res, w), 1.0)
    n = W.shape[0]
    Y = type(p).sym("passage_response", 2 * NQ, n)
    speeds_of = nlp.evaluator(W)

    def guess(values, case):
        params = case.parameters(case.from_scaled(values["design"]))
        s = np.array(speeds_of(values, case)).ravel()
        P = np.tile(params.vector()[:, None], (1, n))
        P[PARAMETER_INDEX["omega"], :] = s
        Xr, Xi = (np.array(o) for o in build_harmonic_function(model).map(n)(P))
        return (np.vstack([Xr, Xi]) / float(amplitude_reference(params.vector()))).ravel(order="F")

    nlp.add_variables("passage_response", Y, -np.inf, np.inf, guess)
    eqs, gr, gi = [], [], []
    for k in range(n):
        Xr, Xi = Y[:NQ, k] * ref, Y[NQ:, k] * ref
        eqs.append(harmonic_residual(model, p, Xr, Xi, W[k], linear))
        gr.append(Xr)
        gi.append(Xi)
    nlp.add_constraints("passage_response", ca.vertcat(*eqs), 0.0, 0.0)
    out = {}
    for q, limit in limits.items():
        vals = []
        for k in range(n):
            Xr, Xi = gr[k], gi[k]
            if q == "passage_force":
                # the resultant on the foundation by the momentum balance G = -i f + W^2 M X (translations),
                # the identity tests/test_foundation.py checks against the support forces to 1e-12
                Gr, Gi = (W[k] ** 2 * (M @ Xr))[:3], (W[k] ** 2 * (M @ Xi) - f * (W[k] / w) ** 2)[:3]
                vals.append(ellipse_peak_sq(Gr, -Gi))
            else:
                dirn = excitation_direction(p[PARAMETER_INDEX["beta"]])
                vals.append(ca.dot(dirn, Xr[:3]) ** 2 + ca.dot(dirn, Xi[:3]) ** 2)
        v = g * ca.vertcat(*vals)
        nlp.add_constraints(q, v / limit**2, -np.inf, 1.0)
        out[q] = (ca.sqrt(ca.fmax(v, 0.0)), W)
    return out


def sweep_speeds(params: Parameters, natural_hz, points: int = 4000) -> np.ndarray:
    """Speeds in (0, omega]: an even grid and, around every natural frequency below 1.25 omega, a dense one."""
    w = params.omega
    grids = [np.linspace(w / points, w, points)]
    for f in natural_hz:
        wi = 2 * np.pi * f
        if wi < 1.25 * w:
            grids.append(wi * np.linspace(0.8, 1.2, 4001))
    s = np.concatenate(grids)
    return np.unique(s[(s > 0) & (s <= w)])


@functools.lru_cache(maxsize=8)
def sweep_function(model: SeparatorModel) -> ca.Function:
    """p -> (passage_amplitude, passage_force): the steady peak of O1's displacement along the excitation and
    of the resultant force on the foundation, by the analysis' own expressions (the harmonic solution,
    :func:`vsopt.analysis.foundation.foundation_expressions`). Memoized as build_foundation_function is: an
    immutable expression of the model."""
    p = ca.SX.sym("p", model.linear.size1_in(0))
    Xr, Xi = harmonic_expressions(model, p)
    e = foundation_expressions(model, p, (Xr, Xi))
    n = excitation_direction(p[PARAMETER_INDEX["beta"]])
    amplitude = ca.sqrt(ca.dot(n, Xr[:3]) ** 2 + ca.dot(n, Xi[:3]) ** 2)
    return ca.Function("passage_sweep", [p], [ca.vertcat(amplitude, e["resultant"])])


def steady_values(model: SeparatorModel, params: Parameters, speeds: np.ndarray, quantity: str) -> np.ndarray:
    """The quantity's steady peak at each speed (numeric, the analysis' expressions), through one compiled batch
    where a compiler works (:func:`vsopt.cache.batch_evaluator`: the cache's library, a work area of its own
    per call, so concurrent callers never share one)."""
    P = np.tile(params.vector()[None, :], (len(speeds), 1))
    P[:, PARAMETER_INDEX["omega"]] = speeds
    evaluate, _lookup = batch_evaluator(sweep_function(model))
    return evaluate(P)[:, list(QUANTITIES).index(quantity)]


def fine_sweep(model: SeparatorModel, params: Parameters, quantity: str, natural_hz=None) -> dict:
    """The second method: the largest steady value below the drive on a fine sweep, with its speed."""
    if natural_hz is None:
        natural_hz = modal_analysis(model, params).natural_frequencies_hz
    speeds = sweep_speeds(params, natural_hz)
    vals = steady_values(model, params, speeds, quantity)
    k = int(np.argmax(vals))
    return {
        "value": float(vals[k]),
        "speed_rad_s": float(speeds[k]),
        "unit": QUANTITIES[quantity],
        "points": len(speeds),
        "method": METHOD_SWEEP,
    }
