"""The study file: a base config plus overrides (grid, explicit cases, samples)."""

from __future__ import annotations

from typing import Annotated, Any, Literal, Optional

from pydantic import Field, model_validator

from ..config.schema import FolderName, Strict

#: An override key is a dotted path into the config, e.g. "parameters.beta" or
#: "optimize.variables.beta"; the value null deletes the entry.
Key = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z0-9_]+)*$")]


class Samples(Strict):
    """Random or Latin-hypercube samples over ranges (SI or with units) or relative deviations."""

    method: Literal["random", "lhs"] = "lhs"
    count: Annotated[int, Field(ge=1, le=100000)]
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
    name: Optional[FolderName] = None
    base: str = Field(description="the base config, relative to the study file")
    mode: Literal["auto", "analysis", "optimize"] = Field(
        "auto", description="auto: optimize if the base config has an optimize: section"
    )
    overrides: dict[Key, Any] = Field(default_factory=dict, description="applied to every case")
    grid: dict[Key, list[Any]] = Field(default_factory=dict, description="cartesian product of values")
    cases: list[dict[Key, Any]] = Field(default_factory=list, description="explicit cases")
    samples: Optional[Samples] = None
    baseline: bool = Field(False, description="optimize mode: also analyse each case's starting design")

    @model_validator(mode="after")
    def _some_cases(self):
        for k, v in self.grid.items():
            if not v:
                raise ValueError(f"grid.{k}: empty list of values")
        if not (self.grid or self.cases or self.samples):
            raise ValueError("a study needs cases: give grid, cases or samples")
        return self
