"""A study's outputs: cases.csv, summary.json, plots against the swept parameter, report.md."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from ..analysis.metrics import DESIGN_METRICS, METRICS, column
from ..config.schema import PROCESS_VARIABLES
from ..model.parameters import PARAMETER_UNITS
from ..report.backend import plt
from ..report.figures import save_figure
from ..report.output import write_atomic
from ..report.units import config_key_unit, units_block
from ..report.writing import to_jsonable
from .pareto import CRITERIA, pareto_mask
from .runner import StudyRun
from .transport_plot import has_transport, plot_transport, transport_table

#: The metric columns of cases.csv (named, unit and label from :data:`vsopt.analysis.metrics.METRICS`).
CASE_METRICS = (
    *DESIGN_METRICS,
    "foundation_force_N",
    "transmissibility",
    "isolation_ratio_min",
    "passage_force_N",
    "passage_amplitude_m",
    "objective",
    "verified",
)


def _display(key: str, value):
    """Angles in degrees for plots and tables; everything else SI."""
    name = key.rsplit(".", 1)[-1]
    unit = PROCESS_VARIABLES.get(name) or PARAMETER_UNITS.get(name, "")
    if value is not None and unit == "rad":
        return float(np.degrees(value)), "deg"
    return value, unit


def case_table(run: StudyRun) -> tuple[list[str], list[dict]]:
    cases = {c.id: c for c in run.study.cases}
    keys = sorted({k for c in run.study.cases for k in c.overrides})
    design = sorted({n for r in run.rows if r["result"] for n in r["result"].get("design", {})})
    header = [
        "id",
        "status",
        "overrides",
        *keys,
        *CASE_METRICS,
        *[f"f{i + 1}_hz" for i in range(6)],
        *[f"design.{n}" for n in design],
        "seconds",
        "session",
        "missed",
        "error",
    ]
    if run.study.study.pareto:
        header.insert(header.index("status") + 1, "pareto")
    rows = []
    for r in run.rows:
        res = r["result"] or {}
        m = res.get("metrics", {})
        row = {
            "id": r["id"],
            "status": r["status"],
            "overrides": json.dumps(r["overrides"], sort_keys=True),
            "seconds": r["seconds"],
            "session": r["session"],
            "error": (r["error"] or "").splitlines()[0] if r["error"] else "",
        }
        row.update({k: cases[r["id"]].values.get(k) for k in keys})
        row.update({k: m.get(k) for k in CASE_METRICS})
        row.update({f"f{i + 1}_hz": f for i, f in enumerate(m.get("natural_frequencies_hz", []))})
        row.update({f"design.{n}": v for n, v in res.get("design", {}).items()})
        # an infeasible case: the limits its closest design misses, relative excess
        row["missed"] = "; ".join(f"{k} {v:.4g}" for k, v in res.get("missed", {}).items())
        rows.append(row)
    if run.study.study.pareto:
        for row, on in zip(rows, pareto_mask(rows, run.study.study.pareto)):
            row["pareto"] = on  # True on the front, False dominated, None not taking part
    return header, rows


def column_unit(key: str) -> str | None:
    """The SI unit of a case-table column, or None for text and flags (id, status, verified ...): a metric's
    from the metric table, a design variable's (``design.kz``, ``optimize.variables.kz.upper``) its
    parameter's, an override's the config schema's."""
    parts = key.split(".")
    if key in METRICS:
        return METRICS[key].unit
    if parts[0] == "design":
        return PARAMETER_UNITS.get(parts[-1])
    if len(parts) > 1:
        return config_key_unit(tuple(parts))
    if key.endswith("_hz"):
        return "Hz"
    return "s" if key == "seconds" else None


def csv_header(header: list[str]) -> list[str]:
    """cases.csv's header: every numeric column with its unit, ``along_mean [m]``; text columns bare."""
    return [k if column_unit(k) is None else column(k, column_unit(k)) for k in header]


