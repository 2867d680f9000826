"""Results of an infeasible optimization: summary.json and report.md say that no design meets the limits.

An infeasible case is a result (issue 9): every start of the case (at least
``optimize.solver.confirm_infeasible``) ended at a point of local infeasibility. The report
gives the closest design found (the smallest worst excess over the limits) and each limit
it misses, by how much; nothing is called optimized and nothing is verified or exported.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from ..optimize.design import variable_unit
from ..optimize.limits import METHOD, missed
from ..optimize.run import OptimizationResult
from .output import Owner, atomic_directory
from .summary import analysis_summary, meta
from .units import units_block
from .writing import write_json


def infeasible_summary(r: OptimizationResult) -> dict:
    opt = r.loaded.config.optimize
    sol = r.final
    statuses = Counter(a.status for a in sol.attempts)
    out = {
        "name": r.loaded.name,
        "status": "infeasible",
        "message": (
            f"no design within the bounds meets every limit: all {len(sol.attempts)} starts "
            f"({sol.path} path) ended at a point of local infeasibility"
        ),
        "formulation": {"objective": opt.objective.model_dump(), "limits": opt.limits.model_dump(), "path": opt.path},
        "starts_tried": len(sol.attempts),
        "start_statuses": dict(statuses),
        "closest_design": {
            n: {"value": float(v), "unit": variable_unit(n), "start": float(s), "lower": float(lo), "upper": float(hi)}
            for n, v, s, lo, hi in zip(r.design.names, sol.values, r.design.start, r.design.lower, r.design.upper)
        },
        "closest_design_method": METHOD,
        "limits": sol.misses,
        "missed": missed(sol.misses),
        "solver": {name: s.solver_summary() for name, s in r.solutions.items()},
        "baseline": analysis_summary(r.baseline) if r.baseline is not None else None,
        "time_s": r.seconds,
    }
    out["units"] = units_block(out)
    out["meta"] = meta(r.loaded.hash, r.loaded.source)
    return out


def _value(m: dict) -> str:
    if m["unit"] == "rad":
        return f"{m['value'] * 1e3:.4g} mrad"
    if m["unit"] == "m":
        return f"{m['value'] * 1e3:.4g} mm"
    if m["unit"] == "N":
        return f"{m['value']:.4g} N"
    return f"{m['value']:.4g}"


def _limit(m: dict) -> str:
    return f"{m['kind']} " + _value({**m, "value": m["limit"]})


def infeasible_report(s: dict) -> str:
    miss = s["missed"]
    lines = [
        f"# vsopt optimization: {s['name']}",
        "",
        "## Result: INFEASIBLE",
        "",
        f"**No design within the bounds meets every limit.** All {s['starts_tried']} starts of the "
        f"`{s['formulation']['path'].split('+')[0]}` path ended at a point of local infeasibility "
        f"(IPOPT statuses: {', '.join(f'{k} x {n}' for k, n in s['start_statuses'].items())}). "
        "Nothing was optimized, verified or exported.",
        "",
        f"The closest design found (smallest worst excess over the limits; {s['closest_design_method']}) misses "
        + ", ".join(f"**{k}** by {100 * m['excess']:.3g} %" for k, m in miss.items())
        + ":",
        "",
        "| limit | closest design | limit | missed by (relative) |",
        "|---|---|---|---|",
    ]
    for k, m in s["limits"].items():
        extra = ""
        if k == "frequency_margin":
            extra = f" (mode at {m['nearest_mode_hz']:.3f} Hz, drive {m['excitation_hz']:.3f} Hz)"
        elif k == "max_angle":
            extra = f" ({m['coordinate']})"
        by = f"{100 * m['excess']:.3g} %" if m["missed"] else "met"
        lines.append(f"| {k} | {_value(m)}{extra} | {_limit(m)} | {by} |")
    lines += ["", "## Closest design", "", "| variable | start | closest | lower | upper |", "|---|---|---|---|---|"]
    for n, d in s["closest_design"].items():
        cells = " | ".join(f"{d[k]:.6g}" for k in ("start", "value", "lower", "upper"))
        lines.append(f"| {n} [{d['unit']}] | {cells} |")
    lines += [
        "",
        "Wider bounds, more design variables or looser limits may admit a design; the limits missed above "
        "say which to try first.",
        "",
    ]
    return "\n".join(lines)


def write_infeasible(r: OptimizationResult, out_dir: str | Path, force: bool = False) -> Path:
    """Write the infeasible optimization's results folder whole (atomically; only over a folder vsopt wrote,
    unless ``force``: the rule of :func:`vsopt.report.optimization.write_optimization`)."""
    summary = infeasible_summary(r)
    with atomic_directory(out_dir, Owner.of_config("run", r.loaded), force) as tmp:
        write_json(tmp / "summary.json", summary)
        (tmp / "report.md").write_text(infeasible_report(summary), encoding="utf-8")
    return Path(out_dir)
