"""Benchmark: the report figures' lines drawn from every sample against the same decimated to the pixel columns.

The alternative a user would pick to draw a 10,001-sample record faster: each line reduced to its minimum and
maximum in every pixel column of its axes (vsopt.report.plots.min_max_line, the interactive page's decimation,
with two buckets a column) before matplotlib draws it. Both are drawn as the report does (figures.png), best of
``--repeat``, in one process; the pixels of the two PNGs are compared (how many differ, by how much).

    python benchmarks/bench_figures.py [--repeat N]

Measured when the analysis figures were made fast (README "Whole commands"): the decimated figure was no faster,
because matplotlib's Agg backend already simplifies a path to the pixels it covers (path.simplify); what costs
is the axes, their ticks and their text, so the figures draw every sample.
"""

from __future__ import annotations

import argparse
import io
import sys
import time
from pathlib import Path

import numpy as np
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the shared load line beside it
from bench_simulation import load  # noqa: E402

from vsopt.analysis.pipeline import run_analysis  # noqa: E402
from vsopt.config import load_config  # noqa: E402
from vsopt.report.figures import DPI, png, six_panels, time_history_figure  # noqa: E402
from vsopt.report.plots import min_max_line  # noqa: E402
from vsopt.report.units import SCALE  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def decimated_figure(ts, title: str, buckets: int):
    """The time history figure (the same six panels) with each line its min and max in ``buckets`` buckets."""
    return six_panels(
        title, "time [s]", lambda ax, i, c: ax.plot(*min_max_line(ts.t, ts.q[:, i] * SCALE, 2 * buckets), lw=0.7)
    )


def best(fn, repeat: int) -> tuple[float, float, bytes]:
    """(best wall s, best CPU s, the last result) of ``repeat`` calls."""
    walls, cpus = [], []
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return min(walls), min(cpus), out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(load())
    r = run_analysis(load_config(ROOT / "configs" / "baseline.yaml"))
    ts = r.forced
    fig = time_history_figure(ts, "x")
    png(fig)
    columns = int(round(fig.axes[0].get_position().width * fig.get_size_inches()[0] * DPI))
    buckets = 2 * columns  # two a pixel column: a bucket never straddles more than two columns
    full_w, full_c, full = best(lambda: png(time_history_figure(ts, "forced vibration")), args.repeat)
    dec_w, dec_c, dec = best(lambda: png(decimated_figure(ts, "forced vibration", buckets)), args.repeat)
    a, b = (np.asarray(Image.open(io.BytesIO(d))).astype(int) for d in (full, dec))
    diff = np.abs(a - b).max(axis=-1)
    print(f"forced time history, six panels {columns} pixel columns wide:")
    print(f"  every sample ({len(ts.t)} a line):     {full_w:.3f} s wall, {full_c:.3f} s CPU")
    print(
        f"  min/max of {buckets} buckets ({2 * buckets} a line): {dec_w:.3f} s wall, {dec_c:.3f} s CPU "
        f"(every sample takes x{full_c / dec_c:.2f} of it)"
    )
    print(f"  pixels that differ: {np.count_nonzero(diff)} of {diff.size}, by up to {diff.max()} of 255")
    print(load())


if __name__ == "__main__":
    main()
