"""How far a design is from the limits of an ``optimize.limits`` section, limit by limit.

Used for an infeasible case: of the designs its starts ended at, the one with the smallest
worst excess is the closest design found, reported with the limits it misses. Evaluated on
the design alone, with the methods the optimizer's harmonic path uses: the linear model's
harmonic steady state (sieve metrics, coordinate amplitudes, foundation force) and the
eigen-analysis (natural frequencies; the isolation ratio) and, for the passage limits, a fine
sweep of harmonic solutions below the drive (:func:`vsopt.optimize.passage.fine_sweep`), so the numbers do not depend on the NLP's auxiliary
unknowns, which an infeasible solve leaves unconverged.

Each limit's ``excess`` is relative and positive when the limit is missed: value / limit - 1
for an upper limit, 1 - value / limit for a lower one (the along amplitude's minimum, the
nearest mode's distance from the drive).
"""

from __future__ import annotations

import numpy as np

from ..analysis.foundation import foundation_harmonic, isolation_ratios
from ..analysis.harmonic import build_harmonic_function, harmonic_response
from ..analysis.material.deck import Deck, PointMotion, throw_index
from ..analysis.material.throw import throw_solution
from ..analysis.modal import modal_analysis
from ..analysis.sieve import sieve_from_harmonic
from ..analysis.springs import spring_report
from ..model.parameters import COORDINATES, Parameters
from ..model.separator import SeparatorModel
from ..model.supports import SUPPORTS
from .passage import QUANTITIES, fine_sweep

#: An excess above this counts as a miss: the NLP's own feasibility tolerance is ~1e-8 on
#: the scaled constraints, the margin's eigen-analysis check allows 1e-6 (run.MARGIN_RTOL).
MISS_TOLERANCE = 1e-6

METHOD = "harmonic steady state of the linear model and eigen-analysis of the design"

#: The throw index of a miss: from the harmonic sieve motion's normal amplitude.
METHOD_THROW_INDEX = "harmonic solution"


def _entry(value: float, limit: float, upper: bool, unit: str) -> dict:
    excess = value / limit - 1.0 if upper else 1.0 - value / limit
    return {
        "value": float(value),
        "limit": float(limit),
        "kind": "max" if upper else "min",
        "unit": unit,
        "excess": float(excess),
        "missed": bool(excess > MISS_TOLERANCE),
    }


