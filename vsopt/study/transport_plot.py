"""A study of the material's transport (issue 13): the best transport and its spread against two swept keys.

The first swept key is the abscissa (beta, if swept), the second gives one line per value (the inclination).
Every optimum with a transport result is drawn: filled where the particle simulation (b) verified it, open
where (b) disagrees beyond the tolerance (the optimum stands, its transport by (a) is not confirmed); (b)'s own
mean speed is drawn dashed beside (a)'s. An infeasible case (no design reaches the Kv band) is a grey square
on the axis, a case that failed otherwise a red cross.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..report.backend import plt  # the one place vsopt chooses matplotlib's backend
from ..report.figures import save_figure


def _material(row) -> dict | None:
    res = row["result"] or {}
    m = res.get("material")
    return m if m and "transport_mean" in m else None


def has_transport(run) -> bool:
    return any(_material(r) for r in run.rows)


def plot_transport(run, folder: Path, display) -> list[str]:
    """transport_vs_sweep.png; ``display(key, value) -> (shown value, unit)`` (degrees for angles)."""
    grid = run.study.study.grid
    keys = sorted((k for k, v in grid.items() if len(v) > 1), key=lambda k: (k != "parameters.beta", -len(grid[k])))
    if not keys:
        return []
    xkey = keys[0]
    lkey = keys[1] if len(keys) > 1 else None
    cases = {c.id: c for c in run.study.cases}
    rows = [r for r in run.rows if r["id"] in cases]
    groups = sorted({cases[r["id"]].values.get(lkey) for r in rows}, key=lambda v: (v is None, v)) if lkey else [None]
    xu, lu = display(xkey, 0.0)[1], (display(lkey, 0.0)[1] if lkey else "")
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    for j, g in enumerate(groups):
        color = f"C{j}"
        label = f"{lkey.rsplit('.', 1)[-1]} = {display(lkey, g)[0]:.4g} {lu}" if lkey else "optimum"
        mine = sorted(
            (r for r in rows if not lkey or cases[r["id"]].values.get(lkey) == g),
            key=lambda r: cases[r["id"]].values.get(xkey),
        )
        x = np.array([display(xkey, cases[r["id"]].values.get(xkey))[0] for r in mine], dtype=float)
        mats = [_material(r) for r in mine]

        def series(k, scale=1.0, mats=mats):
            return np.array([np.nan if m is None or m.get(k) is None else m[k] * scale for m in mats], dtype=float)

        verified = np.array([m is not None and bool(m["transport_verified"]) for m in mats])
        unverified = np.array([m is not None and not m["transport_verified"] for m in mats])
        for ax, ka, kb, scale in (
            (axes[0], "transport_mean", "transport_mean_speed_b", 1e3),
            (axes[1], "transport_spread", "transport_spread_b", 1.0),
        ):
            ya, yb = series(ka, scale), series(kb, scale)
            ax.plot(x, ya, "-", color=color, label=f"{label}: (a), the NLP's")
            ax.plot(x, yb, "--", color=color, alpha=0.7, label=f"{label}: (b)")
            ax.plot(x[verified], ya[verified], "o", color=color)
            ax.plot(x[unverified], ya[unverified], "o", mfc="white", color=color)
        axes[2].plot(x, series("transport_rel_max", 100), "o-", color=color, label=label)
        for ax in axes:
            bad = {"infeasible": ("s", "0.45"), "failed": ("x", "C3")}
            for status, (mk, c) in bad.items():
                sel = np.array([r["status"] == status and _material(r) is None for r in mine])
                if sel.any():
                    ax.plot(
                        x[sel],
                        np.zeros(sel.sum()),
                        mk,
                        color=c,
                        ms=8,
                        label=f"{status} case" if j == 0 and ax is axes[0] else None,
                    )
    tol = run.study.base.config.optimize.verification.transport_rtol
    axes[2].axhline(100 * tol, color="C3", lw=1, ls=":", label=f"tolerance {100 * tol:g} %")
    axes[0].set_ylabel("mean transport velocity [mm/s]")
    axes[1].set_ylabel("transport spread (max - min)/mean")
    axes[2].set_ylabel("(b) vs (a), worst point [%]")
    for ax in axes:
        ax.set_xlabel(f"{xkey} [{xu}]")
        ax.grid(alpha=0.3)
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=7)
    fig.suptitle(
        f"{run.study.name}: best transport (filled: verified by (b); open: (b) disagrees) against {xkey}"
        + (f" and {lkey}" if lkey else ""),
        fontsize=10,
    )
    fig.tight_layout()
    return [save_figure(fig, folder / "transport_vs_sweep.png")]


def transport_table(run, display) -> list[str]:
    """report.md's table of the material per case: (a)'s transport and spread, (b)'s, the worst (b) vs (a), verdict."""
    cases = {c.id: c for c in run.study.cases}
    keys = [k for k, v in run.study.study.grid.items() if len(v) > 1]
    lines = [
        "## The material's transport",
        "",
        (
            "Per case: the optimum's mean transport velocity and spread by the throw solution (a) inside the NLP, by the "
            "particle simulation (b) on the same motion, the worst point's relative difference, and whether (b) verifies "
            "the optimum (the tolerance and the physics: the optimization report's *The material*)."
        ),
        "",
        (
            "| id | "
            + " | ".join(f"{k} [{display(k, 0.0)[1]}]" for k in keys)
            + " | status | Kv | transport (a) [mm/s] | spread (a) | transport (b) [mm/s] | spread (b) | (b) vs (a) | verified by (b) |"
        ),
        "|---|" + "---|" * len(keys) + "---|---|---|---|---|---|---|---|",
    ]

    def f(v, scale=1.0, fmt=".4g"):
        return "-" if v is None else f"{v * scale:{fmt}}"

    for r in run.rows:
        if r["id"] not in cases:
            continue
        m = _material(r) or {}
        vals = " | ".join(f"{display(k, cases[r['id']].values.get(k))[0]:.4g}" for k in keys)
        kv = f"{m['throw_index_min']:.3f}-{m['throw_index_max']:.3f}" if m else "-"
        lines.append(
            f"| {r['id']} | {vals} | {r['status']} | {kv} | {f(m.get('transport_mean'), 1e3)} | "
            f"{f(m.get('transport_spread'))} | {f(m.get('transport_mean_speed_b'), 1e3)} | {f(m.get('transport_spread_b'))} | "
            f"{f(m.get('transport_rel_max'), 100, '.3g') + ' %' if m else '-'} | "
            f"{('yes' if m['transport_verified'] else 'NO') if m else '-'} |"
        )
    return [*lines, ""]
