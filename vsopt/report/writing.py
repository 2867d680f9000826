"""Shared writing utilities of every writer: plain JSON from numpy results, CSV tables with units in the header."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np

__all__ = ["image", "to_jsonable", "write_csv", "write_json"]


def to_jsonable(obj):
    """Plain-JSON form of numpy scalars and arrays; non-finite floats become null."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind == "f":  # in bulk: the element-wise recursion took most of report.html's time
            out = obj.astype(object)
            out[~np.isfinite(obj)] = None
            return out.tolist()
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def write_json(path: Path, data) -> None:
    path.write_text(json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n", encoding="utf-8")


def write_csv(path: Path, header: list[str], rows) -> None:
    """A CSV table: ``header`` (each numeric column named with its unit, ``along [m]``) and ``rows`` (a 2-D
    float array, or lists mixing text and numbers; None an empty cell); floats in their shortest form that reads
    back exactly."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    if isinstance(rows, np.ndarray):  # a numeric table (a time series): joined directly, 3x faster than csv
        buf.write("".join(",".join(map(repr, row)) + "\n" for row in rows.astype(float).tolist()))
    else:
        for row in rows:
            w.writerow(["" if v is None else repr(float(v)) if isinstance(v, (float, np.floating)) else v for v in row])
    Path(path).write_text(buf.getvalue(), encoding="utf-8")


def image(figures: dict[str, str], key: str, alt: str) -> list[str]:
    """A Markdown image and a blank line, or nothing where the figure was not drawn (``--no-figures``, or
    ``--figures html``)."""
    return [f"![{alt}]({figures[key]})", ""] if key in figures else []
