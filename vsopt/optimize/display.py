"""Short text and HTML summaries of an optimization (a notebook's ``repr`` and ``_repr_html_``)."""

from __future__ import annotations

from ..analysis.display import sieve_text

__all__ = ["optimization_rows"]


def optimization_rows(result) -> list[tuple[str, str]]:
    """The rows of an :class:`~vsopt.optimize.run.OptimizationResult` summary: status, the method of
    every path, the design, the sieve metrics predicted and simulated, the verification."""
    final = result.final
    rows = [("status", result.status)]
    for name, sol in result.solutions.items():
        best = sol.best
        rows.append(
            (
                f"{name} path (IPOPT)",
                f"{sol.status}, {best.status}, {best.iterations} iterations, "
                f"objective {best.objective:.7g}, {len(sol.attempts)} starts",
            )
        )
    rows.append((f"design ({final.path} path)", ", ".join(f"{k} = {v:.6g}" for k, v in final.design_dict().items())))
    rows.append((f"sieve predicted ({final.path} path)", sieve_text(final.metrics)))
    if result.optimized is not None:
        verified = result.optimized
        rows.append((f"sieve verified ({verified.steady_method})", sieve_text(verified.steady()[1].as_dict())))
        rows.append(
            (
                "natural frequencies [Hz] (eigen-analysis)",
                ", ".join(f"{f:.5g}" for f in result.optimized.modal.natural_frequencies_hz),
            )
        )
    if final.throw.get("transport") is not None:
        t = final.throw
        spread = "none" if t["spread"] is None else f"{t['spread']:.4g}"
        rows.append(
            (
                f"material predicted ({t['method']})",
                f"transport {t['mean'] * 1e3:.5g} mm/s, spread {spread}, "
                f"Kv {t['throw_index'].min():.4g} to {t['throw_index'].max():.4g}",
            )
        )
    if result.verification is not None:
        rows.append(("verification by simulation", "passed" if result.verification["passed"] else "FAILED"))
        if "transport" in result.verification:
            rows.append(("transport by the particle simulation", result.verification["transport"]["verdict"]))
    if final.misses:
        missed = [k for k, m in final.misses.items() if m.get("missed")]
        rows.append(("limits missed by the closest design", ", ".join(missed) or "none"))
    return rows
