"""The sensitivity report: sensitivity.json, CSV tables, figures, report.md and a self-contained report.html."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.metrics import METRICS
from ..report.backend import plt
from ..report.figures import few_ticks, fixed_layout, save_figure
from ..report.output import Owner, atomic_directory, write_atomic
from ..report.parallel import render
from ..report.summary import meta
from ..report.writing import to_jsonable, write_csv, write_json
from .run import SensitivityResult
from .units import sensitivity_units

KEY = ("along_mean", "transverse_ratio_max", "ellipticity_max", "along_spread")
#: Words for each output: the metric table's labels, and the natural frequencies by number.
LABEL = {
    **{k: METRICS[k].label for k in (*KEY, "objective")},
    **{f"f{i}": f"natural frequency {i}" for i in range(1, 7)},
}


def key_outputs(r: SensitivityResult) -> list[str]:
    return [*KEY, *(["objective"] if "objective" in r.local.outputs else []), "f2"]


def findings(r: SensitivityResult) -> list[str]:
    """Sentences written from the numbers: what dominates each key output."""
    out = []
    idx = r.sobol["indices"]
    for o in key_outputs(r):
        if o in idx:
            st = sorted(idx[o]["ST"].items(), key=lambda kv: -kv[1])[:3]
            out.append(
                f"The {LABEL[o]} varies mostly with "
                + ", ".join(f"{k} (total Sobol' index {v:.2f})" for k, v in st)
                + " over the ranges studied; its local elasticity is largest for "
                + ", ".join(f"{k} ({v:+.2f})" for k, v in r.local.top(o, 3))
                + "."
            )
    if r.objective_left_out is not None:
        out.append(r.objective_left_out)
    if r.optimum is not None:
        e = r.optimum.elasticities()["objective"]
        top = sorted(((k, v) for k, v in e.items() if v is not None), key=lambda kv: -abs(kv[1]))[:3]
        out.append(
            "At the optimum, the objective's elasticity to the fixed parameters is largest for "
            + ", ".join(f"{k} ({v:+.3f})" for k, v in top)
            + "."
        )
        if r.optimum.undetermined:
            out.append(
                "Not determined by the optimum (neither objective nor constraints depend on them there): "
                + ", ".join(r.optimum.undetermined)
                + "."
            )
    return out


def tornado_figure(r: SensitivityResult, output: str, top: int = 10):
    """The output's change with each parameter at the ends of its range, the ``top`` largest (a Figure)."""
    t = r.tornado[output]
    y0 = t["nominal"]
    rows = sorted(r.ranges.names, key=lambda n: -abs(t["high"][n] - t["low"][n]))[:top][::-1]
    fig, ax = plt.subplots(figsize=(7, 0.35 * len(rows) + 1.5))
    scale = 100 / abs(y0) if y0 else 1.0
    for i, n in enumerate(rows):
        lo, hi = (t["low"][n] - y0) * scale, (t["high"][n] - y0) * scale
        ax.barh(i, lo, color="C0", label="parameter at its low end" if i == 0 else None)
        ax.barh(i, hi, color="C3", label="parameter at its high end" if i == 0 else None)
    ax.set_yticks(range(len(rows)), rows)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel(f"change of the {LABEL[output]} [%]" if y0 else f"change of the {LABEL[output]}")
    ax.set_title(f"tornado: {LABEL[output]} (nominal {y0:.4g})")
    ax.legend(fontsize=8)
    few_ticks(ax.xaxis, 6)
    fixed_layout(fig, left=name_width(rows, 10), right=0.2, bottom=0.55, top=0.35)
    return fig


def name_width(names, fontsize: float) -> float:
    """Inches of margin for tick labels ``names`` left of an axes (the parameter table's short names; wide
    letters at 0.65 em each) and their ticks."""
    return 0.25 + 0.65 * fontsize / 72 * max(map(len, names), default=1)


def heatmap_figure(r: SensitivityResult):
    """The local elasticities, parameters by outputs (a Figure)."""
    loc = r.local
    outs = list(loc.outputs)
    pars = [p for p, u in zip(loc.parameters, loc.units) if u == "elasticity"]
    ip = [loc.parameters.index(p) for p in pars]
    E = np.nan_to_num(loc.normalized[:, ip].T)
    fig, ax = plt.subplots(figsize=(1 + 0.8 * len(outs), 0.32 * len(pars) + 1.8))
    lim = max(np.abs(E).max(), 1e-12)
    im = ax.imshow(E, cmap="RdBu_r", vmin=-lim, vmax=lim, aspect="auto")
    ax.set_xticks(range(len(outs)), [LABEL.get(o, o) for o in outs], rotation=45, ha="right")
    ax.set_yticks(range(len(pars)), pars)
    for i in range(len(pars)):
        for j in range(len(outs)):
            if abs(E[i, j]) >= 0.01:
                ax.text(j, i, f"{E[i, j]:.2f}", ha="center", va="center", fontsize=6)
    fig.colorbar(im, ax=ax, label="elasticity d ln y / d ln p")
    ax.set_title("local elasticities at the config's design")
    return fig