def study_summary(run: StudyRun, rows: list[dict]) -> dict:
    """The study's summary.json: counts, timing, statistics and every case, with a ``units`` block (``rows``:
    :func:`case_table`'s, built once per write: its Pareto marking compares every pair of cases)."""
    out = _study_summary(run, rows)
    out["units"] = units_block(out)
    return out


def _study_summary(run: StudyRun, table_rows: list[dict]) -> dict:
    rows = run.rows
    worker_s = sum(r["seconds"] or 0 for r in rows if r["session"] == run.session)
    build_s = sum(r["build_seconds"] or 0 for r in rows if r["session"] == run.session)
    return {
        "name": run.study.name,
        "study": run.study.source,
        "base": run.study.base.source,
        "mode": run.study.cases[0].mode if run.study.cases else None,
        "counts": {
            "cases": len(run.study.cases),
            "stored": len(rows),
            "ok": sum(r["status"] == "ok" for r in rows),
            "infeasible": len(run.infeasible),
            "failed": len(run.failed),
            "ran_this_session": run.ran,
            "skipped_this_session": run.skipped,
        },
        "stale_ids": run.stale,
        "session": run.session,
        "executor": {"kind": run.executor, "workers": run.workers},
        "timing": {
            "wall_s": run.seconds,
            "worker_s": worker_s,
            "build_s": build_s,
            "build_share": build_s / worker_s if worker_s > 0 else None,
            "cases_per_s": run.ran / run.seconds if run.seconds > 0 and run.ran else None,
        },
        "statistics": metric_statistics(run),
        **({"pareto": pareto_summary(run, table_rows)} if run.study.study.pareto else {}),
        "cases": [
            {
                "id": r["id"],
                "overrides": r["overrides"],
                "status": r["status"],
                "error": r["error"],
                "attempts": r["attempts"],
                "session": r["session"],
                **(r["result"] or {}),
            }
            for r in rows
        ],
    }


def metric_statistics(run: StudyRun) -> dict:
    """Mean, spread and range of each metric over the study's successful cases."""
    vals = {
        k: [r["metrics"][k] for _, r in _ok(run) if r.get("metrics", {}).get(k) is not None] for k in DESIGN_METRICS
    }
    out = {}
    for k, v in vals.items():
        if v:
            a = np.asarray(v, dtype=float)
            out[k] = {
                "mean": a.mean(),
                "std": a.std(ddof=1) if a.size > 1 else 0.0,
                "min": a.min(),
                "p05": np.percentile(a, 5),
                "p95": np.percentile(a, 95),
                "max": a.max(),
            }
    return out


def _swept_key(run: StudyRun):
    keys = [k for k, v in run.study.study.grid.items() if len(v) > 1]
    return keys[0] if len(keys) == 1 and not run.study.study.samples else None


def _ok(run):
    cases = {c.id: c for c in run.study.cases}
    return [(cases[r["id"]], r["result"]) for r in run.rows if r["status"] == "ok" and r["result"]]


