"""Figures of the material on the sieve (issue 13); plotting only, the numbers come from the analysis."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

from ..analysis.material.deck import KV_ONE_PERIOD, REGIMES, regime_map
from ..analysis.pipeline import AnalysisResult
from .figures import ShownFigure, save_figure


def _chosen_points(points) -> list[int]:
    """The points of least and largest throw index and the one nearest the centre."""
    kv = np.array([p.throw_index for p in points])
    centre = int(np.argmin([np.linalg.norm(p.point) for p in points]))
    return list(dict.fromkeys([int(np.argmin(kv)), centre, int(np.argmax(kv))]))


def particle_paths(r: AnalysisResult, path: Path) -> str:
    """The particle's path over one period beside the deck point's (method b)."""
    pts = r.material.surface.points
    chosen = _chosen_points(pts)
    fig = ShownFigure(figsize=(4.2 * len(chosen), 7))
    axes = fig.subplots(2, len(chosen), squeeze=False)
    T = 2 * np.pi / r.params.omega
    for col, k in enumerate(chosen):
        p = pts[k]
        res = p.particle
        tt = res.path_t / T
        ax = axes[0, col]
        ax.plot(tt, res.path_deck[:, 0] * 1e3, "k-", lw=1.0, label="deck")
        ax.plot(tt, res.path_particle[:, 0] * 1e3, "C3-", lw=1.2, label="particle")
        ax.set(
            xlabel="t / T",
            ylabel="normal position x [mm]",
            title=f"y = {p.point[1] * 1e3:.0f}, z = {p.point[2] * 1e3:.0f} mm: Kv = {p.throw_index:.3f}\n"
            f"{p.regime}, flight {res.flight_fraction:.3f} T",
        )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax = axes[1, col]
        ax.plot(res.path_deck[:, 1] * 1e3, res.path_deck[:, 0] * 1e3, "k-", lw=1.0, label="deck")
        ax.plot(res.path_particle[:, 1] * 1e3, res.path_particle[:, 0] * 1e3, "C3-", lw=1.2, label="particle")
        ax.set(
            xlabel="along the deck y [mm]",
            ylabel="normal x [mm]",
            title=f"transport {res.speed * 1e3:.1f} mm/s (advance over one period)",
        )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("one period of the steady motion: particle (event-driven simulation, method b) and deck point")
    return save_figure(fig, path)


def transport_surface(r: AnalysisResult, path: Path) -> str:
    """Transport velocity (arrows, colour: speed) and throw index over the sifting surface."""
    pts = r.material.surface.points
    y = np.array([p.point[1] for p in pts])
    z = np.array([p.point[2] for p in pts])
    v = np.array([p.transport for p in pts])
    speed = np.linalg.norm(v, axis=1)
    kv = np.array([p.throw_index for p in pts])
    fig = ShownFigure(figsize=(11, 4.8))
    axes = fig.subplots(1, 2)
    sc = axes[0].scatter(y, z, c=speed * 1e3, s=160, cmap="viridis")
    if speed.max() > 0:
        axes[0].quiver(y, z, v[:, 0], v[:, 1], color="w", angles="xy", pivot="middle")
    fig.colorbar(sc, ax=axes[0], label="transport speed [mm/s] (method b)")
    axes[0].set(xlabel="y [m] (body)", ylabel="z [m] (body)", title="transport velocity along the deck")
    sc = axes[1].scatter(y, z, c=kv, s=160, cmap="coolwarm")
    for p in pts:
        axes[1].annotate(p.regime[0], (p.point[1], p.point[2]), ha="center", va="center", fontsize=7)
    fig.colorbar(sc, ax=axes[1], label="throw index Kv")
    axes[1].set(
        xlabel="y [m] (body)", ylabel="z [m] (body)", title="throw index (r resting, s sliding, t throw, l long flight)"
    )
    for ax in axes:
        ax.set_aspect("equal")
    agg = r.material.surface.aggregates()["transport_velocity"]
    spread = "n/a" if agg["spread"] is None else f"{agg['spread']:.3f}"
    fig.suptitle(f"material on the sieve: mean transport {agg['mean'] * 1e3:.2f} mm/s, spread {spread}")
    return save_figure(fig, path)


def regime_map_figure(r: AnalysisResult, path: Path) -> str:
    """Kv against beta and stroke for a straight path along the excitation, the design marked."""
    surf = r.material.surface
    deck, omega = surf.deck, r.params.omega
    stroke = surf.machine["stroke"]
    top = max(3 * stroke, 2 * KV_ONE_PERIOD * deck.g_normal / omega**2 * 1.3)
    betas = np.radians(np.linspace(0.5, 90, 60))
    strokes = np.linspace(top / 80, top, 60)
    kv, reg = regime_map(deck, omega, betas, strokes)
    fig = ShownFigure(figsize=(8, 5.5))
    ax = fig.subplots()
    cmap = matplotlib.colormaps["Pastel1"].resampled(len(REGIMES))
    ax.pcolormesh(np.degrees(betas), strokes * 1e3, reg, cmap=cmap, vmin=-0.5, vmax=len(REGIMES) - 0.5, shading="auto")
    cs = ax.contour(np.degrees(betas), strokes * 1e3, kv, levels=[1.0, 2.0, KV_ONE_PERIOD], colors="k", linewidths=0.8)
    ax.clabel(cs, fmt={1.0: "Kv = 1", 2.0: "Kv = 2", KV_ONE_PERIOD: "Kv = 3.30"}, fontsize=8)
    for i, name in enumerate(REGIMES):
        ax.plot([], [], "s", color=cmap(i), label=name, markersize=10)
    kvs = [p.throw_index for p in surf.points]
    ax.plot(
        np.degrees(r.params.beta),
        stroke * 1e3,
        "r*",
        markersize=14,
        label=f"design: stroke {stroke * 1e3:.3f} mm, Kv {min(kvs):.3f} to {max(kvs):.3f} over the surface",
    )
    ax.set(
        xlabel="beta [deg]",
        ylabel="stroke [mm]",
        title=f"regime map (straight path; deck at {np.degrees(deck.inclination):.1f} deg, mu = {deck.friction:g})",
    )
    ax.legend(fontsize=8, loc="upper left")
    return save_figure(fig, path)


def process_figure_jobs(r: AnalysisResult, folder: Path) -> dict:
    """The drawings of the material on the sieve, as jobs for :func:`vsopt.report.parallel.render`."""
    return {
        "particle_paths": lambda: particle_paths(r, folder / "particle_paths.png"),
        "transport_surface": lambda: transport_surface(r, folder / "transport_surface.png"),
        "regime_map": lambda: regime_map_figure(r, folder / "regime_map.png"),
    }
