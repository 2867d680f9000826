"""The analysis pipeline of `vsopt run`: modal, free, forced, spectra, harmonic, sieve, FRF."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..config.loader import LoadedConfig
from ..config.schema import Limits
from ..model.parameters import COORDINATES, Parameters
from ..model.separator import NQ, NX, ModelVariant, SeparatorModel
from .display import analysis_rows, rows_html, rows_text
from .foundation import FoundationForces, foundation_from_timeseries, foundation_harmonic
from .harmonic import (
    FrequencyResponse,
    HarmonicResponse,
    build_harmonic_function,
    frequency_response,
    harmonic_response,
)
from .modal import ModalResult, modal_analysis
from .sieve import SieveMetrics, sieve_from_harmonic, sieve_from_timeseries, surface_points
from .simulate import IntegratorSettings, Simulator, TimeSeries
from .spectrum import amplitude_spectrum, find_peaks, harmonic_fit, hermite_resample, matrix_pencil
from .springs import SpringReport, spring_report
from .transient import TransientReport, run_transient
from .validity import resonance_warnings, small_angle_warnings

if TYPE_CHECKING:  # the material model (scipy.integrate, scipy.optimize) is imported only by a run with process:
    from .material.run import MaterialResult

Progress = Callable[[str], None]

#: What produced a number, the vocabulary of every report (summary.json ``methods``).
METHODS = {
    "modal": "eigen-analysis of the model linearized at the static equilibrium",
    "harmonic": "harmonic solution of the linearized model",
    "simulated": "time simulation of the nonlinear model",
    "periodic": "periodic orbit of the nonlinear model",
    "fft": "amplitude spectrum (FFT) of the simulated motion",
    "matrix pencil": "matrix-pencil fit of damped sinusoids to the simulated free decay",
    "closed form": "beam formulas on the configured leaf-spring geometry",
    "throw solution": "the material's steady throw (lift-off, flight under gravity, landing; no slip in contact)",
    "particle simulation": "event-driven simulation of one particle on the deck (stick, Coulomb slide, flight, impact)",
}

#: A mode counts as excited by a free-vibration start when its modal
#: displacement is at least this fraction of the largest one.
EXCITED_SHARE = 1e-4

#: Spectral peaks of a coordinate are kept only where its spectrum reaches this
#: fraction of the largest one (rotations scaled by the spring spacing to metres);
#: below it lies integration noise, not motion.
SIGNIFICANT = 1e-6

#: A spectral peak must stand out of its surroundings by this fraction of the
#: coordinate's largest amplitude (its prominence), or it is a ripple, not a peak.
PEAK_PROMINENCE = 0.01

#: Fewest samples a drive period for resampling the steady motion to whole periods:
#: quintic Hermite interpolation errs by at most (pi / n)^6 / 720 of an amplitude,
#: 4.5e-7 at n = 12, below the 1e-6 the drive's spectral line is read to.
MIN_SAMPLES_PER_PERIOD = 12

#: The matrix-pencil fit of a free decay: at least this many samples a period of the
#: highest natural frequency (decimation below that would alias), at most this many
#: samples (the decay's start holds the most signal), and the singular-value floor
#: that separates modes from integration noise (relative; integration tolerance 1e-8).
PENCIL_SAMPLES_PER_PERIOD = 4
PENCIL_MAX_SAMPLES = 300
PENCIL_REL_TOL = 1e-5


@dataclass(frozen=True)
class Spectrum:
    """Single-sided amplitude spectra of the six coordinates, their peaks and how they were taken."""

    frequency_hz: np.ndarray
    amplitude: np.ndarray  # (m, 6)
    peaks: dict  # coordinate -> [(f, amplitude)]
    window: str = "rectangular"
    record: str = ""  # which samples, e.g. "66 whole drive periods, 6.04-10 s"

    @property
    def resolution_hz(self) -> float:
        return float(self.frequency_hz[1] - self.frequency_hz[0])

    def all_peaks_hz(self) -> list[float]:
        return sorted({round(f, 4) for pk in self.peaks.values() for f, _ in pk})

    def line_at(self, frequency_hz: float) -> dict[str, float]:
        """Each coordinate's amplitude at the bin nearest ``frequency_hz`` (m, rad); NaN beyond the spectrum."""
        k = int(round(frequency_hz / self.resolution_hz))
        row = self.amplitude[k] if k < len(self.frequency_hz) else np.full(len(COORDINATES), np.nan)
        return dict(zip(COORDINATES, map(float, row)))

    def description(self, sep: str = "; ") -> str:
        """Which samples, which window, which resolution."""
        return f"{self.record}{sep}{self.window} window, resolution {self.resolution_hz:.4g} Hz"


