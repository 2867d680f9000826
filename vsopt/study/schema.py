"""The study file: a base config plus overrides (grid, explicit cases, samples)."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from ..config.schema import FolderName, Strict
from .pareto import CRITERIA

#: An override key is a dotted path into the config, e.g. "parameters.beta" or
#: "optimize.variables.beta"; the value null deletes the entry.
Key = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z0-9_]+)*$")]

#: The most cases a study may expand to. Each case is validated when the study is loaded (about
#: 12 ms) and then run (seconds to minutes): 10,000 is days of computing, far past any study meant,
#: and a grid of a million would otherwise expand for hours before the first case.
MAX_CASES = 10_000


class Samples(Strict):
    """Random or Latin-hypercube samples over ranges (SI or with units) or relative deviations."""

    method: Literal["random", "lhs"] = "lhs"
    count: Annotated[int, Field(ge=1, le=MAX_CASES)]
    seed: int = 0
    relative: dict[Key, Annotated[float, Field(gt=0, lt=1)]] = Field(
        default_factory=dict, description="key: fraction; uniform in value x (1 +- fraction)"
    )
    ranges: dict[Key, tuple[float, float]] = Field(default_factory=dict, description="key: [low, high], SI")
    nominal: bool = Field(True, description="also run the unperturbed base as a case")

    @model_validator(mode="after")
    def _something(self):
        if not self.relative and not self.ranges:
            raise ValueError("give at least one entry in relative or ranges")
        for k, (lo, hi) in self.ranges.items():
            if not lo < hi:
                raise ValueError(f"ranges.{k}: low ({lo}) must be below high ({hi})")
        both = set(self.relative) & set(self.ranges)
        if both:
            raise ValueError(f"{sorted(both)} given in both relative and ranges")
        return self


class Study(Strict):
    name: FolderName | None = None
    base: str = Field(description="the base config, relative to the study file")
    mode: Literal["auto", "analysis", "optimize"] = Field(
        "auto", description="auto: optimize if the base config has an optimize: section"
    )
    overrides: dict[Key, Any] = Field(default_factory=dict, description="applied to every case")
    grid: dict[Key, list[Any]] = Field(default_factory=dict, description="cartesian product of values")
    cases: list[dict[Key, Any]] = Field(default_factory=list, description="explicit cases")
    samples: Samples | None = None
    baseline: bool = Field(False, description="optimize mode: also analyse each case's starting design")
    pareto: dict[str, Literal["min", "max"]] = Field(
        default_factory=dict,
        description="criteria traded in the report's Pareto front: metric -> min or max "
        f"(metrics: {', '.join(CRITERIA)})",
    )

    @model_validator(mode="after")
    def _some_cases(self):
        unknown = [k for k in self.pareto if k not in CRITERIA]
        if unknown:
            raise ValueError(f"pareto: unknown metric {unknown[0]!r}; expected some of {', '.join(CRITERIA)}")
        if len(self.pareto) == 1:
            raise ValueError(
                "pareto: give at least two criteria to trade (one criterion has no front, only a best case)"
            )
        for k, v in self.grid.items():
            if not v:
                raise ValueError(f"grid.{k}: empty list of values")
        if not (self.grid or self.cases or self.samples):
            raise ValueError("a study needs cases: give grid, cases or samples")
        # Counted from the sizes, before anything is expanded.
        grid = math.prod(len(v) for v in self.grid.values()) if self.grid else 0
        samples = (self.samples.count + self.samples.nominal) if self.samples is not None else 0
        total = grid + len(self.cases) + samples
        if total > MAX_CASES:
            parts = [
                f"grid {' x '.join(str(len(v)) for v in self.grid.values())} = {grid:,}" if self.grid else "",
                f"{len(self.cases):,} cases" if self.cases else "",
                f"{samples:,} samples" if samples else "",
            ]
            raise ValueError(
                f"the study has {total:,} cases ({', '.join(p for p in parts if p)}), more than the "
                f"{MAX_CASES:,} allowed; split it into several studies"
            )
        return self