def plot_sweep(run: StudyRun, key: str, folder: Path) -> list[str]:
    """Metrics and design against the swept parameter; a failed case leaves a gap and a red cross, an
    infeasible one (no design meets the limits) a gap and a grey square."""
    results = {r["id"]: (r["result"] if r["status"] == "ok" else None) for r in run.rows}
    cases = sorted((c for c in run.study.cases if c.id in results), key=lambda c: c.values.get(key) or 0)
    if not any(results[c.id] for c in cases):
        return []
    x = np.array([_display(key, c.values.get(key))[0] for c in cases], dtype=float)
    status = {r["id"]: r["status"] for r in run.rows}
    failed = np.array([status[c.id] == "failed" for c in cases])
    infeasible = np.array([status[c.id] == "infeasible" for c in cases])
    xl = f"{key} [{_display(key, 0.0)[1]}]"

    def series(get):
        return np.array([get(results[c.id]) if results[c.id] else np.nan for c in cases], dtype=float)

    def mark_failed(ax):
        if failed.any():
            ax.plot(x[failed], np.full(failed.sum(), ax.get_ylim()[0]), "x", color="C3", ms=9, label="failed case")
        if infeasible.any():
            ax.plot(
                x[infeasible],
                np.full(infeasible.sum(), ax.get_ylim()[0]),
                "s",
                color="0.45",
                ms=7,
                label="infeasible case",
            )

    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)

    def shown(k):  # a case stored before a metric existed (or was renamed) leaves a gap, not a KeyError
        return series(lambda r: METRICS[k].display(r["metrics"].get(k, np.nan)))

    for ax, k in (
        (axes[0, 0], "along_mean"),
        (axes[1, 0], "nearest_mode_relative"),
        (axes[1, 1], "direction_error_max"),
    ):
        ax.plot(x, shown(k), "o-")
        ax.set_ylabel(METRICS[k].heading)
    for k, mk, label in (
        ("transverse_ratio_max", "o-", "transverse ratio"),
        ("ellipticity_max", "s-", "ellipticity"),
        ("along_spread", "^-", "along spread"),
    ):
        axes[0, 1].plot(x, shown(k), mk, label=label)
    axes[0, 1].set_ylabel("largest over the surface")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        mark_failed(ax)
    axes[0, 1].legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel(xl)
    fig.suptitle(f"{run.study.name}: sieve motion of each case against {key}")
    names = [save_figure(fig, folder / "metrics_vs_sweep.png")]
    design = sorted({n for r in results.values() if r for n in r.get("design", {})})
    if design:
        fig, axes = plt.subplots(1, len(design), figsize=(3.2 * len(design), 3.6), squeeze=False)
        for ax, n in zip(axes[0], design):
            v = series(lambda r, n=n: _display(n, r["design"].get(n))[0])
            ax.plot(x, v, "o-")
            ax.ticklabel_format(axis="y", useOffset=False, style="plain")
            span = np.nanmax(v) - np.nanmin(v)
            if span <= 1e-6 * np.nanmax(np.abs(v)):  # a bound held in every case: no offset noise
                mid = np.nanmean(v)
                ax.set_ylim(mid - 0.05 * abs(mid), mid + 0.05 * abs(mid))
            ax.set_title(f"{n} [{_display(n, 0.0)[1]}]", fontsize=10)
            ax.set_xlabel(xl)
            ax.grid(alpha=0.3)
            mark_failed(ax)
        fig.suptitle(f"{run.study.name}: optimal design against {key}")
        names.append(save_figure(fig, folder / "design_vs_sweep.png"))
    return names


def pareto_summary(run: StudyRun, rows: list[dict]) -> dict:
    """The criteria and the ids of the non-dominated cases (``rows``: :func:`case_table`'s)."""
    return {
        "criteria": dict(run.study.study.pareto),
        "front": [r["id"] for r in rows if r.get("pareto")],
        "dominated": [r["id"] for r in rows if r.get("pareto") is False],
        "method": "non-dominated among the verified cases, every criterion at once (vsopt.study.pareto)",
    }


def plot_pareto(run: StudyRun, rows: list[dict], folder: Path) -> list[str]:
    """Every pair of the ``pareto:`` criteria, the non-dominated cases (over all criteria) filled."""
    crit = run.study.study.pareto
    part = [r for r in rows if r.get("pareto") is not None]
    if not part:
        return []
    names = list(crit)
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]
    ncol = min(3, len(pairs))
    nrow = -(-len(pairs) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 4.0 * nrow), squeeze=False)
    front = np.array([bool(r["pareto"]) for r in part])
    for ax, (a, b) in zip(axes.ravel(), pairs):
        (la, fa), (lb, fb) = CRITERIA[a], CRITERIA[b]
        x = np.array([r[a] * fa for r in part])
        y = np.array([r[b] * fb for r in part])
        ax.plot(x[~front], y[~front], "o", mfc="none", color="0.5", label="dominated")
        ax.plot(x[front], y[front], "o", color="C3", label="non-dominated")
        for xi, yi, r in zip(x, y, part):
            ax.annotate(r["id"][:6], (xi, yi), fontsize=6, xytext=(3, 3), textcoords="offset points", color="0.35")
        ax.set_xlabel(f"{la} ({crit[a]})", fontsize=8)
        ax.set_ylabel(f"{lb} ({crit[b]})", fontsize=8)
        ax.ticklabel_format(useOffset=False, style="plain")
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(pairs) :]:
        ax.set_visible(False)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(
        f"{run.study.name}: {front.sum()} of {len(part)} verified cases non-dominated over "
        + ", ".join(f"{n} ({s})" for n, s in crit.items()),
        fontsize=10,
    )
    fig.tight_layout()
    return [save_figure(fig, folder / "pareto.png")]