def spectrum_of(
    ts: TimeSeries,
    length: float,
    window: str = "rectangular",
    record: str | None = None,
    rel_prominence: float = PEAK_PROMINENCE,
) -> Spectrum:
    """Spectra of all six coordinates; ``length`` (m) turns rotations into displacements for the noise floor."""
    f, P = amplitude_spectrum(ts.t, ts.q, window)
    scale = np.array([1, 1, 1, length, length, length])
    top = np.max(P[1:] * scale)
    peaks = {
        c: find_peaks(f, P[:, i], rel_prominence) if np.max(P[1:, i]) * scale[i] >= SIGNIFICANT * top else []
        for i, c in enumerate(COORDINATES)
    }
    if record is None:
        record = f"whole record {ts.t[0]:.4g}-{ts.t[-1]:.4g} s, {len(ts.t)} samples"
    return Spectrum(frequency_hz=f, amplitude=P, peaks=peaks, window=window, record=record)


def steady_spectrum(steady: TimeSeries, omega: float, length: float) -> Spectrum:
    """Spectrum of the steady motion over whole periods of the drive, so that the drive sits on a bin.

    The window is the last whole number of drive periods of ``steady``, resampled to
    ``ceil(T / dt)`` samples a period by quintic Hermite interpolation of (q, dq, ddq)
    (the samples themselves when a period is a whole number of steps); its spectrum
    (rectangular window) reads a line of the drive and its harmonics without scalloping.
    Where whole periods are impossible (under one period, under
    :data:`MIN_SAMPLES_PER_PERIOD` samples a period, no accelerations) the whole
    window is taken with a flat-top window instead.
    """
    period = 2 * np.pi / omega
    dt = float(np.mean(np.diff(steady.t)))
    span = steady.t[-1] - steady.t[0]
    periods = int(np.floor(span / period * (1 + 1e-12)))
    per_period = int(np.ceil(period / dt * (1 - 1e-12)))
    if periods >= 1 and period / dt >= MIN_SAMPLES_PER_PERIOD and np.isfinite(steady.ddq).all():
        t_new = steady.t[-1] - periods * period + np.arange(periods * per_period) * (period / per_period)
        q = hermite_resample(steady.t, steady.q, steady.dq, steady.ddq, t_new)
        nan = np.full_like(q, np.nan)
        record = (
            f"{periods} whole drive periods, {t_new[0]:.4g}-{steady.t[-1]:.4g} s, "
            f"{per_period} samples a period (quintic Hermite resampling of q, dq, ddq)"
        )
        return spectrum_of(TimeSeries(t_new, q, nan, nan), length, "rectangular", record)
    if periods < 1:
        why = "under one drive period"
    elif period / dt < MIN_SAMPLES_PER_PERIOD:
        why = f"{period / dt:.3g} samples a drive period (< {MIN_SAMPLES_PER_PERIOD})"
    else:
        why = "no accelerations to resample with"
    record = f"steady window {steady.t[0]:.4g}-{steady.t[-1]:.4g} s ({why}: whole periods impossible)"
    return spectrum_of(steady, length, "flat-top", record)


