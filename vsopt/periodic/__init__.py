"""Periodic steady state of the forced nonlinear model: one base class, two transcriptions."""

from .base import PeriodicOrbit, Transcription
from .collocation import Collocation
from .shooting import MultipleShooting

__all__ = ["Collocation", "MultipleShooting", "PeriodicOrbit", "Transcription"]
