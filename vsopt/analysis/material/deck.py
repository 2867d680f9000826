"""The deck, gravity and a sieve point's motion in deck coordinates.

The sifting surface is the frame's y-z plane, normal x (as :func:`vsopt.analysis.sieve.surface_points`
places the points). The deck's orientation against gravity is given by the ``process:`` section:
an inclination alpha about z, gravity g (-cos alpha, sin alpha, 0) in frame coordinates (alpha > 0:
+y runs down the slope), or an explicit direction. The frame's rotations tilt the deck by at most
the angle amplitudes (0.5 mrad at the paper's operating point); that tilt is neglected, so the
normal stays x.

A point's first-harmonic displacement d(t) = a cos(omega t) + b sin(omega t) splits into the normal
part u_n = a_x cos + b_x sin = A_n sin(omega t + phi_n) and the tangential part (y, z components).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Throw index at which a flight lasts exactly one period: sqrt(1 + pi^2) (flight angle 2 pi).
KV_ONE_PERIOD = float(np.sqrt(1.0 + np.pi**2))

#: Regime names, in the order of increasing throw index.
REGIMES = ("resting", "sliding", "throw", "long_flight")


@dataclass(frozen=True)
class Deck:
    """Gravity on the material (m/s^2, frame coordinates), friction and normal restitution."""

    gravity: tuple[float, float, float]
    friction: float
    restitution: float = 0.0

    @classmethod
    def inclined(cls, alpha: float = 0.0, g: float = 9.81, friction: float = 0.5, restitution: float = 0.0) -> Deck:
        """A deck inclined by ``alpha`` (rad) about z: gravity g (-cos alpha, sin alpha, 0)."""
        return cls((-g * np.cos(alpha), g * np.sin(alpha), 0.0), friction, restitution)

    @classmethod
    def from_config(cls, process) -> Deck:
        """From a validated ``process:`` section (:class:`vsopt.config.schema.Process`)."""
        if process.gravity_direction is not None:
            d = np.asarray(process.gravity_direction, dtype=float)
            d = d / np.linalg.norm(d)
            return cls(tuple(map(float, process.gravity * d)), process.friction, process.restitution)
        return cls.inclined(process.inclination or 0.0, process.gravity, process.friction, process.restitution)

    @property
    def g(self) -> float:
        return float(np.linalg.norm(self.gravity))

    @property
    def g_normal(self) -> float:
        """Gravity's component into the deck, g cos alpha (> 0)."""
        return -self.gravity[0]

    @property
    def g_tangential(self) -> np.ndarray:
        """Gravity's component along the deck (y, z), m/s^2."""
        return np.array(self.gravity[1:], dtype=float)

    @property
    def inclination(self) -> float:
        """Angle between the deck's normal and the vertical, rad."""
        return float(np.arccos(min(1.0, self.g_normal / self.g)))


@dataclass(frozen=True)
class PointMotion:
    """A point's first-harmonic displacement a cos(omega t) + b sin(omega t), frame coordinates (m)."""

    a: np.ndarray  # (3,)
    b: np.ndarray  # (3,)
    omega: float

    @property
    def normal_amplitude(self) -> float:
        return float(np.hypot(self.a[0], self.b[0]))

    @property
    def normal_phase(self) -> float:
        """phi_n of u_n = A_n sin(omega t + phi_n), rad."""
        return float(np.arctan2(self.a[0], self.b[0]))

    def along_amplitude(self, e: np.ndarray) -> float:
        """Amplitude along the unit direction ``e`` (the excitation)."""
        return float(np.hypot(e @ self.a, e @ self.b))

    def displacement(self, t) -> np.ndarray:
        """(n, 3) displacement at times t."""
        wt = self.omega * np.asarray(t, dtype=float).reshape(-1, 1)
        return np.cos(wt) * self.a + np.sin(wt) * self.b

    def velocity(self, t) -> np.ndarray:
        wt = self.omega * np.asarray(t, dtype=float).reshape(-1, 1)
        return self.omega * (-np.sin(wt) * self.a + np.cos(wt) * self.b)

    def acceleration(self, t) -> np.ndarray:
        return -(self.omega**2) * self.displacement(t)


def throw_index(motion: PointMotion, deck: Deck) -> float:
    """Kv = A_n omega^2 / (g cos alpha)."""
    return motion.normal_amplitude * motion.omega**2 / deck.g_normal


def machine_factor(along_amplitude: float, omega: float, g: float) -> float:
    """K = A omega^2 / g with A the amplitude along the excitation."""
    return along_amplitude * omega**2 / g


def stick_margin(motion: PointMotion, deck: Deck, samples: int = 4096) -> float:
    """min over the period of mu N/m - |deck tangential acceleration - g_t| (m/s^2), in contact.

    >= 0: friction can carry the particle with the deck at every phase (the resting regime, if it
    never lifts off); < 0: the deck's tangential acceleration beats friction somewhere (sliding).
    """
    t = np.linspace(0.0, 2 * np.pi / motion.omega, samples, endpoint=False)
    acc = motion.acceleration(t)
    normal = deck.g_normal + acc[:, 0]
    need = np.linalg.norm(acc[:, 1:] - deck.g_tangential, axis=1)
    return float(np.min(deck.friction * normal - need))


def classify(kv: float, stick: float) -> str:
    """The regime from the throw index and the stick margin (see :func:`stick_margin`)."""
    if kv > KV_ONE_PERIOD * (1 + 1e-12):
        return "long_flight"
    if kv > 1.0:
        return "throw"
    return "resting" if stick >= 0 else "sliding"


def regime_map(deck: Deck, omega: float, betas: np.ndarray, strokes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Throw index and regime (index into :data:`REGIMES`) of a straight path along the excitation.

    The point moves (stroke / 2) sin(omega t) along e = (sin beta, cos beta, 0); rows are strokes,
    columns betas. This is the idealized machine (no rocking) that the regime map shows.
    """
    kv = np.empty((len(strokes), len(betas)))
    reg = np.empty_like(kv, dtype=int)
    for j, beta in enumerate(betas):
        e = np.array([np.sin(beta), np.cos(beta), 0.0])
        for i, s in enumerate(strokes):
            m = PointMotion(np.zeros(3), 0.5 * s * e, omega)
            kv[i, j] = throw_index(m, deck)
            reg[i, j] = REGIMES.index(classify(kv[i, j], stick_margin(m, deck, samples=512)))
    return kv, reg
