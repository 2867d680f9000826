"""Non-dominated cases of a study over named criteria (the ``pareto:`` entry of a study file).

A case dominates another when it is at least as good in every criterion and better in one; the
Pareto front is the set of finished cases no other finished case dominates. Only cases whose
optimum was verified (status ok) take part: a failed or infeasible case is no design to trade.
"""

from __future__ import annotations

import numpy as np

from ..analysis.metrics import METRICS

#: The criteria a study may trade: result column -> (label with unit, display factor), from the metric table.
#: The columns are metrics every optimized or analysed case records (vsopt.study.worker, report.CASE_METRICS).
CRITERIA = {
    name: (METRICS[name].heading, METRICS[name].scale)
    for name in (
        "along_mean",
        "along_spread",
        "transverse_ratio_max",
        "ellipticity_max",
        "foundation_force_N",
        "transmissibility",
        "passage_force_N",
        "passage_amplitude_m",
        "isolation_ratio_min",
    )
}
SENSES = ("min", "max")


def non_dominated(values: np.ndarray, senses) -> np.ndarray:
    """Boolean mask of the rows of ``values`` (cases x criteria) that no other row dominates.

    ``senses``: "min" or "max" per column. Equal rows do not dominate each other (both stay on the front).
    """
    v = np.asarray(values, dtype=float)
    sign = np.array([1.0 if s == "min" else -1.0 for s in senses])
    c = v * sign  # every column minimized
    no_worse = (c[:, None, :] <= c[None, :, :]).all(axis=2)  # [i, j]: i no worse than j in every criterion
    better = (c[:, None, :] < c[None, :, :]).any(axis=2)
    dominated = (no_worse & better).any(axis=0)  # j is dominated by some i
    return ~dominated


def pareto_mask(rows: list[dict], criteria: dict) -> list[bool | None]:
    """Per row: True on the front, False dominated, None when it takes no part (not ok, or a criterion missing)."""
    names = list(criteria)
    usable = [
        r["status"] == "ok" and all(isinstance(r.get(n), (int, float)) and np.isfinite(r[n]) for n in names)
        for r in rows
    ]
    idx = [i for i, u in enumerate(usable) if u]
    out: list[bool | None] = [None] * len(rows)
    if idx:
        mask = non_dominated(np.array([[rows[i][n] for n in names] for i in idx]), [criteria[n] for n in names])
        for i, m in zip(idx, mask):
            out[i] = bool(m)
    return out
