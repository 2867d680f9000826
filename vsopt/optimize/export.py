"""The optimized design as a complete config that `vsopt run` accepts, written as a person writes one.

The source config's own text is edited value by value (:func:`vsopt.config.yaml_io.edit_yaml`): its
comments and layout stay, the design variables are written in the units a person uses (mm, deg,
kN/m; :data:`vsopt.config.units.WRITTEN_UNITS`) to :data:`~vsopt.config.units.WRITTEN_DIGITS`
significant digits, and the ``optimize:`` section is removed. The verification simulates this
written design, so what is verified is what the file holds.
"""

from __future__ import annotations

from ..config.loader import LoadedConfig, read_yaml, validate
from ..config.units import WRITTEN_DIGITS, written
from ..config.yaml_io import NotEditable, dump_yaml, edit_yaml
from ..model.parameters import PARAMETER_INFO, PARAMETER_UNITS, Parameters


def optimized_values(loaded: LoadedConfig, design: dict[str, float], params: Parameters) -> dict[tuple[str, ...], str]:
    """Key path -> written value of everything the export changes (the name and the design)."""
    machine = read_yaml(loaded.text, loaded.source)["parameters"]
    values = {("name",): f"{loaded.name}_optimized"}
    if "r_c" in machine and {"x5", "y5"} & set(design):
        # r_c and an explicit coupling point exclude each other in a config: write the point
        x5, y5, _ = params.coupling_point
        values[("parameters", "x5")], values[("parameters", "y5")] = written(x5, "m"), written(y5, "m")
        design = {k: v for k, v in design.items() if k not in ("x5", "y5", "r_c")}
    if "inclination" in design:  # the deck's, in the process: section (the config requires one)
        design = dict(design)
        values[("process", "inclination")] = written(design.pop("inclination"), "rad")
    for name, value in design.items():
        section = PARAMETER_INFO[name].section
        values[(section, name)] = written(value, PARAMETER_UNITS[name])
    return values


def optimized_text(loaded: LoadedConfig, design: dict[str, float], params: Parameters) -> str:
    """The optimized config's YAML: the source's text with the design written in and no optimize section."""
    values = optimized_values(loaded, design, params)
    delete = (("optimize",),) + ((("parameters", "r_c"),) if ("parameters", "x5") in values else ())
    header = (
        f"# Optimized design from {loaded.source} (config hash {loaded.hash}); written by vsopt: the design "
        f"variables to {WRITTEN_DIGITS} significant digits,\n# everything else as the source has it.\n"
    )
    try:
        # a design value's own comment spoke of the start ("start; a design variable below"): say what it is now
        notes = {path: "optimized; the source had {old}" for path in values if path != ("name",)}
        body = edit_yaml(loaded.text, values, delete, comments=notes)
        if not _holds(read_yaml(body, loaded.source), values, delete):
            raise NotEditable("the edited text does not read back as the design")
    except NotEditable:  # a layout not edited in place (flow style, aliases): the same content written fresh
        data = read_yaml(loaded.text, loaded.source)
        for path in delete:
            (data if len(path) == 1 else data.get(path[0], {})).pop(path[-1], None)
        for path, value in values.items():
            (data if len(path) == 1 else data.setdefault(path[0], {}))[path[-1]] = value
        body = dump_yaml(data)
    return header + body


def _holds(data: dict, values: dict[tuple[str, ...], str], delete) -> bool:
    """Whether ``data`` has every written value and none of the deleted entries."""

    def get(path):
        node = data
        for key in path:
            if not isinstance(node, dict) or key not in node:
                return None
            node = node[key]
        return node

    return all(get(path) == value for path, value in values.items()) and all(get(path) is None for path in delete)


def optimized_config(loaded: LoadedConfig, design: dict[str, float], params: Parameters) -> LoadedConfig:
    """Validated :class:`LoadedConfig` of the optimized design (its text is the YAML written out)."""
    text = optimized_text(loaded, design, params)
    source = f"{loaded.name}_optimized.yaml"
    data = read_yaml(text, source)
    config = validate(data, source)
    return LoadedConfig(config=config, name=data["name"], source=source, text=text)
