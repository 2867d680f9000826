"""Leaf-spring stiffness from the beam, bending stress and a Goodman safety factor (issue 12, section 3).

Each leaf is an Euler-Bernoulli beam of length L, width b (along z_sp) and thickness h (along y_sp,
the soft direction that carries the excitation). A deflection delta of one end across the beam,
the other clamped, gives (Roark's Formulas for Stress and Strain, table 8.1, cases 1a and 1e):

* fixed-guided (both ends clamped, one sliding): k = 12 E I / L^3, M_max = 6 E I delta / L^2;
* cantilever (one end free):                     k =  3 E I / L^3, M_max = 3 E I delta / L^2;

so the surface stress M_max (t/2) / I = kappa E t delta / L^2 with kappa = 3 or 3/2 and t the
thickness in the bending direction. With I = b h^3 / 12 (bending along y_sp) the beam's k is the model's
ky, with I = h b^3 / 12 (along z_sp) its kz. At a corner both bendings add:
sigma = kappa E (h delta_y +- b delta_z) / L^2. Goodman: 1/n = sigma_a / sigma_e + sigma_m / sigma_u.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.parameters import Parameters
from ..model.supports import LEAF_SPRINGS
from .foundation import FoundationForces

#: End conditions: (stiffness factor c in k = c E I / L^3, stress factor kappa in sigma = kappa E t delta / L^2).
END_CONDITIONS = {"fixed-guided": (12.0, 3.0), "cantilever": (3.0, 1.5)}


def beam_stiffness(E: float, I: float, L: float, ends: str) -> float:
    return END_CONDITIONS[ends][0] * E * I / L**3


def corner_stress_sq(dy_re, dy_im, dz_re, dz_im, h: float, b: float, E: float, L: float, ends: str) -> tuple:
    """Squared stress amplitudes (Pa^2) of the two corner pairs, sigma = kappa E (h delta_y +- b delta_z) / L^2,
    for the complex deflection amplitudes delta = re + i im along y_sp and z_sp.

    Arithmetic only, so the same lines serve numpy arrays and CasADi expressions (the NLP's
    ``spring_stress`` limit, :mod:`vsopt.optimize.springs`): squared, hence smooth where a modulus is not.
    """
    c = (END_CONDITIONS[ends][1] * E / L**2) ** 2
    plus = c * ((h * dy_re + b * dz_re) ** 2 + (h * dy_im + b * dz_im) ** 2)
    minus = c * ((h * dy_re - b * dz_re) ** 2 + (h * dy_im - b * dz_im) ** 2)
    return plus, minus


def corner_stress_amplitude(dy, dz, h: float, b: float, E: float, L: float, ends: str):
    """Largest |sigma| over the four corners for deflections along y_sp and z_sp (complex or real arrays)."""
    dy, dz = np.asarray(dy), np.asarray(dz)
    return np.sqrt(np.maximum(*corner_stress_sq(dy.real, dy.imag, dz.real, dz.imag, h, b, E, L, ends)))


def goodman(sigma_a: float, sigma_m: float, endurance: float, ultimate: float) -> float:
    """Goodman safety factor n: 1/n = sigma_a / sigma_e + sigma_m / sigma_u."""
    return 1.0 / (sigma_a / endurance + sigma_m / ultimate)


def goodman_allowed_amplitude(safety: float, sigma_m: float, endurance: float, ultimate: float) -> float:
    """The stress amplitude at which the Goodman factor equals ``safety``: sigma_e (1/n - sigma_m / sigma_u), Pa.

    Zero or negative when the mean stress alone leaves less than ``safety``.
    """
    return endurance * (1.0 / safety - sigma_m / ultimate)


@dataclass(frozen=True)
class SpringReport:
    stiffness: dict
    stress_amplitude: float  # Pa, operating point (harmonic)
    goodman_safety: float
    peak_stress: float | None  # Pa, over the transient
    peak_static_safety: float | None
    settings: dict

    def as_dict(self) -> dict:
        out = {
            "stiffness_check": self.stiffness,
            "stress_amplitude_Pa": self.stress_amplitude,
            "mean_stress_Pa": self.settings["mean_stress"],
            "goodman_safety_factor": self.goodman_safety,
            "method": "beam closed forms on the harmonic deflections (Roark table 8.1)",
            "geometry": self.settings,
        }
        if self.peak_stress is not None:
            out["peak_stress_transient_Pa"] = self.peak_stress
            out["peak_stress_ratio"] = self.peak_stress / self.stress_amplitude if self.stress_amplitude > 0 else None
            out["static_safety_at_transient_peak"] = self.peak_static_safety
        return out


def spring_report(springs, params: Parameters, forces: FoundationForces, transient=None) -> SpringReport:
    """Stiffness checks, operating stress and Goodman factor, and the transient's peak stress."""
    L, b, h, E, ends = springs.length, springs.width, springs.thickness, springs.youngs_modulus, springs.ends
    checks = {}
    for name, I, configured in (("ky", b * h**3 / 12, params.ky), ("kz", h * b**3 / 12, params.kz)):
        k = beam_stiffness(E, I, L, ends)
        rel = abs(k / configured - 1) if configured > 0 else float("inf")
        checks[name] = {
            "configured_N_m": configured,
            "beam_N_m": k,
            "relative_difference": rel,
            "agrees": bool(rel <= springs.stiffness_rtol),
        }
    leaves = range(len(LEAF_SPRINGS))
    sa = max(
        float(corner_stress_amplitude(forces.deflection[1, j], forces.deflection[2, j], h, b, E, L, ends))
        for j in leaves
    )
    n = goodman(sa, springs.mean_stress, springs.endurance_limit, springs.ultimate_strength) if sa > 0 else float("inf")
    peak = static = None
    if transient is not None:
        d = transient.deflection  # (n, 3, 5)
        peak = float(corner_stress_amplitude(d[:, 1, :4], d[:, 2, :4], h, b, E, L, ends).max())
        static = springs.ultimate_strength / (springs.mean_stress + peak)
    return SpringReport(
        stiffness=checks,
        stress_amplitude=sa,
        goodman_safety=n,
        peak_stress=peak,
        peak_static_safety=static,
        settings=springs.model_dump(),
    )
