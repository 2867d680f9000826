"""Configuration: schema, units and loading."""

from .loader import LoadedConfig, load_config, parameters_of, validate
from .schema import Config

__all__ = ["Config", "LoadedConfig", "load_config", "parameters_of", "validate"]
