"""Every optimum's transport verified by the particle simulation (b) at every sieve point (issue 13, section 3).

The NLP's transport is the throw solution (a) written as constraints (:mod:`vsopt.optimize.transport`). At the
optimum's own steady motion (the NLP's, the same a, b per point) three numbers are set side by side:

* the NLP's value against (a) evaluated separately (:func:`vsopt.analysis.material.throw.throw_solution`, the
  CasADi rootfinder): the same equations, so they agree to the NLP's tolerance (``NLP_RTOL``);
* (a) against (b) (:func:`vsopt.analysis.material.particle.simulate_particle`, stick, Coulomb slide, flight,
  impact) for the flight time: with plastic impact the normal motion (lift-off where N = 0, landing) does not
  depend on the tangential slip, so both are exact and agree to ``verification.flight_rtol`` (1e-6);
* (a) against (b) for the transport: (a) assumes the material rides with the deck while in contact (no slip);
  (b) does not. N vanishes at lift-off while the deck's tangential acceleration does not, so at finite friction
  the material always slips before it lifts off, and may slide after landing: (b)'s transport differs from
  (a)'s by an amount that falls with the friction and with Kv (the contact gets shorter; it lasts no time at
  Kv = sqrt(1 + pi^2), where both give pi g cot(beta) / omega on a horizontal deck). Measured on straight paths
  (beta 29 to 63 deg, alpha 0 and 5 deg): 2.3 to 12 % at mu = 0.5 and Kv 2 to 3.2, 1.1 to 6 % at mu = 2
  (docs/process.md). The tolerance ``verification.transport_rtol`` (default 5 %) accepts that modelling
  difference; where it is exceeded the optimum is reported as not verified, with (b)'s time sliding per period
  (the slip (a) neglects) beside it;
* (b) once more with ample friction (``AMPLE_FRICTION``, the assumption (a) makes) against (a): the two methods
  then model the same physics and agree to ``AMPLE_RTOL`` (1e-4, tests/test_process.py's cross-check), which
  shows that a difference at the real friction is the slip's and not a numerical one.
"""

from __future__ import annotations

import numpy as np

from ..analysis.material.deck import Deck, PointMotion
from ..analysis.material.particle import simulate_particle
from ..analysis.material.throw import throw_solution

#: The NLP's transport and flight against (a) evaluated separately: the same equations, solved by IPOPT to
#: its tolerance (1e-8 on the scaled constraints) instead of by Newton to rounding.
NLP_RTOL = 1e-6

#: Friction at which the particle cannot slip in contact (at the deck accelerations of a screen, < 10 g).
AMPLE_FRICTION = 1e6

#: (a) vs (b) at ample friction: the cross-check's tolerance (six throw cases, tests/test_process.py).
AMPLE_RTOL = 1e-4

METHOD_A = "throw solution"
METHOD_B = "particle simulation"


def _rel(x: float, ref: float) -> float:
    return abs(x - ref) / max(abs(ref), 1e-300)


