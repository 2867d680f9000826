"""The one table of vsopt's result metrics: name, SI unit, display unit and scale, label.

Every writer (summary.json, cases.csv, the Markdown and HTML reports, the figures, a notebook's
repr, the sensitivity and study outputs) reads a metric's unit, display scale and words from
:data:`METRICS`, so a metric is named, scaled and labelled the same everywhere. Values are SI
(m, rad, Hz) in every file; only what a person reads is scaled (mm, deg, %).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..model.parameters import COORDINATE_UNITS, COORDINATES

__all__ = [
    "AGGREGATES",
    "COORDINATE_DISPLAY",
    "DESIGN_METRICS",
    "METRICS",
    "PER_POINT",
    "Metric",
    "column",
    "display_text",
]


@dataclass(frozen=True)
class Metric:
    """A result metric: its key, SI unit, the unit and scale a person reads it in, and its label.

    Examples
    --------
    >>> METRICS["direction_error_max"].text(math.radians(5.1), ".3f")
    '5.100 deg'
    >>> METRICS["along_mean"].heading
    'mean along amplitude [mm]'
    """

    name: str
    unit: str
    label: str
    display_unit: str = ""
    scale: float = 1.0
    fmt: str = ".4g"
    short: str = ""  # the label in a one-line summary (a notebook's repr)
    table_fmt: str = ".4f"  # the format in a report's table (report.md)

    def __post_init__(self):
        if not self.display_unit:
            object.__setattr__(self, "display_unit", self.unit)
        if not self.short:
            object.__setattr__(self, "short", self.label)

    def display(self, value: float) -> float:
        """``value`` (SI) in the display unit."""
        return value * self.scale

    def text(self, value: float, fmt: str | None = None) -> str:
        """``value`` (SI) as a person reads it: ``'1.3025 mm'``; a ratio without a unit."""
        shown = format(self.display(value), fmt or self.fmt)
        return shown if self.display_unit == "1" else f"{shown} {self.display_unit}"

    @property
    def heading(self) -> str:
        """The label with the display unit, for an axis or a table column: ``'mean along amplitude [mm]'``."""
        return self.label if self.display_unit == "1" else f"{self.label} [{self.display_unit}]"


_DEG = 180.0 / math.pi

METRICS: dict[str, Metric] = {
    m.name: m
    for m in (
        # the sieve surface, per point (vsopt.analysis.sieve.point_metrics)
        Metric("along", "m", "along amplitude", "mm", 1e3, ".4f"),
        Metric("transverse_ratio", "1", "transverse ratio", fmt=".3g"),
        Metric("ellipticity", "1", "ellipticity", fmt=".3g"),
        Metric("direction_error", "rad", "direction error", "deg", _DEG, ".3g"),
        # ... and over the surface (vsopt.analysis.sieve.surface_metrics)
        Metric("along_mean", "m", "mean along amplitude", "mm", 1e3, ".4f", "along"),
        Metric("along_spread", "1", "along spread (max - min) / mean", fmt=".3g", short="spread"),
        Metric("transverse_ratio_max", "1", "largest transverse ratio", fmt=".3g", short="transverse ratio max"),
        Metric("ellipticity_max", "1", "largest ellipticity", fmt=".3g", short="ellipticity max"),
        Metric(
            "direction_error_max", "rad", "largest direction error", "deg", _DEG, ".3g", "direction error max", ".3f"
        ),
        # the design's distance from resonance and its objective
        Metric("nearest_mode_relative", "1", "nearest mode from the drive", "%", 100.0, ".1f"),
        Metric("objective", "1", "objective", fmt=".6g"),
        # the machine's life (issue 12), as the study records them per case (the key carries the SI unit)
        Metric("foundation_force_N", "N", "force on the foundation at the drive", fmt=".4g", short="foundation force"),
        Metric("transmissibility", "1", "transmissibility", fmt=".4g"),
        Metric("isolation_ratio_min", "1", "isolation ratio f_drive / f_1", fmt=".3g", short="isolation ratio"),
        Metric(
            "passage_force_N",
            "N",
            "passage peak: force on the foundation below the drive",
            fmt=".4g",
            short="passage force",
        ),
        Metric(
            "passage_amplitude_m",
            "m",
            "passage peak: O1 along the excitation below the drive",
            "mm",
            1e3,
            ".4f",
            "passage amplitude",
        ),
    )
}

#: The per-point sieve metrics, in the order of the metrics Function's outputs.
PER_POINT: tuple[str, ...] = ("along", "transverse_ratio", "ellipticity", "direction_error")
#: The sieve aggregates over the surface, in the order of the metrics Function's outputs.
AGGREGATES: tuple[str, ...] = (
    "along_mean",
    "along_spread",
    "transverse_ratio_max",
    "ellipticity_max",
    "direction_error_max",
)

#: What every analysed or optimized design reports beside its own figures: the sieve aggregates and the
#: nearest mode (a study's statistics and its plots against a swept key).
DESIGN_METRICS: tuple[str, ...] = (*AGGREGATES, "nearest_mode_relative")

#: The coordinates as the reports show them: SI (m, rad) x 1e3 -> (mm, mrad).
COORDINATE_DISPLAY: dict[str, Metric] = {
    c: Metric(c, u, c, "m" + u, 1e3, ".4f") for c, u in zip(COORDINATES, COORDINATE_UNITS)
}


def column(name: str, unit: str) -> str:
    """A CSV column header with its unit: ``'along_mean [m]'`` (``[1]`` for a ratio)."""
    return f"{name} [{unit}]"


def display_text(metrics: dict, names=AGGREGATES) -> str:
    """``short-label value unit`` of each named metric present in ``metrics`` (SI), comma separated."""
    return ", ".join(f"{METRICS[k].short} {METRICS[k].text(metrics[k])}" for k in names if k in metrics)
