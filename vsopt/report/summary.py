"""The `summary.json` content of an analysis run.

The summary is assembled from sections (:data:`SECTIONS`): each is a function of the
:class:`~vsopt.analysis.pipeline.AnalysisResult` that returns ``{key: (value, method)}``;
``method`` (a key of :data:`~vsopt.analysis.pipeline.METHODS`, a {field: key} map for a
block that mixes methods, or None for inputs) lands
in the summary's ``methods`` table, so every number says what produced it. A new
quantity is one more section.
"""

from __future__ import annotations

import platform
from collections.abc import Callable

import casadi
import numpy as np

from .. import __version__
from ..analysis.foundation import foundation_summary
from ..analysis.modal import resonance_margin
from ..analysis.pipeline import METHODS, AnalysisResult
from ..model.parameters import PARAMETER_UNITS
from ..reference import reference_applies
from .units import units_block

#: A method label: one key of METHODS, or {field: key} for a block whose fields come from several.
Method = str | dict[str, str] | None
Section = Callable[[AnalysisResult], dict[str, tuple[object, Method]]]


def meta(config_hash: str, source: str) -> dict:
    return {
        "vsopt": __version__,
        "casadi": casadi.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "config_hash": config_hash,
        "config": source,
    }


def _inputs(r: AnalysisResult) -> dict:
    p = r.params
    return {
        "name": (r.loaded.name, None),
        "model": (r.loaded.config.model.model_dump(), None),
        "parameters": (p.as_dict(), None),
        "parameter_units": (dict(PARAMETER_UNITS), None),
        "coupling_point": (dict(zip(("x5", "y5", "z5"), p.coupling_point)), None),
        "excitation": (
            {
                "force_amplitude_N": p.force_amplitude,
                "frequency_hz": p.omega / (2 * np.pi),
                "direction": [float(np.sin(p.beta)), float(np.cos(p.beta)), 0.0],
            },
            None,
        ),
        "reference_applies": (reference_applies(p.as_dict()), None),
        # the time integrator's settings: its tolerances are the precision of every simulated number
        "simulation": (r.loaded.config.simulation.model_dump(), None),
    }


def _modal(r: AnalysisResult) -> dict:
    m = r.modal
    return {
        "natural_frequencies_hz": (m.natural_frequencies_hz, "modal"),
        "damped_frequencies_hz": (m.damped_frequencies_hz, "modal"),
        "damping_ratios": (m.damping_ratios, "modal"),
        "modes": ([mode.as_dict() for mode in m.modes], "modal"),
        "resonance_margin": (resonance_margin(m.natural_frequencies_hz, r.params.omega / (2 * np.pi)), "modal"),
    }


def _steady(r: AnalysisResult) -> dict:
    harm_amp = r.harmonic.amplitude_dict()
    amp, sieve = r.steady()
    out = {
        "steady_amplitude_harmonic": (harm_amp, "harmonic"),
        "sieve_harmonic": (r.sieve_harmonic.as_dict(), "harmonic"),
        "steady_amplitude": (amp, r.steady_method),
        "sieve": (sieve.as_dict(), r.steady_method),
        "dominant_coordinates": (r.dominant_coordinates(), r.steady_method),
    }
    diff = r.harmonic_vs_simulation()
    if diff is not None:
        out["harmonic_vs_simulation"] = (diff, "simulated")
    return out


def _spectra(r: AnalysisResult) -> dict:
    out = {}
    if r.free_spectrum is not None or r.forced_spectrum is not None:
        out["spectrum_peaks_hz"] = (
            {
                "free": r.free_spectrum.all_peaks_hz() if r.free_spectrum is not None else [],
                "forced": r.forced_spectrum.all_peaks_hz() if r.forced_spectrum is not None else [],
                "free_by_coordinate": {c: [f for f, _ in pk] for c, pk in r.free_spectrum.peaks.items()}
                if r.free_spectrum is not None
                else {},
            },
            "fft",
        )
        out["spectrum_windows"] = (
            {
                name: {"window": s.window, "resolution_hz": s.resolution_hz, "record": s.record}
                for name, s in (("free", r.free_spectrum), ("forced", r.forced_spectrum))
                if s is not None
            },
            None,
        )
    if r.free_peaks_vs_modal is not None:
        out["free_peaks_vs_modal"] = (
            r.free_peaks_vs_modal,
            {
                "mode_hz": "modal",
                "damped_hz": "modal",
                "damping_ratio": "modal",
                "excited": "modal",
                "peak_hz": "fft",
                "coordinate": "fft",
                "difference_hz": "fft",
                "pencil_hz": "matrix pencil",
                "pencil_damping_ratio": "matrix pencil",
                "pencil_difference_hz": "matrix pencil",
            },
        )
        out["free_decay_modes"] = (r.free_decay, "matrix pencil")
    line = r.drive_line()
    if line is not None:
        out["spectrum_drive_amplitude"] = (line, "fft")
    return out


def _machine_life(r: AnalysisResult) -> dict:
    out = {}
    if r.foundation is not None:
        block = foundation_summary(r.foundation, r.modal.natural_frequencies_hz, r.foundation_simulated)
        by_key = {"cross_check": "simulated", "isolation_ratio": "modal", "isolation_ratio_min": "modal"}
        out["foundation"] = (block, {k: by_key.get(k, "harmonic") for k in block if k != "isolation_target"})
    if r.transient is not None:
        out["transient"] = (r.transient.as_dict(r.loaded.config.transient.duration), "simulated")
    if r.springs is not None:
        block = r.springs.as_dict()
        by_key = {
            "stiffness_check": "closed form",
            "peak_stress_transient_Pa": "simulated",
            "peak_stress_ratio": "simulated",
            "static_safety_at_transient_peak": "simulated",
        }
        out["springs"] = (block, {k: by_key.get(k, "harmonic") for k in block if k != "geometry"})
    return out


def _process(r: AnalysisResult) -> dict:
    if r.material is None:
        return {}
    block = r.material.as_dict()
    steady = r.steady_method  # stroke, machine factor and throw index come from the steady motion
    by_key = {
        "transport_velocity": "particle simulation",
        "regime": "particle simulation",
        "regime_counts": "particle simulation",
        "all_periodic": "particle simulation",
        "per_point": "particle simulation",
        "throw_solution_vs_simulation": "throw solution",
        "bed": "throw solution",
    }
    return {
        "process": (
            block,
            {k: by_key.get(k, steady) for k in block if k not in ("deck", "motion", "method", "settings")},
        )
    }


#: The summary's sections, in order.
SECTIONS: tuple[Section, ...] = (_inputs, _modal, _steady, _spectra, _machine_life, _process)


def analysis_summary(r: AnalysisResult) -> dict:
    """Every number the report shows, SI units (m, rad, Hz, s), each labelled with its method in ``methods``
    and its unit in ``units`` (dotted path -> SI unit)."""
    out: dict = {}
    methods: dict[str, str | dict[str, str]] = {}
    for section in SECTIONS:
        for key, (value, method) in section(r).items():
            out[key] = value
            if method is not None:
                methods[key] = method
    out["units"] = units_block(out)
    out["methods"] = methods
    used = {m for v in methods.values() for m in (v.values() if isinstance(v, dict) else [v])}
    out["method_descriptions"] = {m: METHODS[m] for m in sorted(used)}
    out["warnings"] = list(r.warnings)
    out["meta"] = meta(r.loaded.hash, r.loaded.source)
    return out
