"""The material's throw and transport in the NLP (issue 13, section 3): method (a) as constraints.

At every sieve point i the throw solution (a) (:mod:`vsopt.analysis.material.throw`) enters through two
unknowns and two equalities, so that the NLP stays a closed SX expression and smooth everywhere IPOPT
may step:

* kappa_i, with kappa_i^2 = Kv_i^2 - 1 (Kv_i = A_n,i omega^2 / g_n from the point's motion). The Kv band
  [Kv_min, Kv_max] of ``optimize.limits.throw_index`` is the bound sqrt(Kv_min^2 - 1) <= kappa_i <=
  sqrt(Kv_max^2 - 1). IPOPT keeps bounds at every iterate (interior point), so every point stays inside
  the throw regime 1 < Kv <= sqrt(1 + pi^2) throughout, where (a) holds and is differentiable; the
  lift-off phase atan2(1, kappa) and the flight are smooth in kappa even at its bounds.
* theta_i, the flight angle, with the landing equation G(theta_i; kappa_i) = 0 (the equation the
  analysis's CasADi rootfinder solves), bounded to (0, 2 pi]: for 0 < kappa <= pi its first positive
  root, the one (a) takes, is the only root there.

At the regime boundaries: Kv -> 1 (kappa -> 0) the flight and the transport vanish and the lift-off
phase's derivative in Kv grows as 1 / sqrt(Kv^2 - 1) (why the band's min must exceed 1); at Kv =
sqrt(1 + pi^2) (kappa = pi, theta = 2 pi) the flight lasts one period, and beyond it (a) does not hold,
which the band's max (<= sqrt(1 + pi^2), checked by the config) excludes. A design whose motion cannot
reach the band makes the equalities infeasible: IPOPT's local infeasibility, confirmed by restarts.

The transport vector v_i (y, z along the deck, m/s) is (a)'s, its speed |v_i|. Over the surface, as the
analysis reports it (:meth:`vsopt.analysis.material.surface.SurfaceProcess.aggregates`): the mean transport
|mean_i v_i| and the spread (max - min) / mean of the speeds, written with two auxiliary unknowns
lo <= |v_i| / mean <= hi (spread = hi - lo at the optimum, smooth).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..analysis.material.throw import flight_angle_guess, landing_residual, throw_expressions
from ..model.parameters import PARAMETER_INDEX
from .design import DesignSpace
from .nlp import NLPBuilder

#: The method that produces the NLP's transport (the METHODS key in vsopt.analysis.pipeline).
METHOD_NLP = "throw solution"

#: theta's upper bound: 2 pi (a flight of one period, Kv = sqrt(1 + pi^2)), with room for rounding.
THETA_MAX = 2 * np.pi * (1 + 1e-9)

#: How far the kappa bounds are drawn in (relative): twice IPOPT's default bound relaxation.
_BOUND_INSET = 2e-8

#: Added under the square root of a speed: |v| stays smooth at v = 0 (1e-12 m/s, far below any transport).
_TINY_SPEED_SQ = 1e-24


@dataclass
class Transport:
    """The transport block's expressions (SX of the NLP's unknowns and parameters)."""

    kv: ca.SX  # (1, n) throw index
    flight_fraction: ca.SX  # (1, n)
    transport: ca.SX  # (2, n) m/s, along y and z
    speed: ca.SX  # (1, n)
    mean: ca.SX  # |mean of v_i|, m/s
    spread: ca.SX | None  # hi - lo of |v_i| / mean speed (None when neither the objective nor a limit needs it)
    gravity: ca.SX  # (3, 1) frame, m/s^2


def add_throw(nlp: NLPBuilder, a, b, p, gravity, band, need_transport: bool, need_spread: bool) -> Transport:
    """The throw index band at every point and, with ``need_transport``, (a)'s flight and transport."""
    n = a.shape[1]
    w = p[PARAMETER_INDEX["omega"]]
    g_n = -gravity[0]
    kv_sq = (a[0, :] ** 2 + b[0, :] ** 2) * w**4 / g_n**2
    lo, hi = (float(np.sqrt(k**2 - 1)) for k in band)
    # IPOPT relaxes every bound by bound_relax_factor (1e-8) x max(1, |bound|): drawn in by twice that, so that even
    # a relaxed iterate stays inside the band (and, at a band's max of sqrt(1 + pi^2), inside the throw regime)
    lo, hi = lo + _BOUND_INSET * max(1.0, lo), hi - _BOUND_INSET * max(1.0, hi)
    kappa = ca.SX.sym("throw_kappa", 1, n)
    kv_of = nlp.evaluator(kv_sq)

    def kappa_guess(values, case):
        return np.clip(np.sqrt(np.maximum(np.array(kv_of(values, case)).ravel() - 1, 0.0)), lo, hi)

    nlp.add_variables("throw_kappa", kappa, lo, hi, kappa_guess)
    nlp.add_constraints("throw_index", kv_sq - 1 - kappa**2, 0.0, 0.0)
    kv = ca.sqrt(1 + kappa**2)
    if not need_transport:
        return Transport(
            kv=kv, flight_fraction=None, transport=None, speed=None, mean=None, spread=None, gravity=gravity
        )
    theta = ca.SX.sym("flight_angle", 1, n)
    guess = ca.Function("flight_guess", [kappa], [flight_angle_guess(kappa)])
    theta_lo = 0.5 * float(flight_angle_guess(lo))  # the root lies within 6 % of the guess (throw.py)
    nlp.add_variables(
        "flight_angle",
        theta,
        theta_lo,
        THETA_MAX,
        lambda values, case: np.minimum(np.array(guess(values["throw_kappa"])).ravel(), 2 * np.pi),
    )
    # G is about kappa / 6 at theta = 0: scaled by 6 to order one
    nlp.add_constraints("landing", 6 * ca.horzcat(*[landing_residual(theta[i], kappa[i]) for i in range(n)]), 0.0, 0.0)
    cols = [throw_expressions(a[:, i], b[:, i], w, gravity, kappa=kappa[i], theta=theta[i]) for i in range(n)]
    transport = ca.horzcat(*[c["transport"] for c in cols])
    speed = ca.sqrt(ca.sum1(transport**2) + _TINY_SPEED_SQ)
    mean = ca.sqrt(ca.sumsqr(ca.sum2(transport) / n) + _TINY_SPEED_SQ)
    spread = None
    if need_spread:
        band_sym = ca.SX.sym("transport_band", 2)
        ratio = speed / (ca.sum2(speed) / n)
        nlp.add_variables(
            "transport_band", band_sym, 0.0, np.inf, nlp.evaluator(ca.vertcat(ca.mmin(ratio), ca.mmax(ratio)))
        )
        nlp.add_constraints("transport_band", ca.horzcat(ratio - band_sym[0], band_sym[1] - ratio), 0.0, np.inf)
        spread = band_sym[1] - band_sym[0]
    return Transport(
        kv=kv,
        flight_fraction=theta / (2 * np.pi),
        transport=transport,
        speed=speed,
        mean=mean,
        spread=spread,
        gravity=gravity,
    )