def limit_misses(
    model: SeparatorModel, params: Parameters, points, limits, harmonic=None, springs=None, gravity=None
) -> dict:
    """{limit name: value, limit, kind (max/min), unit, excess, missed} for every limit that is set.

    ``springs``: the config's ``springs:`` section, for the spring limits (the analysis' beam closed forms);
    ``gravity`` (3,), the deck's (with a process: section), for the material's limits.
    """
    hf = harmonic if harmonic is not None else build_harmonic_function(model)
    h = harmonic_response(hf, params)
    sieve = sieve_from_harmonic(model, h, params, points)
    agg = sieve.aggregates
    amp = h.amplitude_dict()
    out = {}
    for name, key in (
        ("transverse_ratio", "transverse_ratio_max"),
        ("ellipticity", "ellipticity_max"),
        ("along_spread", "along_spread"),
    ):
        limit = getattr(limits, name)
        if limit is not None:
            out[name] = _entry(agg[key], limit, True, "1")
    if limits.along_min is not None:
        out["along_min"] = _entry(float(np.min(sieve.along)), limits.along_min, False, "m")
    if limits.along_mean is not None:
        out["along_mean"] = _entry(agg["along_mean"], limits.along_mean, False, "m")
    natural = None  # the eigen-analysis, run once for whichever limits need it

    def natural_hz():
        nonlocal natural
        if natural is None:
            natural = np.asarray(modal_analysis(model, params).natural_frequencies_hz)
        return natural

    if limits.frequency_margin is not None:
        f = natural_hz()
        fe = params.omega / (2 * np.pi)
        rel = np.abs(f - fe) / fe
        k = int(np.argmin(rel))
        out["frequency_margin"] = {
            **_entry(rel[k], limits.frequency_margin, False, "1"),
            "nearest_mode_hz": float(f[k]),
            "excitation_hz": float(fe),
        }
    if limits.max_angle is not None:
        c = max(("psi", "theta", "phi"), key=lambda c: amp[c])
        out["max_angle"] = {**_entry(amp[c], limits.max_angle, True, "rad"), "coordinate": c}
    for c, v in limits.amplitude.items():
        out[f"amplitude_{c}"] = _entry(amp[c], v, True, "m" if COORDINATES.index(c) < 3 else "rad")
    forces = foundation_harmonic(model, params)
    if limits.foundation_force is not None:
        out["foundation_force"] = {
            **_entry(forces.resultant, limits.foundation_force, True, "N"),
            "per_support_N": {s: forces.support_peak(j) for j, s in enumerate(SUPPORTS)},
        }
    if limits.transmissibility is not None:
        out["transmissibility"] = _entry(forces.transmissibility, limits.transmissibility, True, "1")
    if getattr(limits, "spring_stress", None) is not None or getattr(limits, "goodman_safety", None) is not None:
        rep = spring_report(springs, params, forces)
        if limits.spring_stress is not None:
            out["spring_stress"] = _entry(rep.stress_amplitude, limits.spring_stress, True, "Pa")
        if limits.goodman_safety is not None:
            out["goodman_safety"] = _entry(rep.goodman_safety, limits.goodman_safety, False, "1")
    if limits.isolation_ratio is not None or any(getattr(limits, q) is not None for q in QUANTITIES):
        f = natural_hz()
        if limits.isolation_ratio is not None:
            iso = isolation_ratios(f, params.omega / (2 * np.pi))
            # no mode below the drive: nothing to isolate, the ratio is met (reported as infinite)
            out["isolation_ratio"] = _entry(min(iso.values(), default=np.inf), limits.isolation_ratio, False, "1")
        for q in QUANTITIES:
            if getattr(limits, q) is not None:
                sweep = fine_sweep(model, params, q, f)
                out[q] = {
                    **_entry(sweep["value"], getattr(limits, q), True, QUANTITIES[q]),
                    "speed_rad_s": sweep["speed_rad_s"],
                    "method": sweep["method"],
                }
    if gravity is not None and limits.throw_index is not None:
        out.update(material_misses(sieve, params.omega, limits, gravity))
    return out


def material_misses(sieve, omega: float, limits, gravity) -> dict:
    """The material's limits (issue 13) on the harmonic sieve motion: the Kv band's ends and, by the throw
    solution (a), the transport limits (a point outside the throw regime transports nothing by (a))."""
    deck = Deck(tuple(map(float, gravity)), friction=0.0)
    motions = [PointMotion(a, b, omega) for a, b in zip(sieve.a, sieve.b)]
    kv = np.array([throw_index(m, deck) for m in motions])
    lo, hi = limits.throw_index
    out = {
        "throw_index_min": {**_entry(kv.min(), lo, False, "1"), "method": METHOD_THROW_INDEX},
        "throw_index_max": {**_entry(kv.max(), hi, True, "1"), "method": METHOD_THROW_INDEX},
    }
    if limits.transport_min is not None or limits.transport_spread is not None:
        sol = [throw_solution(m, deck) for m in motions]
        speed = np.array([0.0 if s is None else float(np.linalg.norm(s["transport"])) for s in sol])
        if limits.transport_min is not None:
            out["transport_min"] = {
                **_entry(speed.min(), limits.transport_min, False, "m/s"),
                "method": "throw solution",
            }
        if limits.transport_spread is not None:
            spread = (speed.max() - speed.min()) / speed.mean() if speed.mean() > 0 else np.inf
            out["transport_spread"] = {**_entry(spread, limits.transport_spread, True, "1"), "method": "throw solution"}
    return out


def worst_excess(misses: dict) -> float:
    """The largest excess over the limits (negative when every limit is met with room to spare)."""
    return max((m["excess"] for m in misses.values()), default=-np.inf)


def missed(misses: dict) -> dict:
    """Only the limits that are missed."""
    return {k: m for k, m in misses.items() if m["missed"]}
