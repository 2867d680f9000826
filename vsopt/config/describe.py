"""The resolved config as a person reads it: every value in SI with its unit, defaults filled in
(``vsopt check``). The units come from the config's JSON Schema (each quantity's ``x-unit``), so
there is no second unit table."""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from .loader import LoadedConfig
from .schema import Config
from .yaml_io import dump_yaml

__all__ = ["config_schema", "resolved_data", "resolved_text"]


@lru_cache(maxsize=1)
def _schema() -> dict:
    from pydantic.json_schema import GenerateJsonSchema

    # the draft pydantic's generator writes (2020-12), declared so that validators read the schema by its rules
    return {
        "$schema": GenerateJsonSchema.schema_dialect,
        **Config.model_json_schema(schema_generator=GenerateJsonSchema),
    }


def config_schema() -> dict:
    """The JSON Schema of a config file (a fresh copy; quantities are a number in SI or a string with a unit), with
    the ``$schema`` of the draft it follows."""
    import copy

    return copy.deepcopy(_schema())


def _resolve(node: dict, defs: dict) -> dict:
    while "$ref" in node:
        node = defs[node["$ref"].rsplit("/", 1)[-1]]
    return node


def _with_units(value: Any, node: dict, defs: dict) -> Any:
    node = _resolve(node, defs)
    unit = node.get("x-unit")
    if unit is not None and isinstance(value, (int, float)) and not isinstance(value, bool):
        return value if unit == "1" else f"{float(value)!r} {unit}"
    for alt in node.get("anyOf", ()):
        alt = _resolve(alt, defs)
        if "x-unit" in alt and isinstance(value, (int, float)) and not isinstance(value, bool):
            return _with_units(value, alt, defs)
        if (isinstance(value, dict) and ("properties" in alt or "additionalProperties" in alt)) or (
            isinstance(value, list) and ("items" in alt or "prefixItems" in alt)
        ):
            return _with_units(value, alt, defs)
    if isinstance(value, dict):
        props = node.get("properties", {})
        extra = node.get("additionalProperties")
        other = extra if isinstance(extra, dict) else {}
        return {k: _with_units(v, props.get(k, other), defs) for k, v in value.items()}
    if isinstance(value, list):
        items = node.get("prefixItems")
        return [
            _with_units(v, items[i] if items and i < len(items) else node.get("items", {}), defs)
            for i, v in enumerate(value)
        ]
    return value


def resolved_data(loaded: LoadedConfig) -> dict:
    """The validated config (defaults filled, unset optional sections left out), quantities as
    ``"<SI value> <unit>"`` strings that the loader reads back to the same numbers."""
    schema = _schema()
    dump = loaded.config.model_dump(mode="json", exclude_none=True)
    dump["name"] = loaded.name
    return _with_units(dump, schema, schema.get("$defs", {}))


def resolved_text(loaded: LoadedConfig) -> str:
    """:func:`resolved_data` as YAML, with a header naming the source."""
    header = (
        f"# {loaded.source}: valid (config hash {loaded.hash}).\n"
        "# The resolved config: SI values with their units, defaults filled in; vsopt reads it back unchanged.\n"
    )
    return header + dump_yaml(resolved_data(loaded))


def config_unit(path: tuple[str, ...]) -> str | None:
    """The SI unit of the config field at ``path`` (``("optimize", "limits", "foundation_force")`` -> ``"N"``),
    from the schema's ``x-unit``; None for a field without one or a path the schema does not have."""
    schema = _schema()
    defs = schema.get("$defs", {})
    nodes = [schema]
    for key in path:
        found = []
        for node in nodes:
            node = _resolve(node, defs)
            for alt in [node, *node.get("anyOf", ())]:
                alt = _resolve(alt, defs)
                props = alt.get("properties", {})
                extra = alt.get("additionalProperties")
                if key in props:
                    found.append(props[key])
                elif isinstance(extra, dict):
                    found.append(extra)
        if not found:
            return None
        nodes = found
    for node in nodes:
        node = _resolve(node, defs)
        for alt in [node, *node.get("anyOf", ())]:
            unit = _resolve(alt, defs).get("x-unit")
            if unit is not None:
                return unit
    return None
