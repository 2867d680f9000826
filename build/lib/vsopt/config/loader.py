"""Read a YAML configuration safely and validate it into a frozen :class:`Config`."""

from __future__ import annotations

import difflib
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from ..errors import ConfigError
from ..model.parameters import Parameters
from .schema import Config


class _UniqueKeyLoader(yaml.SafeLoader):
    """A safe loader that refuses duplicate keys (a silent typo otherwise)."""


def _construct_mapping(loader, node, deep=False):
    seen = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (first on line {seen[key] + 1})", key_node.start_mark
            )
        seen[key] = key_node.start_mark.line
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def read_yaml(text: str, source: str) -> Any:
    """Parse YAML text with the safe loader; syntax errors name their line."""
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(source, [f"YAML syntax error{where}: {problem}"]) from None


def _submodel(model: type[BaseModel], loc: tuple):
    """The pydantic model that holds the last key of ``loc`` (or None)."""
    current: Any = model
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        fields = getattr(current, "model_fields", {})
        if part not in fields:
            return None
        ann = fields[part].annotation
        args = getattr(ann, "__args__", ())
        current = next((a for a in (ann, *args) if isinstance(a, type) and issubclass(a, BaseModel)), None)
        if current is None:
            return None
    return current


def _allowed_keys(model: type[BaseModel], loc: tuple) -> list[str]:
    """Field names of the sub-model at ``loc`` (for 'did you mean')."""
    return list(getattr(_submodel(model, loc), "model_fields", {}))


def _description(model: type[BaseModel], loc: tuple) -> str:
    fields = getattr(_submodel(model, loc), "model_fields", {})
    info = fields.get(loc[-1]) if loc else None
    return f" (expected: {info.description})" if info is not None and info.description else ""


def format_validation_error(exc: ValidationError, model: type[BaseModel]) -> list[str]:
    """One readable line per problem: key path, the value given, what was expected."""
    lines = []
    for err in exc.errors(include_url=False):
        loc = tuple(err["loc"])
        key = ".".join(str(p) for p in loc) or "(top level)"
        kind = err["type"]
        if kind == "extra_forbidden":
            allowed = _allowed_keys(model, loc)
            hint = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
            msg = f"{key}: unknown key"
            if hint:
                msg += f" (did you mean {'.'.join(map(str, loc[:-1] + (hint[0],)))!r}?)"
            if allowed:
                msg += f"; expected one of: {', '.join(allowed)}"
            lines.append(msg)
        elif kind == "missing":
            lines.append(f"{key}: missing value{_description(model, loc)}")
        else:
            text = err["msg"].removeprefix("Value error, ")
            given = err.get("input")
            shown = "" if isinstance(given, (dict, list)) else f" (got {given!r})"
            lines.append(f"{key}: {text}{shown}" if shown and repr(given) not in text else f"{key}: {text}")
    return lines


def validate(data: Any, source: str) -> Config:
    """Validate already-parsed data into a :class:`Config`."""
    if not isinstance(data, dict):
        raise ConfigError(source, [f"expected a mapping of sections at the top level, got {type(data).__name__}"])
    try:
        return Config.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(source, format_validation_error(exc, Config)) from None


def read_file(path: Path, what: str = "file") -> str:
    """A text file's content; a missing or unreadable file is a ConfigError naming it."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(str(path), [f"{what} not found"]) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), [f"cannot read the {what}: {exc}"]) from None


def load_config(path: str | Path) -> "LoadedConfig":
    """Read, parse and validate a config file.

    Examples
    --------
    >>> cfg = load_config("configs/baseline.yaml")  # doctest: +SKIP
    >>> cfg.parameters.y1
    0.235
    """
    path = Path(path)
    text = read_file(path)
    data = read_yaml(text, str(path))
    config = validate(data, str(path))
    name = config.name or path.stem
    return LoadedConfig(config=config, name=name, source=str(path), text=text)


@dataclass(frozen=True)
class LoadedConfig:
    """A validated config with its name, source file and text."""

    config: Config
    name: str
    source: str
    text: str = field(repr=False)

    @property
    def hash(self) -> str:
        """SHA-256 of the validated content (SI values), stable across formatting."""
        blob = json.dumps(self.config.model_dump(mode="json"), sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def parameters(self) -> Parameters:
        return parameters_of(self.config)


def parameters_of(config: Config) -> Parameters:
    """The model parameter values (SI) of a config: machine plus drive."""
    mp = config.parameters.model_dump()
    rc = mp.pop("r_c")
    values = dict(mp, r_c=rc or 0.0)
    if rc is not None:
        values["x5"] = 0.0
        values["y5"] = 0.0
    values.update(config.drive.model_dump())
    return Parameters.from_mapping(values)