def verify_transport(throw: dict, process, tolerances) -> dict:
    """(a) and (b) at every point of the optimum's motion against the NLP's prediction ``throw``
    (:meth:`vsopt.optimize.problem.DesignProblem.throw_value`); ``process`` the config's process: section."""
    deck = Deck(tuple(map(float, throw["gravity"])), process.friction, process.restitution)
    ample = Deck(deck.gravity, AMPLE_FRICTION, process.restitution)
    rows = []
    for i, (a, b) in enumerate(zip(throw["a"], throw["b"])):
        motion = PointMotion(np.asarray(a, float), np.asarray(b, float), throw["omega"])
        sa = throw_solution(motion, deck)
        pb = simulate_particle(motion, deck, process.particle)
        pn = simulate_particle(motion, ample, process.particle)
        v_nlp = np.asarray(throw["transport"][i], float)
        row = {
            "throw_index_nlp": float(throw["throw_index"][i]),
            "speed_nlp": float(np.linalg.norm(v_nlp)),
            "flight_fraction_nlp": float(throw["flight_fraction"][i]),
            "speed_b": pb.speed,
            "flight_fraction_b": pb.flight_fraction,
            "slide_fraction_b": pb.slide_fraction,
            "speed_b_ample_friction": pn.speed,
            "periodic_b": pb.periodic and pn.periodic,
        }
        if sa is None:  # the NLP's bounds keep every point in the regime: only the NLP's tolerance can put one outside
            row.update(
                speed_a=None, flight_fraction_a=None, nlp_vs_a=None, transport_rel=None, flight_rel=None, ample_rel=None
            )
        else:
            va = np.asarray(sa["transport"], float)
            scale = max(np.linalg.norm(va), throw["zero_speed"])  # a zero transport (to rounding) is not divided by
            row.update(
                speed_a=float(np.linalg.norm(va)),
                flight_fraction_a=sa["flight_fraction"],
                nlp_vs_a=float(
                    max(np.linalg.norm(v_nlp - va) / scale, _rel(row["flight_fraction_nlp"], sa["flight_fraction"]))
                ),
                transport_rel=float(np.linalg.norm(pb.transport - va) / scale),
                flight_rel=_rel(pb.flight_fraction, sa["flight_fraction"]),
                ample_rel=float(
                    max(np.linalg.norm(pn.transport - va) / scale, _rel(pn.flight_fraction, sa["flight_fraction"]))
                ),
            )
        rows.append(row)
    in_regime = all(r["speed_a"] is not None for r in rows)

    def worst(key):
        vals = [r[key] for r in rows if r[key] is not None]
        return max(vals) if vals else None

    nlp_ok = in_regime and worst("nlp_vs_a") <= NLP_RTOL
    flight_ok = in_regime and worst("flight_rel") <= tolerances.flight_rtol
    transport_ok = in_regime and worst("transport_rel") <= tolerances.transport_rtol
    ample_ok = in_regime and worst("ample_rel") <= AMPLE_RTOL
    periodic = all(r["periodic_b"] for r in rows)
    speeds_b = np.array([r["speed_b"] for r in rows])
    out = {
        "methods": {
            "nlp": f"{METHOD_A} (a) as NLP constraints",
            "a": METHOD_A,
            "b": METHOD_B,
            "motion": "the optimum's steady motion as the NLP computed it (first harmonic per point)",
        },
        "points": len(rows),
        "nlp_vs_a_max_rel": worst("nlp_vs_a"),
        "transport_rel_max": worst("transport_rel"),
        "flight_rel_max": worst("flight_rel"),
        "slide_fraction_max_b": worst("slide_fraction_b"),
        "ample_friction_rel_max": worst("ample_rel"),
        "mean_speed": {"nlp": float(throw["mean"]), "b_mean_of_speeds": float(speeds_b.mean())},
        "tolerances": {
            "nlp_vs_a": NLP_RTOL,
            "flight_rtol": tolerances.flight_rtol,
            "transport_rtol": tolerances.transport_rtol,
            "ample_friction": AMPLE_RTOL,
        },
        "ample_friction": AMPLE_FRICTION,
        "all_periodic_b": periodic,
        "nlp_agrees_with_a": bool(nlp_ok),
        "flight_agrees": bool(flight_ok),
        "transport_agrees": bool(transport_ok),
        "ample_friction_agrees": bool(ample_ok),
        "passed": bool(nlp_ok and flight_ok and transport_ok and ample_ok and periodic),
        "per_point": rows,
    }
    out["verdict"] = verdict(out, in_regime)
    return out


def verdict(check: dict, in_regime: bool = True) -> str:
    """One sentence: verified, or which comparison failed and why (physically)."""
    tol = check["tolerances"]
    if not in_regime:
        return "not verified: a point of the optimum lies outside the throw regime, where (a) does not hold"
    if not check["nlp_agrees_with_a"]:
        return (
            f"not verified: the NLP's transport differs from (a) evaluated separately by "
            f"{check['nlp_vs_a_max_rel']:.3g} (relative, more than {tol['nlp_vs_a']:g}): the solve is not converged"
        )
    if not check["all_periodic_b"]:
        return "not verified: the particle simulation (b) found no periodic regime at some point"
    if not check["ample_friction_agrees"]:
        return (
            f"not verified: with ample friction (mu = {check['ample_friction']:g}, no slip, as (a) assumes) (b) still "
            f"differs from (a) by {check['ample_friction_rel_max']:.3g} (relative, more than {tol['ample_friction']:g})"
        )
    if not check["flight_agrees"]:
        return (
            f"not verified: the flight times of (a) and (b) differ by {check['flight_rel_max']:.3g} (relative, "
            f"more than {tol['flight_rtol']:g})"
        )
    if not check["transport_agrees"]:
        return (
            f"not verified: the particle simulation (b) transports {100 * check['transport_rel_max']:.3g} % "
            f"off the throw solution (a) at the worst point (tolerance {100 * tol['transport_rtol']:g} %): the "
            f"material slides for up to {100 * check['slide_fraction_max_b']:.3g} % of the period in contact, "
            f"slip that (a) neglects: with ample friction (b) agrees with (a) to {check['ample_friction_rel_max']:.2g}, "
            "so the difference is the slip's (the friction is too low for the no-slip throw theory here)"
        )
    return (
        f"verified: (b) within {100 * check['transport_rel_max']:.3g} % of (a) in transport (tolerance "
        f"{100 * tol['transport_rtol']:g} %; the material slides for up to {100 * check['slide_fraction_max_b']:.3g} % "
        f"of the period, which (a) neglects), flight times within {check['flight_rel_max']:.2g}; with ample friction "
        f"within {check['ample_friction_rel_max']:.2g}"
    )
