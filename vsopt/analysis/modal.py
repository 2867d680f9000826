"""Modal analysis of the linearized separator at the static equilibrium."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.parameters import COORDINATES, Parameters
from ..model.separator import SeparatorModel
from .tables import modes_frame

#: A coordinate whose share of a mode's kinetic energy is at least this is
#: listed among the mode's dominant coordinates.
DOMINANT_SHARE = 0.1


@dataclass(frozen=True)
class Mode:
    frequency_hz: float
    damped_frequency_hz: float
    damping_ratio: float
    shape: tuple[float, ...]  # mass-normalized, largest |entry| positive
    energy_share: tuple[float, ...]  # kinetic-energy fraction per coordinate
    dominant: tuple[str, ...]

    def as_dict(self) -> dict:
        return {
            "frequency_hz": self.frequency_hz,
            "damped_frequency_hz": self.damped_frequency_hz,
            "damping_ratio": self.damping_ratio,
            "dominant": list(self.dominant),
            "energy_share": dict(zip(COORDINATES, self.energy_share)),
            "shape": dict(zip(COORDINATES, self.shape)),
        }


@dataclass(frozen=True)
class ModalResult:
    modes: tuple[Mode, ...]
    mass: np.ndarray  # M at equilibrium (6, 6)
    vectors: np.ndarray  # mass-normalized undamped shapes, one a column (6, 6)

    def modal_displacements(self, x0: np.ndarray) -> np.ndarray:
        """|eta_j(0)| + |deta_j(0)| of each mode for a start x0 = [q; dq] (12,)."""
        n = self.mass.shape[0]
        Vm = self.vectors.T @ self.mass
        return np.abs(Vm @ x0[:n]) + np.abs(Vm @ x0[n:])

    def to_dataframe(self):
        """The modes as a pandas DataFrame (one row per mode; needs pandas: vsopt[dataframe])."""
        return modes_frame(self)

    @property
    def natural_frequencies_hz(self) -> np.ndarray:
        return np.array([m.frequency_hz for m in self.modes])

    @property
    def damped_frequencies_hz(self) -> np.ndarray:
        return np.array([m.damped_frequency_hz for m in self.modes])

    @property
    def damping_ratios(self) -> np.ndarray:
        return np.array([m.damping_ratio for m in self.modes])


def undamped_modes(M: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve K v = w^2 M v (M symmetric positive definite): (w^2 ascending, V mass-normalized, V^T M V = I).

    numpy's Cholesky and symmetric eigensolver (scipy.linalg's generalized eigh would cost its import,
    0.3 s, in every command that asks for modes)."""
    L = np.linalg.cholesky(0.5 * (M + M.T))
    Li = np.linalg.inv(L)
    A = Li @ K @ Li.T
    w2, U = np.linalg.eigh(0.5 * (A + A.T))
    V = Li.T @ U
    return w2, V


def damped_eigenvalues(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """State-space eigenvalues and eigenvectors (q-part) of M q'' + C q' + K q = 0."""
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    lam, vec = np.linalg.eig(A)
    return lam, vec[:n]


def modal_analysis(model: SeparatorModel, params: Parameters) -> ModalResult:
    """Natural frequencies, mode shapes, damped frequencies and damping ratios.

    Damped modes are paired with undamped ones by the largest modal assurance
    criterion between their shapes.
    """
    M, C, K, _ = model.linearize(params)
    w2, V = undamped_modes(M, K)
    if np.any(w2 < -1e-9 * np.max(np.abs(w2))):
        raise ValueError("the stiffness matrix is not positive semi-definite")
    w = np.sqrt(np.clip(w2, 0, None))
    lam, Z = damped_eigenvalues(M, C, K)
    upper = lam.imag >= 0
    lam, Z = lam[upper], Z[:, upper]
    modes = []
    used: set[int] = set()
    for j in range(len(w)):
        v = V[:, j]
        mac = np.array(
            [
                abs(np.vdot(v, M @ Z[:, i])) ** 2 / (np.real(np.vdot(Z[:, i], M @ Z[:, i])) + 1e-300)
                for i in range(Z.shape[1])
            ]
        )
        mac[list(used)] = -1
        i = int(np.argmax(mac))
        used.add(i)
        li = lam[i]
        zeta = float(-li.real / abs(li)) if abs(li) > 0 else 1.0
        share = v * (M @ v)  # kinetic-energy share of each coordinate
        share = share / share.sum()
        shape = v / np.max(np.abs(v)) * np.sign(v[np.argmax(np.abs(v))])
        order = np.argsort(-share)
        dominant = tuple(COORDINATES[k] for k in order if share[k] >= DOMINANT_SHARE)
        modes.append(
            Mode(
                frequency_hz=float(w[j] / (2 * np.pi)),
                damped_frequency_hz=float(abs(li.imag) / (2 * np.pi)),
                damping_ratio=zeta,
                shape=tuple(map(float, shape)),
                energy_share=tuple(map(float, share)),
                dominant=dominant,
            )
        )
    return ModalResult(tuple(modes), mass=M, vectors=V)


def resonance_margin(natural_hz, excitation_hz: float) -> dict:
    """Relative distance |f_n - f| / f of the nearest natural frequency to the excitation."""
    rel = np.abs(np.asarray(natural_hz) - excitation_hz) / excitation_hz
    k = int(np.argmin(rel))
    return {"nearest_mode_hz": float(natural_hz[k]), "relative": float(rel[k])}