def add_material(nlp: NLPBuilder, a, b, z, p, design: DesignSpace, optimize) -> Transport | None:
    """The material's limits and objective terms of ``optimize`` (None when it uses none)."""
    lim, obj = optimize.limits, optimize.objective
    if lim.throw_index is None:
        return None  # the config requires the band wherever transport is used (schema._material_rules)
    need_transport = obj.transport or lim.transport
    need_spread = obj.kind == "target_transport" or lim.transport_spread is not None
    tr = add_throw(
        nlp, a, b, p, design.symbolic_gravity(z, nlp.parameters), lim.throw_index, need_transport, need_spread
    )
    if lim.transport_min is not None:
        nlp.add_constraints("transport_min", tr.speed / lim.transport_min, 1.0, np.inf)
    if lim.transport_spread is not None:
        nlp.add_constraints("transport_spread", tr.spread / lim.transport_spread, -np.inf, 1.0)
    if obj.kind == "target_transport":
        nlp.add_constraints("transport_target", tr.mean / obj.transport_target, 1.0, 1.0)
    return tr


def transport_objective(tr: Transport, obj):
    """The first term of the objective for a transport kind: -mean / reference, or the spread at the target."""
    if obj.kind == "max_transport":
        return -tr.mean / obj.transport_reference
    return tr.spread
