"""The configuration reference (every field: meaning, type, unit, default, required), generated from
the config's JSON Schema, so that it cannot drift from what the loader accepts.

``python -m vsopt.config.reference > docs/configuration.md`` regenerates it; a test compares.
"""

from __future__ import annotations

import json
import sys

from .describe import config_schema

__all__ = ["reference_markdown"]

HEADER = """# Configuration reference

Generated from the config's JSON Schema by `python -m vsopt.config.reference > docs/configuration.md`
(`vsopt schema` prints the schema itself); do not edit by hand. A quantity is a number in SI (the unit
column) or a string with a unit ("235 mm", "30 deg", "1000 rpm"; for an angular velocity "16 Hz" means
revolutions per second). `<name>` stands for a key of your choice (a parameter's name for design variables).
Optional sections (default "absent") are left out of a config that does not use them.
"""


def _resolve(node: dict, defs: dict) -> dict:
    while "$ref" in node:
        node = defs[node["$ref"].rsplit("/", 1)[-1]]
    return node


def _section(node: dict, defs: dict) -> dict | None:
    """The object schema a field holds (a section), if any."""
    for alt in [node, *node.get("anyOf", ())]:
        alt = _resolve(alt, defs)
        if "properties" in alt:
            return alt
    return None


def _type(node: dict, defs: dict) -> str:
    node = _resolve(node, defs)
    if "x-unit" in node:
        return "quantity"
    if "enum" in node:
        return " | ".join(f"`{v}`" for v in node["enum"])
    if "const" in node:
        return f"`{node['const']}`"
    alts = [a for a in node.get("anyOf", ()) if _resolve(a, defs).get("type") != "null"]
    if alts:
        return " or ".join(_type(a, defs) for a in alts)
    kind = node.get("type", "any")
    if kind == "array":
        if "prefixItems" in node:
            return "[" + ", ".join(_type(i, defs) for i in node["prefixItems"]) + "]"
        return f"list of {_type(node.get('items', {}), defs)}"
    if kind == "object":
        extra = node.get("additionalProperties")
        return f"mapping to {_type(extra, defs)}" if isinstance(extra, dict) and extra else "mapping"
    return {"number": "number", "integer": "integer", "string": "string", "boolean": "boolean"}.get(kind, kind)


def _unit(node: dict, defs: dict) -> str:
    node = _resolve(node, defs)
    units = {_resolve(a, defs).get("x-unit") for a in [node, *node.get("anyOf", ())]}
    if "prefixItems" in node or "items" in node:
        items = node.get("prefixItems") or [node.get("items", {})]
        units |= {_unit(i, defs) or None for i in items}
    for a in node.get("anyOf", ()):
        a = _resolve(a, defs)
        if "prefixItems" in a or "items" in a:
            units.add(_unit(a, defs) or None)
    units.discard(None)
    return ", ".join(sorted(units))


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _default(node: dict, required: bool) -> str:
    if required:
        return ""
    if "default" not in node:
        return "its defaults"  # a section (or mapping) built from its fields' defaults
    value = node["default"]
    return "absent" if value is None else f"`{json.dumps(value)}`"


def _rows(node: dict, defs: dict, prefix: str, out: list) -> None:
    required = set(node.get("required", ()))
    for key, field in node.get("properties", {}).items():
        path = f"{prefix}{key}"
        section = _section(field, defs)
        entries = _resolve(field, defs).get("additionalProperties") if "anyOf" not in field else None
        description = field.get("description") or (section or {}).get("description", "")
        if section is not None:
            out.append((f"**{path}**", "section", "", _default(field, key in required), key in required, description))
            _rows(section, defs, f"{path}.", out)
        elif isinstance(entries, dict) and _section(entries, defs) is not None:
            out.append((f"**{path}**", "mapping", "", _default(field, key in required), key in required, description))
            _rows(_section(entries, defs), defs, f"{path}.<name>.", out)
        else:
            out.append(
                (
                    f"`{path}`",
                    _type(field, defs),
                    _unit(field, defs),
                    _default(field, key in required),
                    key in required,
                    description,
                )
            )


def reference_markdown() -> str:
    """The reference as Markdown: one table row per field, sections in bold, in the schema's order."""
    schema = config_schema()
    rows: list = []
    _rows(schema, schema.get("$defs", {}), "", rows)
    lines = [HEADER, "| key | type | unit (SI) | default | required | meaning |", "|---|---|---|---|---|---|"]
    for key, kind, unit, default, required, meaning in rows:
        lines.append(
            f"| {key} | {_cell(kind)} | {_cell(unit)} | {_cell(default)} | {'yes' if required else ''} "
            f"| {_cell(meaning)} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":  # pragma: no cover
    sys.stdout.write(reference_markdown())