def sobol_figure(r: SensitivityResult):
    """First-order and total Sobol' indices of each key output with their intervals (a Figure)."""
    outs = [o for o in key_outputs(r) if o in r.sobol["indices"]]
    fig, axes = plt.subplots(len(outs), 1, figsize=(10, 2.4 * len(outs)), squeeze=False)
    names = list(r.ranges.names)
    x = np.arange(len(names))
    for ax, o in zip(axes[:, 0], outs):
        s = r.sobol["indices"][o]
        ax.bar(
            x - 0.2,
            [s["S1"][n] for n in names],
            0.4,
            yerr=[s["S1_conf"][n] for n in names],
            label="first order S1",
            capsize=2,
        )
        ax.bar(
            x + 0.2,
            [s["ST"][n] for n in names],
            0.4,
            yerr=[s["ST_conf"][n] for n in names],
            label="total ST",
            capsize=2,
        )
        ax.set_xticks(x, names, rotation=60, fontsize=7)
        ax.set_ylabel(LABEL.get(o, o), fontsize=8)
        few_ticks(ax.yaxis, 4)
        ax.grid(alpha=0.3, axis="y")
    axes[0, 0].legend(fontsize=8)
    axes[0, 0].set_title(
        f"Sobol' indices with {100 * r.settings.confidence:.0f} % bootstrap intervals "
        f"({r.sobol['samples']} evaluations)"
    )
    names_h = name_width(names, 7) * np.sin(np.radians(60))  # the names below each axes, turned by 60 deg
    fixed_layout(fig, left=0.85, right=0.15, bottom=names_h, top=0.35, hspace=names_h + 0.1)
    return fig


def morris_figure(r: SensitivityResult):
    """Morris' mu* against sigma for each key output (a Figure)."""
    outs = [o for o in key_outputs(r) if o in r.morris["indices"]]
    fig, axes = plt.subplots(1, len(outs), figsize=(3.3 * len(outs), 3.4), squeeze=False)
    for ax, o in zip(axes[0], outs):
        m = r.morris["indices"][o]
        mu, sg = np.array([m["mu_star"][n] for n in r.ranges.names]), np.array([m["sigma"][n] for n in r.ranges.names])
        ax.scatter(mu, sg, s=12)
        for k in np.argsort(-mu)[:4]:
            ax.annotate(r.ranges.names[k], (mu[k], sg[k]), fontsize=7)
        ax.set(xlabel="mu* (mean |elementary effect|)", ylabel="sigma (its spread)", title=LABEL.get(o, o))
        few_ticks(ax.xaxis, 4)
        few_ticks(ax.yaxis, 5)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Morris screening ({r.morris['trajectories']} trajectories)")
    # tick labels up to 8 characters (as the analysis figures' six panels) left of each axes
    fixed_layout(fig, left=1.0, right=0.2, bottom=0.55, top=0.75, wspace=1.05)
    return fig


def optimum_figure(r: SensitivityResult):
    """The optimum's elasticities to the fixed parameters (a Figure)."""
    e = r.optimum.elasticities()
    rows = ["objective", *r.optimum.solution.design.names]
    pars = [p for p in r.optimum.parameters if any(e[row].get(p) not in (None, 0.0) for row in rows)]
    E = np.array([[e[row].get(p) if e[row].get(p) is not None else np.nan for p in pars] for row in rows])
    fig, ax = plt.subplots(figsize=(0.45 * len(pars) + 2.5, 0.45 * len(rows) + 1.8))
    lim = max(np.nanmax(np.abs(E)) if np.isfinite(E).any() else 1.0, 1e-12)
    im = ax.imshow(np.nan_to_num(E), cmap="RdBu_r", vmin=-lim, vmax=lim, aspect="auto")
    ax.set_xticks(range(len(pars)), pars, rotation=60, fontsize=7)
    ax.set_yticks(range(len(rows)), rows)
    for i in range(len(rows)):
        for j in range(len(pars)):
            v = E[i, j]
            ax.text(
                j,
                i,
                "undet." if not np.isfinite(v) else (f"{v:.2f}" if abs(v) >= 0.005 else ""),
                ha="center",
                va="center",
                fontsize=6,
            )
    fig.colorbar(im, ax=ax, label="elasticity of the optimum")
    ax.set_title("how the optimum moves with the fixed parameters")
    return fig


