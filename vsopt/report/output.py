"""Write a results folder atomically: build it beside the target, then swap it in."""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np


def to_jsonable(obj):
    """Plain-JSON form of numpy scalars and arrays; non-finite floats become null."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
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


def write_atomic(path: Path, data: bytes) -> None:
    """Write a file beside its target, then rename it over: readers see the old or the new file whole."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


#: Subfolders that other commands write inside a run's folder: a new run keeps them.
OTHER_COMMANDS = ("sensitivity",)


@contextmanager
def atomic_directory(target: str | Path, keep: tuple[str, ...] = OTHER_COMMANDS):
    """Yield a fresh temporary folder; on success it replaces ``target`` whole.

    On an exception the temporary folder is removed and ``target`` is left as it was,
    so a failed run never leaves partial or mixed output. Entries of the old folder
    named in ``keep`` (another command's output, e.g. ``sensitivity/``) move into the new one.
    """
    target = Path(target).resolve()
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if target.exists():
        for name in keep:
            if (target / name).exists() and not (tmp / name).exists():
                (target / name).rename(tmp / name)
        old = target.with_name(f".{target.name}.old-{tmp.name.rsplit('-', 1)[-1]}")
        target.rename(old)
    tmp.rename(target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
