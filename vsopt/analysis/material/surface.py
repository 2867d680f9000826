"""Both methods over the sifting surface: per point and aggregated (issue 13, section 2).

Per point, from its first-harmonic motion: stroke (peak-to-peak along the excitation), machine
factor K = A omega^2 / g, throw index Kv = A_n omega^2 / (g cos alpha), the regime, and from method
(b) (valid in every regime) the lift-off phase, the flight time as a fraction of the period and the
mean transport velocity along the deck (y, z) with its direction; method (a) beside it where the
point throws (1 < Kv <= sqrt(1 + pi^2), plastic impact). Over the surface: the throw index's range,
the regime (common to every point, else "mixed"), the mean transport velocity (the mean of the
points' vectors: its magnitude and direction) and its spread, (max - min) / mean of the points'
speeds (null when the mean speed is zero to rounding: there is no transport to be uneven).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .deck import REGIMES, Deck, PointMotion, classify, machine_factor, stick_margin, throw_index
from .particle import ParticleResult, simulate_particle
from .throw import throw_solution

#: Names of the two methods, as the results say which produced each number.
METHOD_A = "throw solution (a): lift-off, flight by a CasADi rootfinder, no slip in contact"
METHOD_B = "event-driven particle simulation (b): stick, Coulomb slide, flight, impact"

#: A mean transport speed below this fraction of the deck's velocity amplitude is zero to rounding.
ZERO_SPEED = 1e-9


@dataclass(frozen=True)
class PointProcess:
    """What the material does at one sieve point (SI; phases in rad of the normal motion)."""

    point: np.ndarray
    motion: PointMotion
    stroke: float
    machine_factor: float
    throw_index: float
    regime: str
    stick_margin: float
    particle: ParticleResult = field(repr=False)
    throw: dict | None = field(default=None, repr=False)

    @property
    def transport(self) -> np.ndarray:
        return self.particle.transport

    @property
    def speed(self) -> float:
        return self.particle.speed

    @property
    def direction(self) -> float:
        """Angle of the transport from +y towards +z, rad."""
        return float(np.arctan2(self.transport[1], self.transport[0]))

    def as_dict(self) -> dict:
        out = {
            "point": list(map(float, self.point)),
            "stroke": self.stroke,
            "machine_factor": self.machine_factor,
            "throw_index": self.throw_index,
            "regime": self.regime,
            "lift_off_phase": self.particle.lift_off_phase,
            "flight_fraction": self.particle.flight_fraction,
            "transport_velocity": list(map(float, self.transport)),
            "transport_speed": self.speed,
            "transport_direction_deg": float(np.degrees(self.direction)) if self.speed > 0 else None,
            "periodic": self.particle.periodic,
            "method": "b",
        }
        if self.throw is not None:
            out["throw_solution"] = {
                "lift_off_phase": self.throw["lift_off_phase"],
                "flight_fraction": self.throw["flight_fraction"],
                "transport_velocity": list(map(float, self.throw["transport"])),
                "method": "a",
            }
        return out


@dataclass(frozen=True)
class SurfaceProcess:
    """Per point and over the surface; ``machine`` is the mass centre's (O1's) stroke and K."""

    deck: Deck
    omega: float
    source: str  # which steady motion: "simulated" or "harmonic" (the METHODS keys)
    machine: dict
    points: tuple[PointProcess, ...]

    def aggregates(self) -> dict:
        kv = np.array([p.throw_index for p in self.points])
        regimes = [p.regime for p in self.points]
        counts = {r: regimes.count(r) for r in REGIMES if r in regimes}
        vec = np.array([p.transport for p in self.points])
        speeds = np.linalg.norm(vec, axis=1)
        mean_vec = vec.mean(axis=0)
        deck_speed = self.omega * max(np.linalg.norm(p.motion.a) + np.linalg.norm(p.motion.b) for p in self.points)
        zero = speeds.mean() <= ZERO_SPEED * max(deck_speed, 1e-300)
        diffs = [_throw_difference(p) for p in self.points if p.throw is not None]
        return {
            "machine_factor": self.machine["machine_factor"],
            "stroke": self.machine["stroke"],
            "throw_index": {"min": float(kv.min()), "max": float(kv.max())},
            "regime": regimes[0] if len(counts) == 1 else "mixed",
            "regime_counts": counts,
            "transport_velocity": {
                "mean": float(np.linalg.norm(mean_vec)),
                "mean_vector": list(map(float, mean_vec)),
                "direction_deg": None if zero else float(np.degrees(np.arctan2(mean_vec[1], mean_vec[0]))),
                "spread": None if zero else float((speeds.max() - speeds.min()) / speeds.mean()),
                "min": float(speeds.min()),
                "max": float(speeds.max()),
                "method": "b",
            },
            "throw_solution_vs_simulation": {
                "points": len(diffs),
                "flight_fraction_max_abs_diff": max((d[0] for d in diffs), default=None),
                "transport_max_rel_diff": max((d[1] for d in diffs), default=None),
            },
            "all_periodic": all(p.particle.periodic for p in self.points),
        }

    def as_dict(self) -> dict:
        d = self.deck
        return {
            **self.aggregates(),
            "deck": {
                "gravity": list(map(float, d.gravity)),
                "inclination_deg": float(np.degrees(d.inclination)),
                "friction": d.friction,
                "restitution": d.restitution,
            },
            "motion": self.source,
            "method": {"transport": METHOD_B, "cross_check": METHOD_A},
            "per_point": [p.as_dict() for p in self.points],
        }


def _throw_difference(p: PointProcess) -> tuple[float, float]:
    a, b = p.throw, p.particle
    scale = max(np.linalg.norm(b.transport), 1e-300)
    return abs(a["flight_fraction"] - b.flight_fraction), float(np.linalg.norm(a["transport"] - b.transport) / scale)


def point_process(point, a, b, omega: float, e: np.ndarray, deck: Deck, settings=None) -> PointProcess:
    """Both methods at one point; ``e`` the unit excitation direction."""
    motion = PointMotion(np.asarray(a, float), np.asarray(b, float), omega)
    along = motion.along_amplitude(e)
    kv = throw_index(motion, deck)
    margin = stick_margin(motion, deck)
    return PointProcess(
        point=np.asarray(point, float),
        motion=motion,
        stroke=2 * along,
        machine_factor=machine_factor(along, omega, deck.g),
        throw_index=kv,
        regime=classify(kv, margin),
        stick_margin=margin,
        particle=simulate_particle(motion, deck, settings),
        throw=throw_solution(motion, deck),
    )


def surface_process(
    points, a, b, omega: float, beta: float, deck: Deck, centre: tuple, source: str, settings=None
) -> SurfaceProcess:
    """Every point of the surface; a, b (n, 3) first-harmonic coefficients, ``centre`` = (a, b) of O1."""
    e = np.array([np.sin(beta), np.cos(beta), 0.0])
    along_c = PointMotion(np.asarray(centre[0], float), np.asarray(centre[1], float), omega).along_amplitude(e)
    machine = {"stroke": 2 * along_c, "machine_factor": machine_factor(along_c, omega, deck.g)}
    pts = tuple(point_process(p, ai, bi, omega, e, deck, settings) for p, ai, bi in zip(points, a, b))
    return SurfaceProcess(deck=deck, omega=omega, source=source, machine=machine, points=pts)