def decay_signals(ts: TimeSeries, length: float) -> np.ndarray:
    """The free decay's coordinates above the noise floor, rotations times ``length``, each scaled to unit RMS."""
    Y = ts.q * np.array([1, 1, 1, length, length, length])
    size = np.abs(Y).max(axis=0)
    Y = Y[:, size >= SIGNIFICANT * size.max()] if size.max() > 0 else Y[:, :0]
    return Y / np.sqrt(np.mean(Y**2, axis=0))


def free_decay_modes(ts: TimeSeries, length: float, highest_hz: float) -> list[dict]:
    """Damped frequencies and damping ratios of a free decay by the matrix pencil (all coordinates at once)."""
    dt = float(np.mean(np.diff(ts.t)))
    step = max(1, int(np.floor(1.0 / (PENCIL_SAMPLES_PER_PERIOD * highest_hz * dt))))
    Y = decay_signals(ts, length)[::step][:PENCIL_MAX_SAMPLES]
    if Y.shape[1] == 0 or Y.shape[0] < 6:  # nothing moved, or too few samples for a pencil
        return []
    f, zeta = matrix_pencil(Y, step * dt, PENCIL_REL_TOL)
    return [{"frequency_hz": float(a), "damping_ratio": float(b)} for a, b in zip(f, zeta)]


def excited_modes(modal: ModalResult, x0: np.ndarray) -> np.ndarray:
    """Which undamped modes a free-vibration start excites (bool, ascending frequency)."""
    eta = modal.modal_displacements(x0)
    return eta >= EXCITED_SHARE * eta.max() if eta.max() > 0 else np.zeros(len(eta), bool)


def match_peaks(
    modal: ModalResult, spectrum: Spectrum, excited: np.ndarray, decay: list[dict] | None = None
) -> list[dict]:
    """Set each excited mode beside the nearest spectral peak of its dominant coordinates and the nearest
    damped mode of the free decay's matrix-pencil fit (``decay``, from :func:`free_decay_modes`)."""
    rows = []
    for mode, exc in zip(modal.modes, excited):
        row = {
            "mode_hz": mode.frequency_hz,
            "damped_hz": mode.damped_frequency_hz,
            "damping_ratio": mode.damping_ratio,
            "excited": bool(exc),
        }
        cands = [(f, c) for c in mode.dominant for f, _ in spectrum.peaks[c]]
        if exc and cands:
            f, c = min(cands, key=lambda fc: abs(fc[0] - mode.damped_frequency_hz))
            row.update(peak_hz=f, coordinate=c, difference_hz=f - mode.damped_frequency_hz)
        if exc and decay:
            d = min(decay, key=lambda m: abs(m["frequency_hz"] - mode.damped_frequency_hz))
            row.update(
                pencil_hz=d["frequency_hz"],
                pencil_damping_ratio=d["damping_ratio"],
                pencil_difference_hz=d["frequency_hz"] - mode.damped_frequency_hz,
            )
        rows.append(row)
    return rows


#: Coordinates whose steady motion (rotations times the spring spacing) is at least this
#: fraction of the largest are the run's dominant ones (the CLI's line, the report's prose).
DOMINANT_MOTION = 0.1


def motion_at_springs(amplitude: dict[str, float], params: Parameters) -> dict[str, float]:
    """Amplitudes as the displacement they cause at the spring attachments (rotations times max(y1, z1)), m."""
    length = max(params.y1, params.z1)
    return {c: amplitude[c] * (1.0 if i < 3 else length) for i, c in enumerate(COORDINATES)}


def dominant_coordinates(amplitude: dict[str, float], params: Parameters) -> list[str]:
    """Coordinates moving at least :data:`DOMINANT_MOTION` of the largest, largest first."""
    size = motion_at_springs(amplitude, params)
    top = max(size.values())
    return [c for c in sorted(size, key=size.get, reverse=True) if top > 0 and size[c] >= DOMINANT_MOTION * top]


