"""The analysis pipeline of `vsopt run`: modal, free, forced, spectra, harmonic, sieve, FRF."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from ..config.loader import LoadedConfig
from ..model.parameters import COORDINATES, Parameters
from ..model.separator import NQ, NX, ModelVariant, SeparatorModel
from .harmonic import FrequencyResponse, HarmonicResponse, build_harmonic_function, frequency_response, harmonic_response
from .material.run import MaterialResult, run_material
from .modal import ModalResult, modal_analysis
from .sieve import SieveMetrics, sieve_from_harmonic, sieve_from_timeseries, surface_points
from .simulate import IntegratorSettings, Simulator, TimeSeries
from .spectrum import amplitude_spectrum, find_peaks, harmonic_fit

Progress = Callable[[str], None]

#: A mode counts as excited by a free-vibration start when its modal
#: displacement is at least this fraction of the largest one.
EXCITED_SHARE = 1e-4

#: Spectral peaks of a coordinate are kept only where its spectrum reaches this
#: fraction of the largest one (rotations scaled by the spring spacing to metres);
#: below it lies integration noise, not motion.
SIGNIFICANT = 1e-6


@dataclass(frozen=True)
class Spectrum:
    """Single-sided amplitude spectra of the six coordinates and their peaks."""

    frequency_hz: np.ndarray
    amplitude: np.ndarray  # (m, 6)
    peaks: dict  # coordinate -> [(f, amplitude)]

    def all_peaks_hz(self) -> list[float]:
        return sorted({round(f, 4) for pk in self.peaks.values() for f, _ in pk})


def spectrum_of(ts: TimeSeries, length: float, rel_height: float = 0.01) -> Spectrum:
    """Spectra of all six coordinates; ``length`` (m) turns rotations into displacements for the noise floor."""
    f, P = amplitude_spectrum(ts.t, ts.q)
    scale = np.array([1, 1, 1, length, length, length])
    top = np.max(P[1:] * scale)
    peaks = {
        c: find_peaks(f, P[:, i], rel_height) if np.max(P[1:, i]) * scale[i] >= SIGNIFICANT * top else []
        for i, c in enumerate(COORDINATES)
    }
    return Spectrum(frequency_hz=f, amplitude=P, peaks=peaks)


def excited_modes(modal: ModalResult, x0: np.ndarray) -> np.ndarray:
    """Which undamped modes a free-vibration start excites (bool, ascending frequency)."""
    eta = modal.modal_displacements(x0)
    return eta >= EXCITED_SHARE * eta.max() if eta.max() > 0 else np.zeros(len(eta), bool)


def match_peaks(modal: ModalResult, spectrum: Spectrum, excited: np.ndarray) -> list[dict]:
    """Set each excited mode beside the nearest spectral peak of its dominant coordinates."""
    rows = []
    for mode, exc in zip(modal.modes, excited):
        row = {"mode_hz": mode.frequency_hz, "damped_hz": mode.damped_frequency_hz, "excited": bool(exc)}
        cands = [(f, c) for c in mode.dominant for f, _ in spectrum.peaks[c]]
        if exc and cands:
            f, c = min(cands, key=lambda fc: abs(fc[0] - mode.damped_frequency_hz))
            row.update(peak_hz=f, coordinate=c, difference_hz=f - mode.damped_frequency_hz)
        rows.append(row)
    return rows


@dataclass(frozen=True)
class AnalysisResult:
    """Everything `vsopt run` computes for one config; see :mod:`vsopt.report` for output."""

    loaded: LoadedConfig
    params: Parameters
    modal: ModalResult
    harmonic: HarmonicResponse
    sieve_harmonic: SieveMetrics
    frf: FrequencyResponse
    free: Optional[TimeSeries] = None
    free_spectrum: Optional[Spectrum] = None
    free_peaks_vs_modal: Optional[list] = None
    forced: Optional[TimeSeries] = None
    forced_spectrum: Optional[Spectrum] = None
    steady_amplitude: Optional[dict] = None
    sieve: Optional[SieveMetrics] = None
    material: Optional[MaterialResult] = None


def model_variant(loaded: LoadedConfig) -> ModelVariant:
    m = loaded.config.model
    return ModelVariant(kinematics=m.kinematics, spring_frame=m.spring_frame)


def build_model(loaded: LoadedConfig) -> SeparatorModel:
    return SeparatorModel.build(model_variant(loaded))


def integrator_settings(loaded: LoadedConfig) -> IntegratorSettings:
    s = loaded.config.simulation
    return IntegratorSettings(
        plugin=s.integrator, abstol=s.abstol, reltol=s.reltol, max_num_steps=s.max_num_steps, max_angle=s.max_angle,
        multistep=s.multistep,
    )


def steady_amplitudes(steady: TimeSeries, omega: float) -> dict[str, float]:
    """First-harmonic amplitude of each coordinate over a steady window (m, rad)."""
    fit = harmonic_fit(steady.t, steady.q, omega)
    amp = np.hypot(fit["a"][0], fit["b"][0])
    return dict(zip(COORDINATES, map(float, amp)))


def stage_count(config) -> int:
    """How many progress messages :func:`run_analysis` sends for ``config``."""
    return 3 + (config.free is not None) + (config.forced is not None) + (config.process is not None)


def run_analysis(loaded: LoadedConfig, progress: Progress | None = None, model: SeparatorModel | None = None) -> AnalysisResult:
    """Run every analysis the config asks for.

    Examples
    --------
    >>> from vsopt.config import load_config
    >>> result = run_analysis(load_config("configs/baseline.yaml"))  # doctest: +SKIP
    >>> round(result.steady_amplitude["y"] * 1e3, 2)  # doctest: +SKIP
    1.3
    """
    step = progress or (lambda _msg: None)
    cfg = loaded.config
    params = loaded.parameters()
    step("building the CasADi model")
    model = model if model is not None else build_model(loaded)
    harmonic_fn = build_harmonic_function(model)
    points = surface_points(params, cfg.sieve.grid, cfg.sieve.points)

    step("modal analysis")
    modal = modal_analysis(model, params)
    harm = harmonic_response(harmonic_fn, params)
    sieve_h = sieve_from_harmonic(model, harm, params, points)
    step("frequency response")
    fr = cfg.frequency_response
    frf = frequency_response(harmonic_fn, params, fr.f_min, fr.f_max, fr.points)

    length = max(params.y1, params.z1)
    sim = Simulator(model, integrator_settings(loaded))
    dt = cfg.simulation.output_step
    out: dict = {}
    if cfg.free is not None:
        step("free vibration")
        x0 = np.zeros(NX)
        for k, v in cfg.free.initial.items():
            x0[COORDINATES.index(k)] = v
        for k, v in cfg.free.initial_velocity.items():
            x0[NQ + COORDINATES.index(k)] = v
        free = sim.run(params.replace(e=0.0), cfg.free.duration, dt, x0)
        spec = spectrum_of(free, length)
        out.update(free=free, free_spectrum=spec,
                   free_peaks_vs_modal=match_peaks(modal, spec, excited_modes(modal, x0)))
    if cfg.forced is not None:
        step("forced vibration")
        forced = sim.run(params, cfg.forced.duration, dt)
        steady = forced.last(cfg.forced.duration - cfg.forced.settle)
        out.update(
            forced=forced,
            forced_spectrum=spectrum_of(forced, length),
            steady_amplitude=steady_amplitudes(steady, params.omega),
            sieve=sieve_from_timeseries(model, steady, params, points),
        )
    if cfg.process is not None:
        step("material on the sieve")
        origin = np.zeros((1, 3))
        if cfg.forced is not None:
            centre, motion, source = sieve_from_timeseries(model, steady, params, origin), out["sieve"], "simulation"
        else:
            centre, motion, source = sieve_from_harmonic(model, harm, params, origin), sieve_h, "harmonic"
        out["material"] = run_material(cfg.process, model, params, points, motion.a, motion.b,
                                       (centre.a[0], centre.b[0]), source)
    return AnalysisResult(loaded=loaded, params=params, modal=modal, harmonic=harm, sieve_harmonic=sieve_h, frf=frf, **out)
