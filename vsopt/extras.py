"""Optional dependencies: the extras of ``pip install vsopt[...]`` and a clear message when one is missing."""

from __future__ import annotations

import importlib

from .errors import MissingExtraError

__all__ = ["EXTRAS", "require_extra"]

#: extra -> (the module imported, what needs it). One table; pyproject.toml's extras name the same packages.
EXTRAS = {
    "dask": ("distributed", "vsopt study --scheduler (a Dask cluster)"),
    "sensitivity": ("SALib", "vsopt sensitivity (its global sensitivities: Sobol', Morris)"),
    "dataframe": ("pandas", "to_dataframe()"),
    "control": ("control", "to_state_space() (python-control)"),
}


def require_extra(extra: str) -> None:
    """Import the extra's module or raise :class:`MissingExtraError` ("install vsopt[dask]", exit code 2)."""
    module, used_for = EXTRAS[extra]
    try:
        importlib.import_module(module)
    except ImportError:
        raise MissingExtraError(
            f"{used_for} needs the package {module}, which is not installed: "
            f'install vsopt[{extra}] (pip install "vsopt[{extra}]"; in a checkout of vsopt: '
            f'pip install -e ".[{extra}]")'
        ) from None
