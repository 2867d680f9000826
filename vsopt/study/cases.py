"""Expand a study file into cases: resolved configs with stable, content-derived ids."""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from ..config.loader import (
    LoadedConfig,
    edited_text,
    format_validation_error,
    load_config,
    read_file,
    read_yaml,
    validate,
)
from ..config.overrides import set_dotted
from ..config.schema import Config
from ..config.text import excerpt
from ..config.yaml_io import dump_yaml
from ..errors import ConfigError
from .schema import Study


@dataclass(frozen=True)
class Case:
    """One case of a study: its overrides, resolved config text, and id."""

    id: str
    overrides: dict  # as given (display and CSV)
    values: dict  # the overridden entries in SI (None where not numeric)
    mode: str  # "analysis" or "optimize"
    text: str = field(repr=False)  # the resolved config, YAML
    error: str | None = None  # the resolved config is invalid: the case fails with this


@dataclass(frozen=True)
class LoadedStudy:
    study: Study
    name: str
    source: str
    base: LoadedConfig
    cases: tuple[Case, ...]


def load_study(path: str | Path) -> LoadedStudy:
    """Read and validate a study file and its base config; expand the cases."""
    path = Path(path)
    text = read_file(path, "study file")
    data = read_yaml(text, str(path))
    if not isinstance(data, dict):
        raise ConfigError(str(path), [f"expected a mapping at the top level, got {type(data).__name__}"])
    if "base" not in data and set(data) & (set(Config.model_fields) - set(Study.model_fields)):
        raise ConfigError(
            str(path), [f"this is a config file (config sections and no base:), not a study file: use vsopt run {path}"]
        )
    try:
        study = Study.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(str(path), format_validation_error(exc, Study)) from None
    base_path = (path.parent / study.base).resolve()
    try:
        base = load_config(base_path)
    except ConfigError as exc:
        raise ConfigError(str(path), [f"base: {study.base}: {p}" for p in exc.problems]) from None
    name = study.name or path.stem
    mode = study.mode if study.mode != "auto" else ("optimize" if base.config.optimize is not None else "analysis")
    if mode == "optimize" and base.config.optimize is None:
        raise ConfigError(
            str(path), [f"mode: optimize needs a base config with an optimize: section ({study.base} has none)"]
        )
    cases = tuple(_expand(study, base, name, mode, str(path)))
    return LoadedStudy(study=study, name=name, source=str(path), base=base, cases=cases)


def _get_si(dump: dict, key: str):
    node: Any = dump
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return float(node) if isinstance(node, (int, float)) and not isinstance(node, bool) else None


def _samples(study: Study, base: LoadedConfig, source: str) -> list[dict]:
    s = study.samples
    dump = base.config.model_dump()
    keys, lows, highs = [], [], []
    for k, frac in s.relative.items():
        v = _get_si(dump, k)
        if v is None:
            raise ConfigError(source, [f"samples.relative.{k}: the base config has no numeric value there"])
        keys.append(k)
        lows.append(v * (1 - frac))
        highs.append(v * (1 + frac))
    for k, (lo, hi) in s.ranges.items():
        keys.append(k)
        lows.append(lo)
        highs.append(hi)
    if s.method == "lhs":
        from scipy.stats import qmc

        unit = qmc.LatinHypercube(d=len(keys), seed=s.seed).random(s.count)
    else:
        unit = np.random.default_rng(s.seed).uniform(size=(s.count, len(keys)))
    vals = np.asarray(lows) + unit * (np.asarray(highs) - np.asarray(lows))
    out = [{}] if s.nominal else []
    out += [{k: float(v) for k, v in zip(keys, row)} for row in vals]
    return out


def _expand(study: Study, base: LoadedConfig, name: str, mode: str, source: str):
    raw = read_yaml(base.text, base.source)
    combos: list[dict] = []
    if study.grid:
        keys = list(study.grid)
        combos += [dict(zip(keys, vals)) for vals in itertools.product(*(study.grid[k] for k in keys))]
    combos += [dict(c) for c in study.cases]
    if study.samples is not None:
        combos += _samples(study, base, source)
    seen = set()
    for combo in combos:
        overrides = {**study.overrides, **combo}
        data = copy.deepcopy(raw)
        data.pop("name", None)
        error = None
        try:
            for k, v in overrides.items():
                set_dotted(data, k, v)
        except ValueError as exc:
            error = str(exc)
        config = None
        if error is None:
            try:
                config = validate(data, f"case {excerpt(combo)}")
            except ConfigError as exc:
                error = "; ".join(exc.problems)
        if error is None and mode == "optimize" and config.optimize is None:
            error = "the case has no optimize: section"
        content = config.model_dump(mode="json") if config is not None else data
        digest = hashlib.sha256(
            json.dumps(
                {"mode": mode, "baseline": study.baseline, "config": content}, sort_keys=True, default=str
            ).encode()
        )
        cid = digest.hexdigest()[:12]
        if cid in seen:
            continue  # the same content twice is one case
        seen.add(cid)
        dump = config.model_dump() if config is not None else {}
        values = {k: _get_si(dump, k) for k in combo}
        data["name"] = f"{name}-{cid}"
        # the base's text with the overrides written in, its comments kept (as `vsopt run --set` does); where an
        # edit is not in place or does not read back as the data (a section or list set), the data written fresh
        text = edited_text(base.text, data, {**overrides, "name": data["name"]}) if error is None else None
        yield Case(id=cid, overrides=combo, values=values, mode=mode, text=text or dump_yaml(data), error=error)