@dataclass(frozen=True)
class AnalysisResult:
    """Everything `vsopt run` computes for one config; see :mod:`vsopt.report` for output.

    ``steady_amplitude`` and ``sieve`` are the simulated steady state (None without a
    ``forced:`` section); :attr:`steady_method` says which method the reported steady
    state comes from, and :meth:`steady` gives it.
    """

    loaded: LoadedConfig
    params: Parameters
    modal: ModalResult
    harmonic: HarmonicResponse
    sieve_harmonic: SieveMetrics
    frf: FrequencyResponse
    free: TimeSeries | None = None
    free_spectrum: Spectrum | None = None
    free_peaks_vs_modal: list | None = None
    free_decay: list | None = None  # matrix-pencil modes of the free decay
    forced: TimeSeries | None = None
    forced_spectrum: Spectrum | None = None
    steady_amplitude: dict | None = None
    sieve: SieveMetrics | None = None
    warnings: tuple[str, ...] = ()
    foundation: FoundationForces | None = None  # harmonic support forces at the operating point
    foundation_simulated: FoundationForces | None = None  # the same from the simulated steady state
    transient: TransientReport | None = None  # a transient: section's run
    springs: SpringReport | None = None  # a springs: section's stress and stiffness checks
    material: MaterialResult | None = None

    @property
    def steady_method(self) -> str:
        """ "simulated" with a forced simulation, else "harmonic" (see :data:`METHODS`)."""
        return "simulated" if self.steady_amplitude is not None else "harmonic"

    def steady(self) -> tuple[dict[str, float], SieveMetrics]:
        """The reported steady amplitudes and sieve metrics, from :attr:`steady_method`."""
        if self.steady_amplitude is not None:
            return self.steady_amplitude, self.sieve
        return self.harmonic.amplitude_dict(), self.sieve_harmonic

    def dominant_coordinates(self) -> list[str]:
        return dominant_coordinates(self.steady()[0], self.params)

    def __repr__(self) -> str:
        return rows_text(f"AnalysisResult of {self.loaded.name}", analysis_rows(self))

    def _repr_html_(self) -> str:
        return rows_html(f"AnalysisResult of {self.loaded.name}", analysis_rows(self))

    def harmonic_vs_simulation(self) -> dict | None:
        """Relative differences of the simulated steady state from the harmonic one (amplitudes of the
        coordinates that move, the sieve's mean along amplitude); None without a forced simulation."""
        if self.steady_amplitude is None:
            return None
        harm = self.harmonic.amplitude_dict()
        return {
            "steady_amplitude_rel_diff": {
                k: abs(self.steady_amplitude[k] - v) / v if v > 0 else None for k, v in harm.items()
            },
            "sieve_along_mean_rel_diff": abs(
                self.sieve.aggregates["along_mean"] / self.sieve_harmonic.aggregates["along_mean"] - 1
            ),
        }

    def drive_line(self) -> dict[str, float] | None:
        """The forced spectrum's line at the drive frequency (m, rad), None without a forced simulation."""
        if self.forced_spectrum is None:
            return None
        return self.forced_spectrum.line_at(self.params.omega / (2 * np.pi))


def model_variant(loaded: LoadedConfig) -> ModelVariant:
    m = loaded.config.model
    return ModelVariant(kinematics=m.kinematics, spring_frame=m.spring_frame)


def build_model(loaded: LoadedConfig) -> SeparatorModel:
    return SeparatorModel.build(model_variant(loaded))


def integrator_settings(loaded: LoadedConfig) -> IntegratorSettings:
    s = loaded.config.simulation
    return IntegratorSettings(
        plugin=s.integrator,
        abstol=s.abstol,
        reltol=s.reltol,
        max_num_steps=s.max_num_steps,
        max_angle=s.max_angle,
        multistep=s.multistep,
    )


def steady_amplitudes(steady: TimeSeries, omega: float) -> dict[str, float]:
    """First-harmonic amplitude of each coordinate over a steady window (m, rad)."""
    fit = harmonic_fit(steady.t, steady.q, omega)
    amp = np.hypot(fit["a"][0], fit["b"][0])
    return dict(zip(COORDINATES, map(float, amp)))


