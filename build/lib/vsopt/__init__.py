"""vsopt: design optimizer for vibration separators (CasADi)."""

__version__ = "0.1.0"
