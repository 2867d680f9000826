"""The material bed's load on the frame (issue 13, section 4).

A bed of mass m_bed lies on the sieve, shared equally by the sieve points (m_i = m_bed / n). At a
point with deck displacement u(t) = Re(U e^{i omega t}) (U = a - i b) the material's force on the
deck is m_i (g - a_particle); its first harmonic is F = -i omega m_i V with V the first harmonic of
the particle's velocity, V = i omega U + W, W that of its velocity over the deck's. Hence

    F = m_i omega^2 U - i omega m_i W:

a bed that moves with the deck (W = 0: below lift-off, Kv < 1, and sticking) is exactly an added
mass m_i; a throwing or sliding bed adds mass and damping through W, from the throw solution (a)
where the point throws, else from the particle simulation (b). Each point's force is reduced to a
describing function per direction, Z_n = F_x / U_x normal, Z_t = F_t . conj(U_t) / |U_t|^2 along the
deck (a direction without motion keeps the rigid value m_i omega^2), i.e. an added mass Re(Z) / omega^2
and damping -Im(Z) / omega, and enters the frame's equations through the point's Jacobian S_i:

    M_bed = sum_i S_i^T diag(m_a,i) S_i,   C_bed = sum_i S_i^T diag(c_a,i) S_i.

The steady motion depends on the bed's state and the bed's on the motion: they are iterated to a
fixed point. The loaded machine's natural frequencies are those of (K, M + M_bed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..modal import undamped_modes
from .deck import Deck, PointMotion, stick_margin, throw_index
from .particle import simulate_particle
from .throw import throw_solution

#: Fixed-point iteration of bed state and steady motion: relative change of X that ends it. Not
#: tighter: the bed force from the particle simulation (b) repeats to about 1e-6 between periods.
BED_TOL = 1e-6
BED_MAX_ITER = 20

#: A direction whose motion is below this fraction of the point's keeps the rigid added mass.
_NO_MOTION = 1e-9


def relative_velocity_harmonic(motion: PointMotion, deck: Deck, settings=None) -> tuple[np.ndarray, str]:
    """W (3,) complex and its method: 0 ("rigid") if the particle rides with the deck, (a) if it throws, else (b)."""
    kv = throw_index(motion, deck)
    if kv <= 1.0 and stick_margin(motion, deck) >= 0:
        return np.zeros(3, complex), "rigid"
    a = throw_solution(motion, deck)
    if a is not None:
        return a["relative_velocity_harmonic"], "a"
    return simulate_particle(motion, deck, settings).relative_velocity_harmonic, "b"


def describing_function(motion: PointMotion, W: np.ndarray, mass: float) -> tuple[np.ndarray, np.ndarray]:
    """Added mass and damping (3,) (frame x, y, z; y and z share the tangential value) of one point's share."""
    w = motion.omega
    U = motion.a - 1j * motion.b
    size = max(np.linalg.norm(U), 1e-300)
    # F / U = m omega^2 (1 - i W / (omega U)): added mass m (1 + Im(W / (omega U))), damping m Re(W / U)
    rn = W[0] / U[0] if abs(U[0]) > _NO_MOTION * size else 0.0
    Ut = U[1:]
    nt = np.vdot(Ut, Ut).real
    rt = np.vdot(Ut, W[1:]) / nt if nt > (_NO_MOTION * size) ** 2 else 0.0
    r = np.array([rn, rt, rt], dtype=complex)
    return mass * (1 + (r / w).imag), mass * r.real


@dataclass(frozen=True)
class LoadedMachine:
    """The machine with a bed of ``bed_mass`` on the sieve."""

    bed_mass: float
    X: np.ndarray  # (6,) complex steady amplitudes
    natural_hz: np.ndarray
    added_mass: np.ndarray  # (6, 6)
    added_damping: np.ndarray  # (6, 6)
    a: np.ndarray  # (n, 3) points' first-harmonic cos coefficients
    b: np.ndarray
    methods: tuple[str, ...]  # per point: rigid, a or b
    iterations: int
    converged: bool


def loaded_machine(
    M, C, K, f, omega: float, S: np.ndarray, deck: Deck, bed_mass: float, settings=None
) -> LoadedMachine:
    """Steady motion and natural frequencies with the bed; S (n, 3, 6) the points' Jacobians."""
    n = S.shape[0]
    share = bed_mass / n
    Ma = np.zeros_like(M)
    Ca = np.zeros_like(C)
    X = _solve(M, C, K, f, omega, Ma, Ca)
    methods: tuple[str, ...] = ()
    converged = bed_mass == 0
    it = 0
    while bed_mass > 0 and it < BED_MAX_ITER:
        it += 1
        U = S @ X  # (n, 3) complex
        Ma, Ca, methods = np.zeros_like(M), np.zeros_like(C), []
        for Si, Ui in zip(S, U):
            motion = PointMotion(Ui.real, -Ui.imag, omega)
            W, how = relative_velocity_harmonic(motion, deck, settings)
            ma, ca = describing_function(motion, W, share)
            Ma += Si.T @ (ma[:, None] * Si)
            Ca += Si.T @ (ca[:, None] * Si)
            methods.append(how)
        X_new = _solve(M, C, K, f, omega, Ma, Ca)
        change = np.linalg.norm(X_new - X) / np.linalg.norm(X_new)
        X = X_new
        if change <= BED_TOL:
            converged = True
            break
    w2, _ = undamped_modes(M + Ma, K)
    U = S @ X
    return LoadedMachine(
        bed_mass=bed_mass,
        X=X,
        natural_hz=np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi),
        added_mass=Ma,
        added_damping=Ca,
        a=U.real,
        b=-U.imag,
        methods=tuple(methods),
        iterations=it,
        converged=converged,
    )


def _solve(M, C, K, f, omega, Ma, Ca):
    """(K - omega^2 (M + Ma) + i omega (C + Ca)) X = -i f."""
    return np.linalg.solve(K - omega**2 * (M + Ma) + 1j * omega * (C + Ca), -1j * np.asarray(f, float).ravel())