def frequency_margin(config) -> float:
    """The relative distance from the drive a natural frequency should keep: the optimizer's
    ``frequency_margin`` if the config sets one, else its default."""
    limits = config.optimize.limits if config.optimize is not None else Limits()
    margin = limits.frequency_margin
    return margin if margin is not None else Limits.model_fields["frequency_margin"].default


def stage_count(config) -> int:
    """How many progress messages :func:`run_analysis` sends for ``config``."""
    return (
        3
        + (config.free is not None)
        + (config.forced is not None)
        + (config.transient is not None)
        + (config.process is not None)
    )


def run_analysis(
    loaded: LoadedConfig, progress: Progress | None = None, model: SeparatorModel | None = None
) -> AnalysisResult:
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
    out: dict = {"foundation": foundation_harmonic(model, params)}
    step("frequency response")
    fr = cfg.frequency_response
    frf = frequency_response(harmonic_fn, params, fr.f_min, fr.f_max, fr.points)

    length = max(params.y1, params.z1)
    sim = Simulator(model, integrator_settings(loaded))
    dt = cfg.simulation.output_step
    angles: dict = {}
    if cfg.free is not None:
        step("free vibration")
        x0 = np.zeros(NX)
        for k, v in cfg.free.initial.items():
            x0[COORDINATES.index(k)] = v
        for k, v in cfg.free.initial_velocity.items():
            x0[NQ + COORDINATES.index(k)] = v
        free = sim.run(params.replace(e=0.0), cfg.free.duration, dt, x0)
        spec = spectrum_of(free, length)
        decay = free_decay_modes(free, length, max(modal.natural_frequencies_hz))
        out.update(
            free=free,
            free_spectrum=spec,
            free_decay=decay,
            free_peaks_vs_modal=match_peaks(modal, spec, excited_modes(modal, x0), decay),
        )
        angles["the free vibration"] = (free.t, free.q[:, 3:])
    if cfg.forced is not None:
        step("forced vibration")
        forced = sim.run(params, cfg.forced.duration, dt)
        steady = forced.last(cfg.forced.duration - cfg.forced.settle)
        out.update(
            forced=forced,
            forced_spectrum=steady_spectrum(steady, params.omega, length),
            steady_amplitude=steady_amplitudes(steady, params.omega),
            sieve=sieve_from_timeseries(model, steady, params, points),
            foundation_simulated=foundation_from_timeseries(model, steady, params),
        )
        angles["the forced vibration"] = (forced.t, forced.q[:, 3:])
    else:
        angles["the harmonic steady state"] = (np.array([np.nan]), harm.amplitude[None, 3:])
    if cfg.transient is not None:
        step("transient")
        out["transient"] = run_transient(
            model, params, cfg.transient, sim.settings, dt, points, modal.natural_frequencies_hz, out["foundation"]
        )
    if cfg.springs is not None:
        out["springs"] = spring_report(cfg.springs, params, out["foundation"], out.get("transient"))
    if cfg.process is not None:
        step("material on the sieve")
        from .material.run import run_material

        origin = np.zeros((1, 3))
        if cfg.forced is not None:
            centre, motion, source = sieve_from_timeseries(model, steady, params, origin), out["sieve"], "simulated"
        else:
            centre, motion, source = sieve_from_harmonic(model, harm, params, origin), sieve_h, "harmonic"
        out["material"] = run_material(
            cfg.process, model, params, points, motion.a, motion.b, (centre.a[0], centre.b[0]), source
        )
    warnings = small_angle_warnings(cfg.model.kinematics, angles) + resonance_warnings(
        modal, params.omega, model.linearize(params)[3], frequency_margin(cfg)
    )
    return AnalysisResult(
        loaded=loaded,
        params=params,
        modal=modal,
        harmonic=harm,
        sieve_harmonic=sieve_h,
        frf=frf,
        warnings=tuple(warnings),
        **out,
    )
