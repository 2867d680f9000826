"""Harmonic (frequency-domain) steady state of the linearized model.

For the force f sin(omega t) = Re(-i f e^{i omega t}) the steady response is
q(t) = Re(X e^{i omega t}) = Xr cos(omega t) - Xi sin(omega t) with

    (K - omega^2 M + i omega C) X = -i f,

solved in real form as one CasADi Function of the parameters, so that the
optimizer, the sensitivities and the reports use the same expression.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.parameters import COORDINATES, PARAMETER_INDEX, Parameters
from ..model.separator import NQ, SeparatorModel


def harmonic_expressions(model: SeparatorModel, p):
    """Symbolic (Xr, Xi) of the steady response for the parameter column ``p``."""
    M, C, K, f = model.linear(p)
    w = p[PARAMETER_INDEX["omega"]]
    A = K - w**2 * M
    B = w * C
    lhs = ca.vertcat(ca.horzcat(A, -B), ca.horzcat(B, A))
    rhs = ca.vertcat(ca.SX.zeros(NQ, 1) if isinstance(p, ca.SX) else ca.MX.zeros(NQ, 1), -f)
    X = ca.solve(lhs, rhs)
    return X[:NQ], X[NQ:]


def harmonic_residual(model: SeparatorModel, p, Xr, Xi, speed=None, linear=None):
    """The 12 real equations (K - W^2 M + i W C) X + i f (W / omega)^2 = 0 of the steady response at the
    speed ``W`` (default the drive omega, where the force is f), for given amplitudes (Xr, Xi), divided
    by the exciting force m_d e omega^2 (order one for amplitudes of order m_d e / M).

    Bilinear in the parameters' matrices and X: an NLP that carries X as unknowns with these equations
    has a sparse, cheap exact Hessian, where the closed-form solve (:func:`harmonic_expressions`) at every
    iterate made it dense (configs/optimize.yaml's harmonic NLP: 18.7 MB of generated C, beyond what the cache
    compiles, against 7.1 MB with the unknowns, compiled in the background in about two minutes: issue 15).
    """
    M, C, K, f = model.linear(p) if linear is None else linear  # ``linear``: (M, C, K, f) already built from p
    w = p[PARAMETER_INDEX["omega"]]
    W = w if speed is None else speed
    A, B = K - W**2 * M, W * C
    fk = f if speed is None else f * (W / w) ** 2
    F = p[PARAMETER_INDEX["m_d"]] * p[PARAMETER_INDEX["e"]] * w**2
    return ca.vertcat(A @ Xr - B @ Xi, B @ Xr + A @ Xi + fk) / F


def amplitude_reference(p):
    """m_d e / M: the amplitude of O1 far above every resonance, the scale of the harmonic unknowns."""
    return p[PARAMETER_INDEX["m_d"]] * p[PARAMETER_INDEX["e"]] / p[PARAMETER_INDEX["M"]]


def build_harmonic_function(model: SeparatorModel) -> ca.Function:
    """``harmonic(p) -> (Xr, Xi)``: complex amplitude of q for force amplitude F sin(omega t)."""
    p = ca.SX.sym("p", model.linear.size1_in(0))
    Xr, Xi = harmonic_expressions(model, p)
    return ca.Function("harmonic", [p], [Xr, Xi], ["p"], ["Xr", "Xi"])


@dataclass(frozen=True)
class HarmonicResponse:
    """Complex amplitudes X (6,) of q at one excitation frequency."""

    omega: float
    X: np.ndarray

    @property
    def amplitude(self) -> np.ndarray:
        return np.abs(self.X)

    def amplitude_dict(self) -> dict[str, float]:
        return dict(zip(COORDINATES, map(float, self.amplitude)))

    def states(self, t: np.ndarray) -> np.ndarray:
        """x = [q; dq] (n, 12) of the steady response at times t."""
        e = np.exp(1j * self.omega * np.asarray(t))[:, None] * self.X[None, :]
        return np.hstack([np.real(e), np.real(1j * self.omega * e)])


def harmonic_response(harmonic: ca.Function, params: Parameters) -> HarmonicResponse:
    Xr, Xi = harmonic(params.vector())
    return HarmonicResponse(params.omega, np.array(Xr).ravel() + 1j * np.array(Xi).ravel())


@dataclass(frozen=True)
class FrequencyResponse:
    """Steady amplitude of each coordinate vs excitation frequency (unbalance drive, F = m_d e w^2)."""

    frequency_hz: np.ndarray
    amplitude: np.ndarray  # (n, 6), m and rad
    phase_lag_deg: np.ndarray | None = None  # (n, 6), how far each coordinate lags the force F sin(w t), deg

    def arrays(self) -> dict[str, np.ndarray]:
        out = {"frf_frequency_hz": self.frequency_hz, "frf_amplitude": self.amplitude}
        if self.phase_lag_deg is not None:
            out["frf_phase_lag_deg"] = self.phase_lag_deg
        return out


def phase_lag(X: np.ndarray) -> np.ndarray:
    """Phase lag (deg) of q = Re(X e^{i w t}) behind the force F sin(w t) = Re(-i F e^{i w t}), unwrapped along axis 0.

    A lightly damped oscillator lags by 0 well below resonance, 90 deg at it and 180 deg above:
    its X = -i F / (k - m w^2 + i c w), so i X / F has angle -atan2(c w, k - m w^2).
    """
    return np.degrees(np.unwrap(-np.angle(1j * X), axis=0))


def frequency_response(
    harmonic: ca.Function, params: Parameters, f_min: float, f_max: float, n: int
) -> FrequencyResponse:
    """Sweep omega over [f_min, f_max] Hz in one mapped CasADi evaluation."""
    f = np.linspace(f_min, f_max, n)
    P = np.repeat(params.vector()[:, None], n, axis=1)
    P[PARAMETER_INDEX["omega"], :] = 2 * np.pi * f
    Xr, Xi = harmonic.map(n)(P)
    X = (np.array(Xr) + 1j * np.array(Xi)).T
    return FrequencyResponse(frequency_hz=f, amplitude=np.abs(X), phase_lag_deg=phase_lag(X))
