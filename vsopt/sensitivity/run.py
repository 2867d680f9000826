"""`vsopt sensitivity CONFIG`: local, global and optimum sensitivities of one config."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from ..analysis.pipeline import build_model
from ..analysis.sieve import surface_points
from ..config.loader import LoadedConfig
from ..config.schema import SensitivitySettings
from ..extras import require_extra
from .local import LocalSensitivity, local_sensitivity
from .optimum import OptimumSensitivity, optimum_sensitivity
from .outputs import OutputModel
from .variance import Ranges, morris_screening, parameter_ranges, sobol_indices, tornado


@dataclass(frozen=True)
class SensitivityResult:
    loaded: LoadedConfig
    settings: SensitivitySettings
    local: LocalSensitivity
    ranges: Ranges
    tornado: dict
    sobol: dict
    morris: dict
    optimum: OptimumSensitivity | None
    seconds: dict
    evaluation: str  # how the samples were evaluated (compiled or interpreted)
    objective_left_out: str | None = None  # why the objective is not a local and global output, where it is not


def objective_output(config) -> tuple[object | None, str | None]:
    """The objective settings the local and global analyses differentiate and sample, and why not, where not.

    The along objective is a closed expression of the parameters. A transport objective is not: it is the throw
    solution (a) of the material, which the NLP holds through unknowns and equalities (lift-off and landing,
    :mod:`vsopt.optimize.transport`) and which holds only inside the throw regime (1 < Kv <= sqrt(1 + pi^2)),
    that samples over the ranges may leave. Its sensitivity is that of the optimum (the envelope theorem on the
    NLP), which needs neither.
    """
    if config.optimize is None:
        return None, None
    obj = config.optimize.objective
    if not obj.transport:
        return obj, None
    return None, (
        f"The objective (kind {obj.kind}: the material's transport by the throw solution (a)) is not among the "
        "local and global outputs: it is defined through the NLP's lift-off and landing unknowns and only inside "
        "the throw regime, which samples over the ranges may leave; its sensitivity to the fixed parameters is the "
        "optimum's (envelope theorem on the NLP)."
    )


def stage_count(config) -> int:
    return 4 + (config.optimize is not None)


def run_sensitivity(
    loaded: LoadedConfig, progress: Callable[[str], None] | None = None, settings: SensitivitySettings | None = None
) -> SensitivityResult:
    require_extra("sensitivity")  # before any work
    step = progress or (lambda _m: None)
    cfg = loaded.config
    s = settings or cfg.sensitivity or SensitivitySettings()
    params = loaded.parameters()
    seconds = {}
    t = time.perf_counter()
    step("building the output functions")
    model = build_model(loaded)
    objective, left_out = objective_output(cfg)
    outputs = OutputModel(model, surface_points(params, cfg.sieve.grid, cfg.sieve.points), objective)
    ranges = parameter_ranges(s, params, loaded.source)
    seconds["build"] = time.perf_counter() - t
    t = time.perf_counter()
    step("local sensitivities (exact derivatives)")
    loc = local_sensitivity(outputs, params)
    tor = tornado(outputs, params, ranges)
    seconds["local"] = time.perf_counter() - t
    t = time.perf_counter()
    step(f"Sobol' indices ({s.samples * (len(ranges.names) + 2)} evaluations)")
    sob = sobol_indices(outputs, params, ranges, s)
    seconds["sobol"] = time.perf_counter() - t
    t = time.perf_counter()
    step("Morris screening")
    mor = morris_screening(outputs, params, ranges, s)
    seconds["morris"] = time.perf_counter() - t
    opt = None
    if cfg.optimize is not None:
        t = time.perf_counter()
        step("sensitivity of the optimum")
        opt = optimum_sensitivity(loaded, model)
        seconds["optimum"] = time.perf_counter() - t
    return SensitivityResult(
        loaded, s, loc, ranges, tor, sob, mor, opt, seconds, outputs.compiled_with or "", objective_left_out=left_out
    )
