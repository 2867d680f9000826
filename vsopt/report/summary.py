"""The `summary.json` content of an analysis run."""

from __future__ import annotations

import platform

import casadi
import numpy as np

from .. import __version__
from ..analysis.pipeline import AnalysisResult
from ..model.parameters import PARAMETER_UNITS


def meta(config_hash: str, source: str) -> dict:
    return {
        "vsopt": __version__,
        "casadi": casadi.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "config_hash": config_hash,
        "config": source,
    }


def analysis_summary(r: AnalysisResult) -> dict:
    """Every number the report shows, SI units (m, rad, Hz, s)."""
    p = r.params
    harm_amp = r.harmonic.amplitude_dict()
    out = {
        "name": r.loaded.name,
        "model": r.loaded.config.model.model_dump(),
        "parameters": p.as_dict(),
        "parameter_units": dict(PARAMETER_UNITS),
        "coupling_point": dict(zip(("x5", "y5", "z5"), p.coupling_point)),
        "excitation": {
            "force_amplitude_N": p.force_amplitude,
            "frequency_hz": p.omega / (2 * np.pi),
            "direction": [float(np.sin(p.beta)), float(np.cos(p.beta)), 0.0],
        },
        "natural_frequencies_hz": r.modal.natural_frequencies_hz,
        "damped_frequencies_hz": r.modal.damped_frequencies_hz,
        "damping_ratios": r.modal.damping_ratios,
        "modes": [m.as_dict() for m in r.modal.modes],
        "resonance_margin": resonance_margin(r.modal.natural_frequencies_hz, p.omega / (2 * np.pi)),
        "steady_amplitude_harmonic": harm_amp,
        "sieve_harmonic": r.sieve_harmonic.as_dict(),
    }
    if r.free_spectrum is not None:
        out["spectrum_peaks_hz"] = {
            "free": r.free_spectrum.all_peaks_hz(),
            "forced": r.forced_spectrum.all_peaks_hz() if r.forced_spectrum is not None else [],
            "free_by_coordinate": {c: [f for f, _ in pk] for c, pk in r.free_spectrum.peaks.items()},
        }
        out["free_peaks_vs_modal"] = r.free_peaks_vs_modal
    if r.steady_amplitude is not None:
        out["steady_amplitude"] = r.steady_amplitude
        out["sieve"] = r.sieve.as_dict()
        out["harmonic_vs_simulation"] = {
            "steady_amplitude_rel_diff": {
                k: abs(r.steady_amplitude[k] - v) / v if v > 0 else None for k, v in harm_amp.items()
            },
            "sieve_along_mean_rel_diff": abs(r.sieve.aggregates["along_mean"] / r.sieve_harmonic.aggregates["along_mean"] - 1),
        }
    else:
        out["steady_amplitude"] = harm_amp
        out["sieve"] = r.sieve_harmonic.as_dict()
    if r.material is not None:
        out["process"] = r.material.as_dict()
    out["meta"] = meta(r.loaded.hash, r.loaded.source)
    return out


def resonance_margin(natural_hz, excitation_hz: float) -> dict:
    """Relative distance |f_n - f| / f of the nearest natural frequency to the excitation."""
    rel = np.abs(np.asarray(natural_hz) - excitation_hz) / excitation_hz
    k = int(np.argmin(rel))
    return {"nearest_mode_hz": float(natural_hz[k]), "relative": float(rel[k])}
