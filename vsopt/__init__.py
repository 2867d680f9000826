"""vsopt: design optimizer for vibration separators (CasADi).

The library in five calls (imported on first use, so ``import vsopt`` stays fast)::

    import vsopt
    case = vsopt.load("my_separator.yaml", overrides={"parameters.beta": "30 deg"})  # or a dict, or YAML text
    result = vsopt.analyse(case)          # AnalysisResult: modes, steady state, sieve metrics
    best = vsopt.optimize(case)           # OptimizationResult (a config with an optimize: section)
    sens = vsopt.sensitivity(case)        # SensitivityResult (needs vsopt[sensitivity])
    run = vsopt.run_study("study.yaml")   # StudyRun, written to results/<study name>/
    vsopt.plot_response(result)           # a matplotlib Figure (every plot_* of vsopt.plotting)
    model = vsopt.build_model(case)       # SeparatorModel: model.linearize(p), model.to_state_space(p)

Every way of changing a case validates it (``vsopt.load(case, overrides=...)``,
``case.with_overrides(...)``). See :mod:`vsopt.api` for the parameters.

``vsopt.optimize`` and ``vsopt.sensitivity`` are also the subpackages of those names: calling the
package calls the facade function (Python makes an imported subpackage an attribute of its parent,
so a plain function of the same name would be replaced by the package once anything imports it).
"""

import importlib
import sys
import types

__version__ = "0.1.0"

#: Facade functions that are plain functions of :mod:`vsopt.api`.
_FUNCTIONS = ("analyse", "build_model", "load", "run_study")
#: The figures of :mod:`vsopt.plotting` (a light module: matplotlib imported by the first call).
from .plotting import __all__ as _PLOTS  # noqa: E402 (after __version__)

#: Facade functions that share their name with a subpackage: the package is made callable.
_PACKAGES = ("optimize", "sensitivity")

__all__ = ["__version__", *sorted((*_FUNCTIONS, *_PACKAGES, *_PLOTS))]


class _CallablePackage(types.ModuleType):
    """A subpackage that is also its facade call (``vsopt.optimize(case)``)."""

    def __call__(self, *args, **kwargs):
        from . import api

        return getattr(api, self.__name__.rpartition(".")[2])(*args, **kwargs)


class _Vsopt(types.ModuleType):
    """The top-level module: the subpackages in :data:`_PACKAGES` become callable as they are imported."""

    def __setattr__(self, name, value):
        if name in _PACKAGES and type(value) is types.ModuleType:
            value.__class__ = _CallablePackage
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Vsopt


def __getattr__(name: str):
    if name in _FUNCTIONS:
        from . import api

        return getattr(api, name)
    if name in _PLOTS:
        from . import plotting

        return getattr(plotting, name)
    if name in _PACKAGES:
        importlib.import_module(f"{__name__}.{name}")  # sets the (callable) attribute
        return globals()[name]
    raise AttributeError(f"module 'vsopt' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The facade (what ``__all__`` names), not the modules this file uses (``dir(vsopt)`` in a notebook)."""
    return sorted(__all__)