def plot_histograms(run: StudyRun, folder: Path) -> list[str]:
    ok = _ok(run)
    if not ok:
        return []
    nominal = next((r for c, r in ok if not c.overrides), None)
    keys = (
        "along_mean",
        "transverse_ratio_max",
        "ellipticity_max",
        "along_spread",
        "nearest_mode_relative",
        "direction_error_max",
    )
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for ax, k in zip(axes.ravel(), keys):
        s, label = METRICS[k].scale, METRICS[k].heading
        vals = [r["metrics"][k] * s for c, r in ok if c.overrides and r["metrics"].get(k) is not None]
        ax.hist(vals, bins=min(30, max(5, len(vals) // 4)), color="C0", alpha=0.8)
        if nominal is not None and nominal["metrics"].get(k) is not None:
            ax.axvline(nominal["metrics"][k] * s, color="C3", lw=1.5, label="nominal")
            ax.legend(fontsize=8)
        ax.set_xlabel(label)
    fig.suptitle(f"{run.study.name}: {sum(1 for c, _ in ok if c.overrides)} sampled cases")
    return [save_figure(fig, folder / "histograms.png")]


def study_report(run: StudyRun, summary: dict, figures: list[str], table: tuple[list[str], list[dict]]) -> str:
    c = summary["counts"]
    t = summary["timing"]
    lines = [
        f"# vsopt study: {summary['name']}",
        "",
        f"Base config `{summary['base']}`, mode `{summary['mode']}`, {c['cases']} cases: {c['ok']} ok, "
        f"{c['infeasible']} infeasible (no design meets the limits), "
        f"{c['failed']} failed, {c['cases'] - c['stored']} not finished. This session ran {c['ran_this_session']} "
        f"(skipped {c['skipped_this_session']} finished earlier) on a {summary['executor']['kind']} with "
        f"{summary['executor']['workers']} workers in {t['wall_s']:.1f} s"
        + (
            f"; {100 * t['build_share']:.0f} % of the workers' time went into building models and NLPs."
            if t["build_share"] is not None
            else "."
        ),
        "",
    ]
    if run.stale:
        lines += [
            f"Stored cases that no longer belong to the study (their content changed or they were removed): "
            f"{', '.join(run.stale)}.",
            "",
        ]
    for f in figures:
        lines += [f"![{f}]({f})", ""]
    st = summary["statistics"]
    if st:
        lines += ["| metric (ok cases) | mean | std | min | 5 % | 95 % | max |", "|---|---|---|---|---|---|---|"]
        for k, v in st.items():
            cells = (f"{METRICS[k].display(v[q]):.5g}" for q in ("mean", "std", "min", "p05", "p95", "max"))
            lines.append(f"| {METRICS[k].heading} | " + " | ".join(cells) + " |")
        lines.append("")
    header, rows = table
    keys = [k for k in header if k.startswith(("parameters.", "drive.", "optimize."))]
    cols = [
        "id",
        *keys,
        "status",
        "along_mean",
        "transverse_ratio_max",
        "ellipticity_max",
        "along_spread",
        "nearest_mode_relative",
    ]
    if len(rows) <= 60:
        lines += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for r in rows:
            cells = []
            for k in cols:
                v = r.get(k)
                if k in keys:
                    v = _display(k, v)[0]
                cells.append(f"{v:.5g}" if isinstance(v, float) else ("-" if v is None else str(v)))
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    if run.study.study.pareto and "pareto" in summary:
        crit = run.study.study.pareto
        lines += [
            "## Pareto front",
            "",
            f"Non-dominated over {', '.join(f'{n} ({s})' for n, s in crit.items())}: no other verified case is at "
            f"least as good in every criterion and better in one ({len(summary['pareto']['front'])} of "
            f"{len(summary['pareto']['front']) + len(summary['pareto']['dominated'])}).",
            "",
        ]
        cols = ["id", *keys, *crit]
        lines += ["| " + " | ".join(cols) + " | front |", "|" + "---|" * (len(cols) + 1)]
        for r in sorted((r for r in rows if r.get("pareto") is not None), key=lambda r: not r["pareto"]):
            shown = [_display(k, r.get(k))[0] for k in keys] + [r[k] for k in crit]
            cells = [r["id"], *("-" if v is None else f"{v:.5g}" for v in shown)]
            lines.append("| " + " | ".join(cells) + f" | {'yes' if r['pareto'] else 'no'} |")
        lines.append("")
    if run.infeasible:
        lines += [
            "## Infeasible cases",
            "",
            "No design within the bounds meets every limit: every start of the case ended at a point of local "
            "infeasibility. The closest design found (smallest worst excess) misses:",
            "",
        ]
        for r in run.infeasible:
            res = r["result"] or {}
            miss = ", ".join(f"{k} by {100 * v:.3g} %" for k, v in res.get("missed", {}).items())
            lines.append(f"- `{r['id']}` {json.dumps(r['overrides'])}: {miss} ({res.get('starts')} starts)")
        lines.append("")
    if run.failed:
        lines += ["## Failed cases", ""]
        lines += [
            f"- `{r['id']}` {json.dumps(r['overrides'])}: {(r['error'] or '').splitlines()[0]}" for r in run.failed
        ]
        lines.append("")
    return "\n".join(lines)


def write_study(run: StudyRun) -> None:
    folder = run.out_dir
    folder.mkdir(parents=True, exist_ok=True)
    header, rows = case_table(run)  # once: the summary, cases.csv, the figures and both reports read it
    summary = study_summary(run, rows)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=header, extrasaction="ignore")
    w.writerow(dict(zip(header, csv_header(header))))
    w.writerows(rows)
    write_atomic(folder / "cases.csv", buf.getvalue().encode())
    write_atomic(folder / "summary.json", (json.dumps(to_jsonable(summary), indent=2, allow_nan=False) + "\n").encode())
    key = _swept_key(run)
    figures = plot_sweep(run, key, folder) if key else plot_histograms(run, folder) if run.study.study.samples else []
    if run.study.study.pareto:
        figures += plot_pareto(run, rows, folder)
    text = study_report(run, summary, figures, (header, rows))
    if has_transport(run):  # the material's transport (issue 13): against the two swept keys
        transport_figures = plot_transport(run, folder, _display)
        figures += transport_figures
        text += "\n" + "\n".join([*(f"![{f}]({f})\n" for f in transport_figures), *transport_table(run, _display)])
    write_atomic(folder / "report.md", text.encode())
    from ..report.study_html import study_html  # plotly and jinja2 only for the page

    swept = (key, f"{key} [{_display(key, 0.0)[1]}]", _display(key, 1.0)[0]) if key else None
    c = summary["counts"]
    counts = ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in c.items() if isinstance(v, int))
    pareto = [(n, CRITERIA[n][0], CRITERIA[n][1], s) for n, s in run.study.study.pareto.items()] or None
    write_atomic(folder / "report.html", study_html(run.study.name, header, rows, counts, swept, pareto).encode())
