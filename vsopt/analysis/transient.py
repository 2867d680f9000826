"""Start-up, run-down and motor-driven transients, and what they do to the machine (issue 12, section 1).

The equations are :func:`vsopt.model.transient.transient_ode` (the shaft angle a state); the
integration is one CasADi integrator (the simulation settings' plugin). Every peak is set beside
its steady operating value (the harmonic solution at drive.omega, :mod:`vsopt.analysis.foundation`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import SimulationError
from ..model.parameters import COORDINATES, PARAMETER_INDEX, Parameters
from ..model.separator import NQ, NX, SeparatorModel
from ..model.supports import SUPPORTS
from ..model.transient import (
    DRIVE_PARAMETERS,
    I_SPEED,
    NXT,
    SpeedProfile,
    friction_torque,
    motor_torque,
    transient_ode,
)
from .foundation import FoundationForces, ellipse_peak, support_histories
from .harmonic import HarmonicResponse, build_harmonic_function, harmonic_response
from .sieve import sieve_from_harmonic
from .simulate import IntegratorSettings, cvodes_dae, integrate

#: Coulomb friction fades below this speed (rad/s): a smooth stand-in for stiction at rest.
FRICTION_SMOOTHING = 0.05


def profile_of(settings, omega: float) -> tuple[SpeedProfile, bool]:
    """(profile, start on the steady orbit?) of a ``transient.profile`` section."""
    if settings.kind == "piecewise":
        times, speeds = zip(*settings.points)
        return SpeedProfile(tuple(times), tuple(speeds)), speeds[0] > 0
    w = settings.speed or omega
    if settings.kind == "ramp_up":
        return SpeedProfile((0.0, settings.ramp), (0.0, w)), False
    return SpeedProfile((0.0, settings.ramp), (w, 0.0)), True


def drive_vector(motor) -> np.ndarray:
    """The column ``d`` of a motor section (unused entries 1, never divided by zero)."""
    vals = {k: 1.0 for k in DRIVE_PARAMETERS}
    if motor is not None:
        for k in DRIVE_PARAMETERS:
            v = getattr(motor, k, None)
            if v is not None:
                vals[k] = float(v)
        vals["friction_smoothing"] = FRICTION_SMOOTHING
    return np.array([vals[k] for k in DRIVE_PARAMETERS])


@dataclass(frozen=True)
class TransientRun:
    """A simulated transient: t (n,), x (n, 14) = [q; dq; shaft angle; shaft speed]."""

    t: np.ndarray
    x: np.ndarray
    profile: str

    @property
    def q(self) -> np.ndarray:
        return self.x[:, :NQ]

    @property
    def speed(self) -> np.ndarray:
        return self.x[:, I_SPEED]

    def table(self) -> tuple[list[str], np.ndarray]:
        """(header with units, one row per sample), as in timeseries_transient.csv: ``t [s]``, q and dq of
        the six coordinates (SI), the shaft angle and the shaft speed."""
        from .tables import timeseries_columns

        header = ["t [s]", *timeseries_columns()[: 2 * NQ], "shaft_angle [rad]", "shaft_speed [rad/s]"]
        return header, np.column_stack([self.t, self.x])


def transient_dae(
    model: SeparatorModel,
    drive,
    d: np.ndarray | None = None,
    excitation: str = "unbalance",
) -> dict:
    """The transient equations as an SX DAE dict {x, t, p, ode}, the drive column ``d`` baked in."""
    f = transient_ode(model, drive, excitation)
    x = ca.SX.sym("x", NXT)
    t = ca.SX.sym("t")
    p = ca.SX.sym("p", f.size1_in(2))
    dv = ca.DM(d if d is not None else drive_vector(None))
    return {"x": x, "t": t, "p": p, "ode": ca.cse(f(x, t, p, dv))}


def build_transient_integrator(
    model: SeparatorModel,
    drive,
    duration: float,
    step: float,
    settings: IntegratorSettings,
    d: np.ndarray | None = None,
    excitation: str = "unbalance",
):
    """(integrator F(x0, p) -> xf (14 x n), output grid) of the transient equations; the drive column d baked in.

    With cvodes the right-hand side and its Jacobian are compiled and cached (:mod:`vsopt.cache`: one
    library per drive profile, built on first use), as the forced simulation's are; the other plugins
    keep the symbolic DAE they build on.
    """
    n = int(round(duration / step))
    if n < 2:
        raise ValueError(f"transient duration {duration} s must hold at least two output steps of {step} s")
    grid = np.linspace(0.0, duration, n + 1)
    dae = transient_dae(model, drive, d, excitation)
    if settings.plugin == "cvodes":
        fn, _ = cvodes_dae("transient_dae", dae["t"], dae["x"], dae["p"], dae["ode"])
        return ca.integrator("transient", "cvodes", fn, 0.0, list(grid[1:]), settings.options()), grid
    return ca.integrator("transient", settings.plugin, dae, 0.0, list(grid[1:]), settings.options()), grid


def simulate_transient(
    model: SeparatorModel,
    params: Parameters,
    drive,
    duration: float,
    step: float,
    settings: IntegratorSettings,
    x0: np.ndarray,
    d: np.ndarray | None = None,
    excitation: str = "unbalance",
    label: str = "",
) -> TransientRun:
    """Integrate the transient equations from ``x0`` (14,) for ``duration`` s, sampled every ``step`` s.

    With a prescribed profile the shaft speed starts at the profile's first speed, whatever x0 says.
    """
    x0 = np.array(x0, dtype=float)
    if isinstance(drive, SpeedProfile):
        x0[I_SPEED] = drive.speeds[0]
    F, grid = build_transient_integrator(model, drive, duration, step, settings, d, excitation)
    try:
        xf = integrate(F, x0, params.vector())
    except RuntimeError as exc:
        last = str(exc).strip().splitlines()[-1] if str(exc).strip() else "unknown error"
        raise SimulationError(f"the transient ({label}) integration failed: {last}") from None
    X = np.vstack([x0, xf])
    if not np.isfinite(X).all():
        raise SimulationError(f"the transient ({label}) diverged: non-finite state")
    angles = np.abs(X[:, 3:6]).max()
    if angles > settings.max_angle:
        raise SimulationError(f"the transient ({label}) diverged: an angle reached {angles:.3g} rad, beyond max_angle")
    return TransientRun(t=grid, x=X, profile=label)


def steady_start(harmonic: HarmonicResponse) -> np.ndarray:
    """x0 on the steady orbit at t = 0 (shaft angle 0, where the force sin(phi) is zero)."""
    x0 = np.zeros(NXT)
    x0[:NX] = harmonic.states(np.array([0.0]))[0]
    x0[I_SPEED] = harmonic.omega
    return x0


@dataclass(frozen=True)
class TransientReport:
    """Peaks of a transient and their multiples of the steady operating values (SI)."""

    run: TransientRun
    peak_amplitude: dict
    steady_amplitude: dict
    peak_sieve_travel: float
    steady_sieve_travel: float
    peak_deflection: dict
    steady_deflection: dict
    peak_foundation_force: float
    steady_foundation_force: float
    peak_support_force: dict
    time_near: list
    foundation_force: np.ndarray  # |resultant|(t), N
    deflection: np.ndarray  # (n, 3, 5), element frames, m
    branches: dict | None = None

    def as_dict(self, duration: float) -> dict:
        ratio = lambda a, b: {k: (a[k] / b[k] if b[k] > 0 else None) for k in a}
        w = self.run.speed
        out = {
            "profile": self.run.profile,
            "duration_s": duration,
            "method": "time simulation, shaft angle as a state",
            "speed_rad_s": {"start": float(w[0]), "end": float(w[-1]), "max": float(w.max())},
            "peak_amplitude": self.peak_amplitude,
            "peak_ratio": ratio(self.peak_amplitude, self.steady_amplitude),
            "peak_time_s": {
                c: float(self.run.t[np.argmax(np.abs(self.run.q[:, i]))]) for i, c in enumerate(COORDINATES)
            },
            "peak_sieve_travel_m": self.peak_sieve_travel,
            "peak_sieve_travel_ratio": self.peak_sieve_travel / self.steady_sieve_travel,
            "peak_deflection_m": self.peak_deflection,
            "peak_deflection_ratio": ratio(self.peak_deflection, self.steady_deflection),
            "peak_foundation_force_N": self.peak_foundation_force,
            "peak_foundation_force_ratio": self.peak_foundation_force / self.steady_foundation_force,
            "peak_support_force_N": self.peak_support_force,
            "steady_foundation_force_N": self.steady_foundation_force,
            "time_near_natural_frequencies": self.time_near,
        }
        if self.branches is not None:
            out["motor"] = self.branches
        return out


def time_near(t: np.ndarray, speed: np.ndarray, natural_hz, band: float) -> list:
    """Time the shaft speed spends within ``band`` (relative) of each natural frequency."""
    f = np.abs(speed) / (2 * np.pi)
    dt = np.gradient(t)
    return [
        {"mode": i + 1, "frequency_hz": float(fn), "band": band, "time_s": float(dt[np.abs(f - fn) <= band * fn].sum())}
        for i, fn in enumerate(natural_hz)
    ]


def analyse_run(
    model: SeparatorModel,
    params: Parameters,
    run: TransientRun,
    steady: HarmonicResponse,
    steady_forces: FoundationForces,
    points: np.ndarray,
    natural_hz,
    band: float,
) -> TransientReport:
    """Peaks over the run against the steady operating values."""
    X = run.x[:, :NX]
    d, el, dm = support_histories(model, params, X)
    F = el + dm
    resultant = np.linalg.norm(F.sum(axis=2), axis=1)
    travel = np.linalg.norm(model.displacement(run.q, params, points), axis=2)  # (n, points)
    sieve = sieve_from_harmonic(model, steady, params, points)  # a cos + b sin of each point's steady path
    steady_travel = ellipse_peak(sieve.a, sieve.b).max()
    defl = np.linalg.norm(d, axis=1)  # (n, 5)
    return TransientReport(
        run=run,
        peak_amplitude={c: float(np.abs(run.q[:, i]).max()) for i, c in enumerate(COORDINATES)},
        steady_amplitude=steady.amplitude_dict(),
        peak_sieve_travel=float(travel.max()),
        steady_sieve_travel=float(steady_travel),
        peak_deflection={s: float(defl[:, j].max()) for j, s in enumerate(SUPPORTS)},
        steady_deflection={s: steady_forces.deflection_peak(j) for j, s in enumerate(SUPPORTS)},
        peak_foundation_force=float(resultant.max()),
        steady_foundation_force=steady_forces.resultant,
        peak_support_force={s: float(np.linalg.norm(F[:, :, j], axis=1).max()) for j, s in enumerate(SUPPORTS)},
        time_near=time_near(run.t, run.speed, natural_hz, band),
        foundation_force=resultant,
        deflection=d,
    )


def steady_branches(
    model: SeparatorModel,
    params: Parameters,
    motor,
    d: np.ndarray,
    natural_hz,
    final_speed: float,
    band: float,
    n: int = 4000,
) -> dict:
    """Steady speeds from L(Omega) = H(Omega) + S(Omega), their stability, and whether the run is captured.

    S(Omega) = -m_d e Omega^2 Re(n . X(Omega)) / 2 from the harmonic solution at each speed (one mapped
    evaluation). A branch is stable where d(L - H - S)/dOmega < 0. The drive is captured at a resonance
    (Sommerfeld effect) when the run ends near a natural frequency while a stable branch lies above it.
    """
    top = (
        motor.idle_speed
        if motor.kind == "dc"
        else (motor.synchronous_speed if motor.kind == "induction" else params.omega)
    )
    W = np.linspace(top * 1e-3, top * 1.2, n)
    P = np.repeat(params.vector()[:, None], n, axis=1)
    P[PARAMETER_INDEX["omega"], :] = W
    Xr, _Xi = build_harmonic_function(model).map(n)(P)
    nvec = np.array([np.sin(params.beta), np.cos(params.beta), 0.0])
    S = -0.5 * params.m_d * params.e * W**2 * (nvec @ np.array(Xr)[:3, :])
    dm = ca.DM(d)
    L = np.array([float(motor_torque(motor.kind, w, dm)) for w in W])
    H = np.array([float(friction_torque(w, dm)) for w in W])
    g = L - H - S
    roots = []
    for k in np.nonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0)[0]:
        w = W[k] - g[k] * (W[k + 1] - W[k]) / (g[k + 1] - g[k])
        roots.append({"speed_rad_s": float(w), "frequency_hz": float(w / (2 * np.pi)), "stable": bool(g[k + 1] < g[k])})
    stable = [r for r in roots if r["stable"]]
    f_end = final_speed / (2 * np.pi)
    near = [fn for fn in natural_hz if abs(f_end - fn) <= band * fn]
    captured = bool(near) and any(r["speed_rad_s"] > final_speed * (1 + band) for r in stable)
    return {
        "kind": motor.kind,
        "branches": roots,
        "final_speed_rad_s": float(final_speed),
        "captured_at_resonance": captured,
        "captured_near_hz": float(near[0]) if captured else None,
        "mean_reaction_torque_at_drive_omega_Nm": float(np.interp(params.omega, W, S)),
        "method": "energy balance L = H + S, S from the harmonic solution",
    }


def run_transient(
    model: SeparatorModel,
    params: Parameters,
    settings,
    sim: IntegratorSettings,
    step: float,
    points: np.ndarray,
    natural_hz,
    steady_forces: FoundationForces,
) -> TransientReport:
    """The transient a ``transient:`` section asks for, analysed against the operating point."""
    steady = harmonic_response(build_harmonic_function(model), params)
    if settings.profile is not None:
        profile, on_orbit = profile_of(settings.profile, params.omega)
        if on_orbit:
            start = harmonic_response(build_harmonic_function(model), params.replace(omega=profile.speeds[0]))
            x0 = steady_start(start)
        else:
            x0 = np.zeros(NXT)
        label = settings.profile.kind
        run = simulate_transient(
            model, params, profile, settings.duration, step, sim, x0, None, settings.excitation, label
        )
        return analyse_run(model, params, run, steady, steady_forces, points, natural_hz, settings.near_band)
    motor = settings.motor
    d = drive_vector(motor)
    x0 = steady_start(steady) if motor.start == "steady" else np.zeros(NXT)
    label = f"motor {motor.kind}" if motor.kind != "none" else "coast-down"
    run = simulate_transient(model, params, motor.kind, settings.duration, step, sim, x0, d, settings.excitation, label)
    rep = analyse_run(model, params, run, steady, steady_forces, points, natural_hz, settings.near_band)
    tail = run.t >= run.t[-1] - 0.1 * run.t[-1]
    branches = steady_branches(model, params, motor, d, natural_hz, float(run.speed[tail].mean()), settings.near_band)
    return dataclasses.replace(rep, branches=branches)


__all__ = [
    "analyse_run",
    "build_transient_integrator",
    "transient_dae",
    "profile_of",
    "run_transient",
    "simulate_transient",
    "steady_start",
]
