"""vsopt: design optimizer for vibration separators (CasADi).

The library in five calls (imported on first use, so ``import vsopt`` stays fast)::

    import vsopt
    case = vsopt.load("my_separator.yaml", overrides={"parameters.beta": "30 deg"})  # or a dict, or YAML text
    result = vsopt.analyse(case)          # AnalysisResult: modes, steady state, sieve metrics
    best = vsopt.optimize(case)           # OptimizationResult (a config with an optimize: section)
    sens = vsopt.sensitivity(case)        # SensitivityResult (needs vsopt[sensitivity])
    run = vsopt.run_study("study.yaml")   # StudyRun, written to results/<study name>/

Every way of changing a case validates it (``vsopt.load(case, overrides=...)``,
``case.with_overrides(...)``). See :mod:`vsopt.api`.
"""

__version__ = "0.1.0"

__all__ = ["__version__", "analyse", "load", "optimize", "run_study", "sensitivity"]

_FACADE = ("analyse", "load", "optimize", "run_study", "sensitivity")


def __getattr__(name: str):
    if name in _FACADE:
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'vsopt' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_FACADE))
