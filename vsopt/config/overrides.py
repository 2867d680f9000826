"""Dotted-key overrides of a config's data (``parameters.beta: 45 deg``): one implementation for
study cases, ``vsopt run --set`` and :func:`vsopt.load`."""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from ..errors import ConfigError
from .yaml_io import read_yaml

__all__ = ["apply_overrides", "parse_assignment", "set_dotted"]


def set_dotted(data: dict, key: str, value: Any) -> None:
    """Set a dotted key in nested mappings (missing sections are created); None deletes the entry.

    Raises
    ------
    ValueError
        If a part of the key before the last is not a section (a mapping).
    """
    parts = key.split(".")
    if not all(parts):
        raise ValueError(f"{key}: expected a dotted key such as parameters.beta (no empty parts)")
    node = data
    for i, part in enumerate(parts[:-1]):
        nxt = node.get(part)
        if nxt is None:
            nxt = node[part] = {}
        if not isinstance(nxt, dict):
            raise ValueError(f"{key}: {'.'.join(parts[: i + 1])} is not a section")
        node = nxt
    if value is None:
        node.pop(parts[-1], None)
    else:
        node[parts[-1]] = value


def apply_overrides(data: dict, overrides: Mapping[str, Any], source: str) -> dict:
    """A deep copy of ``data`` with every override set; the result still has to be validated.

    Raises
    ------
    ConfigError
        If a key is not a string or walks into a value that is not a section.
    """
    out = copy.deepcopy(data)
    problems = []
    for key, value in overrides.items():
        if not isinstance(key, str):
            problems.append(f"override key {key!r}: expected a dotted key (a string) such as parameters.beta")
            continue
        try:
            set_dotted(out, key, copy.deepcopy(value))
        except ValueError as exc:
            problems.append(str(exc))
    if problems:
        raise ConfigError(source, problems)
    return out


def parse_assignment(text: str) -> tuple[str, Any]:
    """``key=value`` of the command line: the value read as one YAML scalar or flow value
    (``45`` a number, ``"45 deg"`` or 45 deg a string, ``null`` deletes the entry, ``[1, 2]`` a list).

    Raises
    ------
    ConfigError
        Without '=' or with an empty key (exit code 2).
    """
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError("--set argument", [f'expected key=value such as parameters.beta="45 deg", got {text!r}'])
    if not value.strip():
        raise ConfigError(
            "--set argument", [f"{key}: expected a value after '=' (null deletes the entry), got {text!r}"]
        )
    return key, read_yaml(value, f"--set {key}")
