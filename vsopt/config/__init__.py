"""Configuration: schema, units and loading.

The names below are imported on first use, so that a module of this package that needs none of them
(e.g. :mod:`vsopt.config.starter`, read by ``vsopt --help``) does not load pydantic and the schema.
"""

import importlib

__all__ = ["Config", "LoadedConfig", "load_config", "parameters_of", "validate"]

#: Where each public name lives.
_HOME = {
    "Config": "schema",
    "LoadedConfig": "loader",
    "load_config": "loader",
    "parameters_of": "loader",
    "validate": "loader",
}


def __getattr__(name: str):
    if name in _HOME:
        return getattr(importlib.import_module(f"{__name__}.{_HOME[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_HOME))
