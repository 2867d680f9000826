"""Results of an optimization run: summary.json, optimized.yaml, figures, report.md."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.metrics import AGGREGATES, METRICS
from ..analysis.pipeline import METHODS
from ..config.units import WRITTEN_UNITS
from ..optimize.design import variable_unit
from ..optimize.run import OptimizationResult, margin_check, paths_difference
from .figures import ShownFigure, decades, few_ticks, fixed_layout, save_figure, sieve_trajectories
from .output import Owner, atomic_directory
from .parallel import render
from .summary import analysis_summary, meta
from .units import units_block
from .verification import material_section, section_markdown, stress_section
from .writing import image, write_json


def design_block(r: OptimizationResult) -> dict:
    d, sol = r.design, r.final
    active = sol.active
    return {
        n: {
            "value": float(v),
            "unit": variable_unit(n),
            "start": float(s),
            "lower": float(lo),
            "upper": float(hi),
            "active_bound": a,
        }
        for n, v, s, lo, hi, a in zip(d.names, sol.values, d.start, d.lower, d.upper, active)
    }


def optimization_summary(r: OptimizationResult) -> dict:
    opt = r.loaded.config.optimize
    out = {
        "name": r.loaded.name,
        "status": r.status,
        "formulation": {
            "objective": opt.objective.model_dump(),
            "limits": opt.limits.model_dump(),
            "path": opt.path,
            "periodic": opt.periodic.model_dump(),
        },
        "baseline": analysis_summary(r.baseline),
        "optimized": analysis_summary(r.optimized),
        "design": design_block(r),
        "solver": {name: s.solver_summary() for name, s in r.solutions.items()},
        "predicted": {
            name: {"sieve": s.metrics, "steady_amplitude": s.amplitude, "constraint_violation": s.constraints}
            for name, s in r.solutions.items()
        },
        "verification": r.verification,
        **material_summary(r),
        "baseline_frequency_margin": _baseline_margin(r),
        "time_s": r.seconds,
    }
    if len(r.solutions) == 2:
        a, b = r.solutions.values()
        out["paths_difference"] = paths_difference(a, b)
    out["units"] = units_block(out)
    out["meta"] = meta(r.loaded.hash, r.loaded.source)
    return out


def material_summary(r: OptimizationResult) -> dict:
    """The material's prediction and its verification (issue 13), each number labelled with its method in
    ``methods`` (keys of :data:`vsopt.analysis.pipeline.METHODS`); empty without a Kv band."""
    throw = r.final.throw
    if not throw:
        return {}
    block = {
        "throw_index": {
            "min": float(throw["throw_index"].min()),
            "max": float(throw["throw_index"].max()),
            "per_point": throw["throw_index"].tolist(),
        }
    }
    methods = {"predicted_material": {"throw_index": "harmonic" if r.final.path == "harmonic" else "periodic"}}
    if "transport" in throw:
        block.update(
            transport_velocity={
                "mean": throw["mean"],
                "spread": throw["spread"],
                "per_point": throw["transport"].tolist(),
                "speed": throw["speed"].tolist(),
            },
            flight_fraction=throw["flight_fraction"].tolist(),
            gravity=throw["gravity"].tolist(),
        )
        methods["predicted_material"].update(transport_velocity=throw["method"], flight_fraction=throw["method"])
        methods["verification.transport"] = {
            "speed_a": "throw solution",
            "flight_fraction_a": "throw solution",
            "speed_b": "particle simulation",
            "flight_fraction_b": "particle simulation",
            "slide_fraction_b": "particle simulation",
            "speed_b_ample_friction": "particle simulation",
        }
    used = {m for v in methods.values() for m in v.values()}
    return {
        "predicted_material": block,
        "methods": methods,
        "method_descriptions": {m: METHODS[m] for m in sorted(used)},
    }


def _baseline_margin(r: OptimizationResult) -> dict:
    return margin_check(r.baseline.modal, r.baseline.params.omega, r.loaded.config.optimize.limits.frequency_margin)


def convergence(r: OptimizationResult, path: Path) -> str:
    return save_figure(convergence_figure(r), path)


def convergence_figure(r: OptimizationResult) -> ShownFigure:
    """IPOPT's objective and primal and dual infeasibility per iteration, on each path's best start."""
    fig = ShownFigure(figsize=(11, 4))
    axes = fig.subplots(1, 2)
    for name, s in r.solutions.items():
        h = s.best.history
        it = np.arange(len(h["obj"]))
        axes[0].plot(it, h["obj"], marker=".", label=name)
        axes[1].semilogy(it, np.maximum(h["inf_pr"], 1e-16), marker=".", label=f"{name}: primal")
        axes[1].semilogy(it, np.maximum(h["inf_du"], 1e-16), ls="--", label=f"{name}: dual")
    axes[0].set(xlabel="IPOPT iteration", ylabel="objective", title="objective")
    axes[1].set(xlabel="IPOPT iteration", ylabel="infeasibility", title="primal and dual infeasibility")
    decades(axes[1].yaxis)
    for ax in axes:
        few_ticks(ax.xaxis)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    few_ticks(axes[0].yaxis)
    # the objective's tick labels up to 8 characters (as the six panels of the analysis figures)
    fixed_layout(fig, left=1.0, right=0.2, bottom=0.6, top=0.4, wspace=1.0)
    return fig


def frequencies(r: OptimizationResult, path: Path) -> str:
    return save_figure(frequencies_figure(r), path)


def frequencies_figure(r: OptimizationResult) -> ShownFigure:
    """The baseline's and the optimum's natural frequencies against the drive and its margin band."""
    fe = r.baseline.params.omega / (2 * np.pi)
    m = r.loaded.config.optimize.limits.frequency_margin
    fig = ShownFigure(figsize=(9, 3.8))
    ax = fig.subplots()
    runs = (("baseline", r.baseline), ("optimized", r.optimized))
    close = 0.04 * max(max(res.modal.natural_frequencies_hz.max() for _, res in runs), fe)  # labels would touch
    for row, (label, res) in enumerate(runs):
        f = res.modal.natural_frequencies_hz
        ax.scatter(f, np.full(len(f), row), s=60, zorder=3, label=label)
        below = False
        for n, fk in enumerate(sorted(f)):  # a label close to its left neighbour's goes to the other side
            below = not below if n and fk - sorted(f)[n - 1] < close else False
            ax.annotate(
                f"{fk:.2f}",
                (fk, row),
                xytext=(0, -16 if below else 8),
                textcoords="offset points",
                ha="center",
                fontsize=8,
            )
    ax.axvline(fe, color="C3", lw=1.2, label=f"drive {fe:.2f} Hz")
    if m is not None:
        ax.axvspan((1 - m) * fe, (1 + m) * fe, color="C3", alpha=0.12, label=f"±{100 * m:.0f} % band")
    ax.set_yticks([0, 1], ["baseline", "optimized"])
    ax.set_ylim(-0.6, 1.6)
    ax.set_xlabel("natural frequency [Hz]")
    ax.grid(alpha=0.3, axis="x")
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("natural frequencies before and after, against the excitation frequency")
    few_ticks(ax.xaxis, 8)
    fixed_layout(fig, left=1.0, right=0.2, bottom=0.6, top=0.4)
    return fig


def optimization_report(s: dict, figures: dict[str, str]) -> str:
    v = s["verification"]
    b, o = s["baseline"], s["optimized"]
    bm = s["baseline_frequency_margin"]
    goal = {
        "along": "maximize the mean amplitude of the sieve surface along the excitation direction (scaled by "
        "`along_reference`)",
        "max_transport": "maximize the material's mean transport velocity over the sieve points (throw solution (a), "
        "scaled by `transport_reference`)",
        "target_transport": "the least spread of the material's transport velocity over the surface at the mean "
        "transport velocity `transport_target` (throw solution (a))",
    }[s["formulation"]["objective"]["kind"]]
    lines = [
        f"# vsopt optimization: {s['name']}",
        "",
        f"Path: `{s['formulation']['path']}`. Objective: {goal}, with the weighted terms and limits of the config "
        "(README, *The design problem*). Config hash `" + s["meta"]["config_hash"] + "`.",
        "",
        "## Result",
        "",
        (
            "**Verified**: the re-simulated optimum agrees with the optimizer's prediction and clears the frequency margin"
            + (" and the particle simulation (b) confirms the material's transport." if "transport" in v else ".")
            if v["passed"]
            else "**FLAGGED**: the verification of the optimum failed; see the verification section"
            + (" and *The material*." if "transport" in v else ".")
        ),
        "",
        "| quantity | baseline | optimized |",
        "|---|---|---|",
    ]
    for key in AGGREGATES:
        m, fmt = METRICS[key], METRICS[key].table_fmt
        lines.append(f"| {m.heading} | {m.display(b['sieve'][key]):{fmt}} | {m.display(o['sieve'][key]):{fmt}} |")
    lines.append(
        f"| nearest natural frequency to the drive | {b['resonance_margin']['nearest_mode_hz']:.3f} Hz "
        f"({100 * b['resonance_margin']['relative']:.1f} %) | {o['resonance_margin']['nearest_mode_hz']:.3f} Hz "
        f"({100 * o['resonance_margin']['relative']:.1f} %) |"
    )
    m = bm["margin"]
    if m is not None:
        lines += [
            "",
            f"The baseline design {'meets' if bm['passed'] else '**violates**'} the {100 * m:.0f} % resonance margin "
            f"(nearest mode {100 * min(bm['relative_distance']):.1f} % from the drive); the optimized design "
            f"{'meets' if v['frequency_margin']['passed'] else '**violates**'} it "
            f"(eigen-analysis of the final design: nearest {100 * min(v['frequency_margin']['relative_distance']):.1f} %).",
        ]
    lines += [
        "",
        "## Design",
        "",
        "| variable | start | optimized | lower | upper | active bound |",
        "|---|---|---|---|---|---|",
    ]
    for n, d in s["design"].items():
        # as optimized.yaml writes it (mm, deg, kN/m; vsopt.config.units.WRITTEN_UNITS); summary.json stays SI
        shown, factor = WRITTEN_UNITS.get(d["unit"], (d["unit"], 1.0))
        cells = " | ".join(f"{d[k] * factor:.6g}" for k in ("start", "value", "lower", "upper"))
        lines.append(f"| {n} [{shown}] | {cells} | {d['active_bound'] or '-'} |")
    lines += [
        "",
        "## Solver",
        "",
        "| path | status | iterations | time [s] | objective | starts |",
        "|---|---|---|---|---|---|",
    ]
    for name, sv in s["solver"].items():
        lines.append(
            f"| {name} | {sv['status']} | {sv['iterations']} | {sv['time_s']:.3f} | {sv['objective']:.8g} | {len(sv['starts'])} |"
        )
    if "paths_difference" in s:
        pdiff = s["paths_difference"]
        lines += [
            "",
            f"Harmonic vs periodic optimum: objective differs by {pdiff['objective_rel']:.2e} (relative), the design by at most "
            f"{pdiff['design_scaled_max']:.2e} of its bound range, the along amplitude by {pdiff['along_mean_rel']:.2e}: "
            "the nonlinear terms the harmonic path leaves out move the optimum by this much.",
        ]
    lines += ["", *image(figures, "convergence", "convergence"), "## Verification", ""]
    d = v["differences"]
    lines += [
        "The optimized design was simulated from rest with the time integrator; the steady window's sieve metrics "
        "and an eigen-analysis were compared with the optimizer's prediction:",
        "",
        "| metric | predicted | simulated | difference |",
        "|---|---|---|---|",
        f"| mean along amplitude [mm] | {v['predicted']['along_mean'] * 1e3:.6f} | {v['simulated']['along_mean'] * 1e3:.6f} | {d['along_mean_rel']:.2e} (rel) |",
        f"| along spread | {v['predicted']['along_spread']:.6f} | {v['simulated']['along_spread']:.6f} | {d['along_spread_abs']:.2e} |",
        f"| transverse ratio | {v['predicted']['transverse_ratio_max']:.6f} | {v['simulated']['transverse_ratio_max']:.6f} | {d['transverse_ratio_max_abs']:.2e} |",
        f"| ellipticity | {v['predicted']['ellipticity_max']:.6f} | {v['simulated']['ellipticity_max']:.6f} | {d['ellipticity_max_abs']:.2e} |",
        "",
        f"Tolerances: {v['tolerances']['along_rtol']:g} relative (along), {v['tolerances']['ratio_atol']:g} absolute (ratios). "
        f"Metrics agree: {'yes' if v['metrics_agree'] else 'NO'}; frequency margin by eigen-analysis: "
        f"{'met' if v['frequency_margin']['passed'] else 'NOT met'}; angles within the limit: {'yes' if v['angles_within_limit'] else 'NO'}.",
        "",
        *section_markdown(stress_section(s)),
        *image(figures, "frequencies", "natural frequencies"),
        *section_markdown(material_section(s)),
        "## Sieve motion before and after",
        "",
        *image(figures, "sieve_baseline", "baseline"),
        *image(figures, "sieve_optimized", "optimized"),
        *(
            [
                "The interactive report: [report.html](report.html) (both machines in 3D, every mode, convergence, "
                "design within bounds).",
                "",
            ]
            if "html" in figures
            else []
        ),
        "`optimized.yaml` is the optimized design as a complete config: `vsopt run optimized.yaml` analyses it.",
        "",
    ]
    return "\n".join(lines)


def write_optimization(
    r: OptimizationResult, out_dir: str | Path, force: bool = False, figures: tuple[str, ...] = ("png", "html")
) -> Path:
    """Write the optimization's results folder whole (atomically; only over a folder vsopt wrote, unless
    ``force``); ``figures`` as for :func:`vsopt.report.write_analysis` (png: the static figures, html: report.html)."""
    summary = optimization_summary(r)
    with atomic_directory(out_dir, Owner.of_config("run", r.loaded), force) as tmp:
        write_json(tmp / "summary.json", summary)
        (tmp / "optimized.yaml").write_text(r.optimized_loaded.text, encoding="utf-8")
        np.savez_compressed(tmp / "timeseries.npz", **r.optimized.forced.arrays("optimized_forced"))
        jobs = {}
        if "html" in figures:
            from .optimization_html import write_optimization_html  # plotly and jinja2 only for a page

            jobs["html"] = lambda: write_optimization_html(r, summary, tmp / "report.html")
        if "png" in figures:
            jobs.update(
                {
                    "convergence": lambda: convergence(r, tmp / "convergence.png"),
                    "frequencies": lambda: frequencies(r, tmp / "natural_frequencies.png"),
                    "sieve_baseline": lambda: sieve_trajectories(r.baseline, tmp / "sieve_baseline.png", "baseline"),
                    "sieve_optimized": lambda: sieve_trajectories(
                        r.optimized, tmp / "sieve_optimized.png", "optimized"
                    ),
                }
            )
        drawn = render(jobs)  # in parallel where it can (vsopt.report.parallel)
        drawn = {
            k: drawn[k]
            for k in ("convergence", "frequencies", "sieve_baseline", "sieve_optimized", "html")
            if k in drawn
        }
        (tmp / "report.md").write_text(optimization_report(summary, drawn), encoding="utf-8")
    return Path(out_dir)
