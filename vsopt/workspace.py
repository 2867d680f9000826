"""Built CasADi objects, kept for reuse: the model per variant, the NLP per problem structure.

Building is the expensive part (the model ~0.1 s, an NLP with its exact Hessian 0.2-2 s);
a study's cases differ in parameter values and bounds, which the built NLP takes as
inputs. A Workspace is owned by whoever runs the cases (a CLI run, one study worker
process) and records how long it spent building.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from typing import TypeVar

from .model.separator import ModelVariant, SeparatorModel

T = TypeVar("T")


class Workspace:
    """Memo of built objects by structural key, with the time spent building them."""

    def __init__(self):
        self._built: dict = {}
        self.build_seconds = 0.0

    def get(self, key, build: Callable[[], T]) -> T:
        if key not in self._built:
            t0 = time.perf_counter()
            self._built[key] = build()
            self.build_seconds += time.perf_counter() - t0
        return self._built[key]

    def model(self, variant: ModelVariant) -> SeparatorModel:
        return self.get(("model", variant), lambda: SeparatorModel.build(variant))


def structure_key(*parts) -> str:
    """A hashable key from JSON-able parts (settings dumps, names, points)."""
    return json.dumps(parts, sort_keys=True, default=repr)
