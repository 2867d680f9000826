"""Read a YAML configuration safely and validate it into a frozen :class:`Config`."""

from __future__ import annotations

import difflib
import hashlib
import json
import os
import stat
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from ..errors import ConfigError
from ..model.parameters import Parameters
from .overrides import apply_overrides
from .schema import Config
from .text import excerpt
from .yaml_io import NotEditable, dump_yaml, edit_yaml, read_yaml

__all__ = [
    "LoadedConfig",
    "dump_yaml",
    "format_validation_error",
    "load_config",
    "load_data",
    "load_text",
    "parameters_of",
    "read_file",
    "read_yaml",
    "validate",
]


#: The largest config or study file read (a config is 2-3 kB; 2,500 sieve points are about 90 kB).
MAX_FILE_BYTES = 1_000_000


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


#: Problems listed per file; the rest are counted (20,000 bad points must not print 20,000 lines).
MAX_PROBLEMS = 20
#: The longest message text of one problem (a validator's text may quote a value).
MAX_PROBLEM_CHARS = 400


def format_validation_error(exc: ValidationError, model: type[BaseModel]) -> list[str]:
    """One readable line per problem: key path, the value given (an excerpt), what was expected."""
    lines = []
    errors = exc.errors(include_url=False, include_input=True)
    for err in errors[:MAX_PROBLEMS]:
        loc = tuple(err["loc"])
        key = ".".join(str(p) for p in loc) or "(top level)"
        if len(key) > 120:  # a key is user text too
            key = key[:57] + "..." + key[-60:]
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
            if len(text) > MAX_PROBLEM_CHARS:
                text = text[: MAX_PROBLEM_CHARS - 3] + "..."
            given = err.get("input")
            shown = "" if isinstance(given, (dict, list, tuple)) else excerpt(given)
            prefix = f"{key}: " if loc else ""  # a whole-file rule names its keys itself
            lines.append(f"{prefix}{text} (got {shown})" if shown and shown not in text else f"{prefix}{text}")
    if len(errors) > MAX_PROBLEMS:
        lines.append(f"... and {len(errors) - MAX_PROBLEMS:,} more problems")
    return lines


def validate(data: Any, source: str) -> Config:
    """Validate already-parsed data into a :class:`Config`."""
    if not isinstance(data, dict):
        raise ConfigError(source, [f"expected a mapping of sections at the top level, got {type(data).__name__}"])
    if "base" in data and not set(data) & (set(Config.model_fields) - {"name"}):
        # a study names its base config; a config has sections
        raise ConfigError(
            source, [f"this is a study file (a base: and no config sections), not a config: use vsopt study {source}"]
        )
    try:
        return Config.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(source, format_validation_error(exc, Config)) from None


def read_file(path: Path, what: str = "file") -> str:
    """A text file's content, refused with a message unless a UTF-8 file of at most MAX_FILE_BYTES.

    The kind is checked before the file is opened (opening a FIFO blocks; /dev/zero never ends)
    and at most one byte past the limit is read (a file may grow after the check).
    """
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise ConfigError(str(path), [f"{what} not found"]) from None
    except OSError as exc:
        raise ConfigError(str(path), [f"cannot read the {what}: {exc.strerror or exc}"]) from None
    if stat.S_ISDIR(info.st_mode):
        raise ConfigError(str(path), [f"is a directory; expected a YAML {what}"])
    if not stat.S_ISREG(info.st_mode):
        raise ConfigError(str(path), [f"is not a regular file (a device, pipe or socket); expected a YAML {what}"])
    too_big = f"the {what} is larger than {MAX_FILE_BYTES:,} bytes (the limit); a config is a few kilobytes"
    if info.st_size > MAX_FILE_BYTES:
        raise ConfigError(str(path), [too_big])
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ConfigError(str(path), [f"cannot read the {what}: {exc.strerror or exc}"]) from None
    if len(data) > MAX_FILE_BYTES:
        raise ConfigError(str(path), [too_big])
    nul = data.find(b"\0")
    if nul >= 0:
        raise ConfigError(str(path), [f"holds a NUL byte at offset {nul}: a binary file, not a YAML {what}"])
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ConfigError(
            str(path),
            [
                f"is not UTF-8 text: byte 0x{data[exc.start]:02x} on line {line} "
                f"(offset {exc.start}); save the {what} as UTF-8"
            ],
        ) from None


def load_config(path: str | Path, overrides: Mapping[str, Any] | None = None) -> LoadedConfig:
    """Read, parse and validate a config file.

    Examples
    --------
    >>> cfg = load_config("configs/baseline.yaml")  # doctest: +SKIP
    >>> cfg.config.parameters.y1  # doctest: +SKIP
    0.235
    """
    path = Path(path)
    text = read_file(path)
    return load_text(text, str(path), path.stem, overrides)


def load_text(
    text: str, source: str = "<text>", default_name: str = "config", overrides: Mapping[str, Any] | None = None
) -> LoadedConfig:
    """Parse and validate a config's YAML text, with dotted-key ``overrides`` applied first.

    With overrides the config's text becomes the overridden data written as YAML (what an
    exported optimum or a study case starts from), so that text and config always agree.
    """
    return load_data(read_yaml(text, source), source, default_name, overrides, text)


def load_data(
    data: Any,
    source: str = "<dict>",
    default_name: str = "config",
    overrides: Mapping[str, Any] | None = None,
    text: str | None = None,
) -> LoadedConfig:
    """Validate already-parsed config data (a dict as the YAML reads), with dotted-key ``overrides``.

    ``data`` is not changed. The name is the config's ``name:`` or else ``default_name``.
    """
    if overrides:
        if not isinstance(data, dict):
            validate(data, source)  # the top-level message
        data = apply_overrides(data, overrides, source)
        text = edited_text(text, data, overrides) if text is not None else None
    config = validate(data, source)
    if text is None:
        try:
            text = dump_yaml(data)
        except yaml.YAMLError:  # a dict with Python types YAML has no tag for (tuples, numpy numbers)
            text = dump_yaml(config.model_dump(mode="json", exclude_unset=True))
    name = config.name or default_name
    return LoadedConfig(config=config, name=name, source=source, text=text)


def edited_text(text: str, data: dict, overrides: Mapping[str, Any]) -> str | None:
    """``text`` with scalar overrides written in and deleted entries removed in place (its comments kept), or
    None where that is not possible (a section or list set, a key the text lacks a section for) or does not
    read back as ``data`` (then the data is written fresh)."""
    values, delete = {}, []
    for key, value in overrides.items():
        path = tuple(key.split("."))
        if value is None:
            delete.append(path)
        elif isinstance(value, (str, int, float)) and "\n" not in str(value):
            values[path] = dump_yaml(value).split("\n", 1)[0]
        else:
            return None
    try:
        edited = edit_yaml(text, values, tuple(delete))
        return edited if read_yaml(edited, "<edited>") == data else None
    except (NotEditable, ConfigError):
        return None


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

    def with_overrides(self, overrides: Mapping[str, Any]) -> LoadedConfig:
        """A new validated config with dotted-key overrides applied to this one's data
        (``{"parameters.beta": "45 deg"}``; None deletes an entry); this one is unchanged."""
        data = read_yaml(self.text, self.source)
        if "name" in data:
            return load_data(data, self.source, self.name, overrides, self.text)
        return load_data({**data, "name": self.name}, self.source, self.name, overrides)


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
