"""The library's facade: load a config, analyse, optimize, run a study, sensitivities.

Reached as ``vsopt.load``, ``vsopt.analyse`` ... (imported on first use, so ``import vsopt`` is
fast). Each returns the existing result objects; the writers (``vsopt.report``) stay separate.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from .config.loader import LoadedConfig, load_data, load_text, read_file
from .errors import ConfigError

__all__ = ["analyse", "build_model", "load", "optimize", "run_study", "sensitivity"]

#: A one-line string that is YAML text, not a path: it starts with ``key: ``.
_YAML_MAPPING = re.compile(r"^\s*\{|^\s*[A-Za-z_]\w*\s*:\s")


def load(
    source: LoadedConfig | str | Path | Mapping, overrides: Mapping[str, Any] | None = None, name: str | None = None
) -> LoadedConfig:
    """A validated config (the case every run takes) from a file, YAML text, a dict or a loaded config.

    Parameters
    ----------
    source
        A path to a YAML file; YAML text (a string holding a newline or starting ``key: ``); a dict as the
        YAML reads (values SI or strings with units); or a :class:`LoadedConfig` (then changed only
        through ``overrides``, which returns a new one).
    overrides
        Dotted keys into the config, as a study's: ``{"parameters.beta": "45 deg"}``; None deletes an
        entry. Applied before validation: a bad key or value raises :class:`~vsopt.errors.ConfigError`.
    name
        The config's name when it has no ``name:`` (default: the file's stem, else "config").

    Examples
    --------
    >>> case = vsopt.load("configs/baseline.yaml", overrides={"parameters.beta": "30 deg"})  # doctest: +SKIP
    >>> case.config.parameters.beta  # doctest: +SKIP
    0.5235987755982988
    """
    if isinstance(source, LoadedConfig):
        return source.with_overrides(overrides) if overrides else source
    if isinstance(source, Mapping):
        return load_data(dict(source), "<dict>", name or "config", overrides)
    if isinstance(source, str) and ("\n" in source or _YAML_MAPPING.match(source)):
        return load_text(source, "<text>", name or "config", overrides)
    if isinstance(source, (str, Path)):
        path = Path(source)
        return load_text(read_file(path), str(path), name or path.stem, overrides)
    raise ConfigError(
        type(source).__name__, [f"expected a path, YAML text, a dict or a loaded config, got {type(source).__name__}"]
    )


def _case(case) -> LoadedConfig:
    return case if isinstance(case, LoadedConfig) else load(case)


def analyse(case, progress: Callable[[str], None] | None = None, model=None):
    """Run every analysis the config asks for; an :class:`~vsopt.analysis.pipeline.AnalysisResult`.

    ``case`` is anything :func:`load` takes; ``model`` (:func:`build_model` of a case with the same
    ``model:`` section) saves building the symbolic model again, a few seconds a call. Nothing is
    written (see ``vsopt.report.write_analysis``).

    Raises
    ------
    ValueError
        When ``model`` is of another variant (kinematics, spring frame) than the case.
    """
    from .analysis.pipeline import model_variant, run_analysis

    loaded = _case(case)
    if model is not None and model.variant != model_variant(loaded):
        raise ValueError(
            f"analyse: the model is {model.variant}, the case needs {model_variant(loaded)}: "
            "build it with vsopt.build_model(case)"
        )
    return run_analysis(loaded, progress, model)


def build_model(case):
    """The symbolic model of a case's variant (kinematics, spring frame): a
    :class:`~vsopt.model.separator.SeparatorModel`.

    ``case`` is anything :func:`load` takes; its parameters are ``vsopt.load(case).parameters()``.

    Examples
    --------
    >>> case = vsopt.load("configs/baseline.yaml")                          # doctest: +SKIP
    >>> M, C, K, f = vsopt.build_model(case).linearize(case.parameters())  # doctest: +SKIP
    """
    from .analysis.pipeline import build_model as build

    return build(_case(case))


def optimize(case, progress: Callable[[str], None] | None = None):
    """Optimize the design of a config with an ``optimize:`` section, then verify it by simulation;
    an :class:`~vsopt.optimize.run.OptimizationResult` (``status`` "optimal" or "infeasible").

    Raises
    ------
    ConfigError
        Without an ``optimize:`` section.
    OptimizationError
        When no start converges (nothing is reported as optimized).
    """
    from .optimize.run import run_optimization

    loaded = _case(case)
    if loaded.config.optimize is None:
        raise ConfigError(
            loaded.source,
            [
                "optimize: missing section; vsopt.optimize needs design variables "
                "(see the example optimize.yaml, `vsopt init x.yaml --from optimize`)"
            ],
        )
    return run_optimization(loaded, progress)


def sensitivity(case, settings=None, progress: Callable[[str], None] | None = None):
    """Local, global (needs vsopt[sensitivity]) and, with an ``optimize:`` section, optimum
    sensitivities; a :class:`~vsopt.sensitivity.run.SensitivityResult`."""
    from .sensitivity.run import run_sensitivity

    return run_sensitivity(_case(case), progress, settings)


def run_study(
    study,
    executor=None,
    out: str | Path | None = None,
    *,
    retry_failed: bool = False,
    force: bool = False,
    progress: Callable[[int, int, int], None] | None = None,
):
    """Run a study file's cases and write its outputs (``results/<study name>/`` unless ``out``);
    the :class:`~vsopt.study.runner.StudyRun`. ``study`` is a study file's path or a loaded study
    (:func:`vsopt.study.cases.load_study`).

    ``executor`` defaults to a local process pool (``ProcessPool()``); a ``DaskCluster`` needs vsopt[dask].
    Finished cases are stored as they finish and skipped on a rerun. The study folder is locked for the run.
    """
    from .report.output import Owner, results_folder, study_folder
    from .study.cases import LoadedStudy, load_study
    from .study.executors import ProcessPool
    from .study.report import write_study
    from .study.runner import run_study as run_cases

    ls = study if isinstance(study, LoadedStudy) else load_study(study)
    out = Path(out) if out is not None else results_folder("results", ls.name)
    executor = executor if executor is not None else ProcessPool()
    with study_folder(out, Owner.of_study(ls), force), executor:
        run = run_cases(ls, executor, out, retry_failed=retry_failed, progress=progress)
        write_study(run)
    return run
