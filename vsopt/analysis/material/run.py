"""The material stage of `vsopt run`: the surface's process metrics and the bed-load comparison."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model.parameters import COORDINATES, Parameters
from ...model.separator import NQ, SeparatorModel
from ..sieve import build_jacobian_function, evaluate_metrics
from .bed import LoadedMachine, loaded_machine
from .deck import Deck
from .surface import SurfaceProcess, surface_process


@dataclass(frozen=True)
class LoadCase:
    """The machine under one bed mass: its motion, frequencies and what the material then does."""

    fraction: float | None  # of M (None: the config's bed_mass)
    machine: LoadedMachine
    surface: SurfaceProcess
    along_mean: float

    def as_dict(self) -> dict:
        agg = self.surface.aggregates()
        m = self.machine
        return {
            "fraction_of_M": self.fraction,
            "bed_mass": m.bed_mass,
            "natural_frequencies_hz": list(map(float, m.natural_hz)),
            "steady_amplitude": dict(zip(COORDINATES, map(float, np.abs(m.X)))),
            "along_mean": self.along_mean,
            "throw_index": agg["throw_index"],
            "regime": agg["regime"],
            "transport_velocity": agg["transport_velocity"],
            "bed_force_method": {k: m.methods.count(k) for k in ("rigid", "a", "b") if k in m.methods},
            "iterations": m.iterations,
            "converged": m.converged,
        }


@dataclass(frozen=True)
class MaterialResult:
    surface: SurfaceProcess
    loads: tuple[LoadCase, ...]
    bed: LoadCase | None

    def as_dict(self) -> dict:
        out = self.surface.as_dict()
        out["bed_loads"] = [c.as_dict() for c in self.loads]
        if self.bed is not None:
            out["bed"] = self.bed.as_dict()
        return out


def point_jacobians(model: SeparatorModel, params: Parameters, points) -> np.ndarray:
    """S (n, 3, 6): displacement of each point per coordinate at equilibrium."""
    J = build_jacobian_function(model)
    p = params.vector()
    return np.array([np.array(J(p, np.asarray(r, float))) for r in points]).reshape(len(points), 3, NQ)


def load_case(model, params: Parameters, points, deck: Deck, bed_mass: float, fraction, settings, S=None) -> LoadCase:
    """The machine with ``bed_mass`` on the sieve (harmonic path), and its material metrics."""
    M, C, K, f = model.linearize(params)
    S = point_jacobians(model, params, points) if S is None else S
    lm = loaded_machine(M, C, K, f, params.omega, S, deck, bed_mass, settings)
    origin = np.zeros((1, 3, NQ))
    origin[0, :, :3] = np.eye(3)  # O1's displacement is the translation
    c = origin[0] @ lm.X
    surf = surface_process(points, lm.a, lm.b, params.omega, params.beta, deck, (c.real, -c.imag), "harmonic", settings)
    along = evaluate_metrics(np.asarray(points), lm.a, lm.b, params.beta).aggregates["along_mean"]
    return LoadCase(fraction=fraction, machine=lm, surface=surf, along_mean=along)


def run_material(
    process, model: SeparatorModel, params: Parameters, points, a, b, centre, source: str
) -> MaterialResult:
    """Section 2 on the analysis's steady motion (a, b per point, ``centre`` O1's); section 4 on the harmonic path."""
    deck = Deck.from_config(process)
    settings = process.particle
    surf = surface_process(points, a, b, params.omega, params.beta, deck, centre, source, settings)
    S = point_jacobians(model, params, points)
    loads = tuple(load_case(model, params, points, deck, fr * params.M, fr, settings, S) for fr in process.bed_loads)
    bed = None
    if process.bed_mass is not None:
        bed = load_case(model, params, points, deck, process.bed_mass, None, settings, S)
    return MaterialResult(surface=surf, loads=loads, bed=bed)