def tables(r: SensitivityResult, folder: Path) -> list[str]:
    loc = r.local
    write_csv(
        folder / "elasticities.csv",
        ["parameter", "normalization", *loc.outputs],
        [[p, u, *loc.normalized[:, k]] for k, (p, u) in enumerate(zip(loc.parameters, loc.units))],
    )
    write_csv(
        folder / "tornado.csv",
        ["output", "parameter", "low", "high", "nominal", "y_at_low", "y_at_high"],
        [
            [o, n, lo, hi, t["nominal"], t["low"][n], t["high"][n]]
            for o, t in r.tornado.items()
            for n, (lo, hi) in zip(r.ranges.names, r.ranges.bounds)
        ],
    )
    for name, block, keys in (
        ("sobol.csv", r.sobol, ("S1", "S1_conf", "ST", "ST_conf")),
        ("morris.csv", r.morris, ("mu", "mu_star", "mu_star_conf", "sigma")),
    ):  # a row per (output, parameter): that parameter's indices of the output
        rows = [[o, n, *(s[k][n] for k in keys)] for o, s in block["indices"].items() for n in r.ranges.names]
        write_csv(folder / name, ["output", "parameter", *keys], rows)
    names = ["elasticities.csv", "tornado.csv", "sobol.csv", "morris.csv"]
    if r.optimum is not None:
        e = r.optimum.elasticities()
        d = r.optimum.as_dict()["derivatives_si"]
        write_csv(
            folder / "optimum.csv",
            ["quantity", "parameter", "normalized", "derivative_si"],
            [[q, p, e[q][p], d[q][p]] for q in e for p in r.optimum.parameters],
        )
        names.append("optimum.csv")
    return names


def summary(r: SensitivityResult) -> dict:
    """Every number of the sensitivity (SI), with its unit in ``units`` (dotted path -> unit)."""
    out = {
        "name": r.loaded.name,
        "settings": r.settings.model_dump(),
        "ranges": {n: list(b) for n, b in zip(r.ranges.names, r.ranges.bounds)},
        "local": r.local.as_dict(),
        "tornado": r.tornado,
        "sobol": r.sobol,
        "morris": r.morris,
        "optimum": r.optimum.as_dict() if r.optimum is not None else None,
        "findings": findings(r),
        "evaluation": r.evaluation,
        "time_s": r.seconds,
        "meta": meta(r.loaded.hash, r.loaded.source),
    }
    out["units"] = sensitivity_units(to_jsonable(out))  # as written: an undetermined (NaN) derivative is null
    return out


def markdown(r: SensitivityResult, s: dict, figures: list[str], csvs: list[str]) -> str:
    lines = [f"# vsopt sensitivity: {s['name']}", "", "## Main findings", ""]
    lines += [f"- {t}" for t in s["findings"]]
    lines += [
        "",
        f"Steady outputs from the harmonic solution of the linearized model; natural frequencies from the "
        f"eigen-analysis. Ranges: {', '.join(f'{n} [{lo:.4g}, {hi:.4g}]' for n, (lo, hi) in s['ranges'].items())}. "
        f"Samples evaluated by {s['evaluation']}.",
        "",
    ]
    for f in figures:
        lines += [f"![{f}]({f})", ""]
    lines += ["Tables: " + ", ".join(f"`{c}`" for c in csvs) + ", and every number in `sensitivity.json`.", ""]
    return "\n".join(lines)


def write_sensitivity(r: SensitivityResult, out_dir: str | Path, force: bool = False) -> Path:
    """Write the sensitivity report folder whole (atomically; only over a folder vsopt wrote, unless ``force``)."""
    s = summary(r)
    with atomic_directory(out_dir, Owner.of_config("sensitivity", r.loaded), force, keep=()) as tmp:
        jobs = {
            "elasticities": lambda: save_figure(heatmap_figure(r), tmp / "elasticities.png"),
            "sobol": lambda: save_figure(sobol_figure(r), tmp / "sobol.png"),
            "morris": lambda: save_figure(morris_figure(r), tmp / "morris.png"),
        }
        if r.optimum is not None:
            jobs["optimum"] = lambda: save_figure(optimum_figure(r), tmp / "optimum.png")
        for o in key_outputs(r):
            jobs[f"tornado_{o}"] = lambda o=o: save_figure(tornado_figure(r, o), tmp / f"tornado_{o}.png")
        drawn = render(jobs)  # in parallel where it can (vsopt.report.parallel)
        order = [f"tornado_{o}" for o in key_outputs(r)] + ["elasticities", "sobol", "morris", "optimum"]
        figures = [drawn[k] for k in order if k in drawn]
        csvs = tables(r, tmp)
        write_json(tmp / "sensitivity.json", to_jsonable(s))
        md = markdown(r, s, figures, csvs)
        (tmp / "report.md").write_text(md, encoding="utf-8")
        from ..report.sensitivity_html import sensitivity_html  # plotly and jinja2 only for the page

        write_atomic(tmp / "report.html", sensitivity_html(s, figures, tmp, LABEL).encode("utf-8"))
    return Path(out_dir)
