"""The optimized design as a complete config that `vsopt run` accepts."""

from __future__ import annotations

import yaml

from ..config.loader import LoadedConfig, read_yaml, validate
from ..model.parameters import PARAMETER_INFO, PARAMETER_UNITS, Parameters


def optimized_data(loaded: LoadedConfig, design: dict[str, float], params: Parameters) -> dict:
    """The source config's data with the design values written in (SI, unit stated) and no optimize section."""
    data = read_yaml(loaded.text, loaded.source)
    data.pop("optimize", None)
    data["name"] = f"{loaded.name}_optimized"
    machine = data["parameters"]
    if "r_c" in machine and {"x5", "y5"} & set(design):
        # r_c and an explicit coupling point exclude each other in a config: write the point
        machine.pop("r_c")
        x5, y5, _ = params.coupling_point
        machine["x5"], machine["y5"] = f"{x5!r} m", f"{y5!r} m"
        design = {k: v for k, v in design.items() if k not in ("x5", "y5", "r_c")}
    for name, value in design.items():
        section = data[PARAMETER_INFO[name].section] if PARAMETER_INFO[name].section == "drive" else machine
        section[name] = f"{float(value)!r} {PARAMETER_UNITS[name]}"
    return data


def optimized_config(loaded: LoadedConfig, design: dict[str, float], params: Parameters) -> LoadedConfig:
    """Validated :class:`LoadedConfig` of the optimized design (its text is the YAML written out)."""
    data = optimized_data(loaded, design, params)
    header = f"# Optimized design from {loaded.source} (config hash {loaded.hash}); written by vsopt.\n"
    text = header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    source = f"{loaded.name}_optimized.yaml"
    config = validate(read_yaml(text, source), source)
    return LoadedConfig(config=config, name=data["name"], source=source, text=text)
