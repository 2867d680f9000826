"""Units of the reports: coordinates displayed in mm and mrad (SI inside), from the metric table; and the
SI unit of every number a summary.json holds (its ``units`` block)."""

import numpy as np

from ..analysis.metrics import COORDINATE_DISPLAY, METRICS
from ..config.schema import FrequencyResponse, default
from ..model.parameters import COORDINATE_UNITS, COORDINATES, PARAMETER_UNITS

#: SI (m, rad) -> display (mm, mrad).
SCALE = COORDINATE_DISPLAY["y"].scale

#: Display unit of each coordinate.
DISPLAY_UNIT = {c: m.display_unit for c, m in COORDINATE_DISPLAY.items()}

SYMBOL = {"x": "x", "y": "y", "z": "z", "psi": "ψ", "theta": "θ", "phi": "φ"}


def amplitude_text(value: float, coordinate: str, floor: float | None = None, fmt: str = ".4g") -> str:
    """A coordinate's simulated amplitude (SI) as report.md shows it, in mm or mrad.

    Below ``floor`` (SI: the integrator's absolute tolerance, the error it allows a state that is near zero) the
    simulation cannot tell the motion from zero, so it reads as zero to that precision, with the precision; a
    value above it, however small, is shown as it is.

    Examples
    --------
    >>> amplitude_text(1.656e-18, "x", 1e-10), amplitude_text(5.3e-9, "x", 1e-10), amplitude_text(5.9e-6, "phi")
    ('0 (below 1e-07 mm)', '5.3e-06 mm', '0.0059 mrad')
    """
    m = COORDINATE_DISPLAY[coordinate]
    if floor is not None and abs(value) < floor:
        return f"0 (below {m.display(floor):g} {m.display_unit})"
    return f"{m.display(value):{fmt}} {m.display_unit}"


def below_tolerance(simulation: dict) -> str:
    """The sentence that says why a simulated amplitude reads as zero (:func:`amplitude_text`)."""
    return (
        f"A simulated amplitude below the integrator's absolute tolerance (simulation.abstol = {simulation['abstol']:g} "
        "in the states' SI units, m and rad) is zero to the simulation's precision and shown as 0."
    )


#: The highest frequency a spectrum figure shows unless told: the config's default frequency_response.f_max, Hz.
SPECTRUM_F_MAX = default(FrequencyResponse, "f_max")


# -- the unit of every number in a summary.json -------------------------------------------------

#: Units written in a key's name: ``force_amplitude_N``, ``frequency_hz``, ``speed_rad_s`` (longest first).
SUFFIX_UNITS = (
    ("_rad_s", "rad/s"),
    ("_rad_s2", "rad/s^2"),
    ("_m_s2", "m/s^2"),
    ("_m_s", "m/s"),
    ("_N_m", "N/m"),
    ("_Nm", "N*m"),
    ("_hz", "Hz"),
    ("_Hz", "Hz"),
    ("_N", "N"),
    ("_Pa", "Pa"),
    ("_m", "m"),
    ("_s", "s"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_kg", "kg"),
    ("_J", "J"),
    ("_W", "W"),
)

#: Words in a key that make it a ratio (unit 1): relative differences, shares, ratios, counts of nothing.
RATIO_WORDS = (
    "rel_diff",
    "_rel",
    "relative",
    "ratio",
    "share",
    "transmissibility",
    "safety",
    "fraction",
    "spread",
    "ellipticity",
    "coefficient",
    "rtol",
    "atol",
    "excess",
    "violation",
)  # an NLP's constraint violations are in its scaled (dimensionless) units

#: Keys whose unit their name does not say (SI); counts and mode numbers are "1".
NAMED_UNITS = {
    "direction": "1",  # a unit vector
    "isolation_target": "1",
    "force_amplitude": "N",
    # what the material does (vsopt.analysis.material)
    "stroke": "m",
    "point": "m",
    "transport_velocity": "m/s",
    "transport_speed": "m/s",
    "lift_off_phase": "rad",
    "machine_factor": "1",
    "throw_index": "1",
    "bed_mass": "kg",
    "gravity": "m/s^2",
    "friction": "1",
    "restitution": "1",
    "regime_counts": "1",
    "bed_force_method": "1",
    "points": "1",
    # the transient's time near each natural frequency
    "mode": "1",
    "band": "1",
    # the optimizer and the study: counts, scaled quantities, rates
    "iterations": "1",
    "starts": "1",
    "starts_tried": "1",
    "side_choices": "1",
    "attempts": "1",
    "counts": "1",
    "margin": "1",
    "margin_tolerance": "1",  # how far inside the band the eigen-analysis may put a mode (relative to the drive)
    "rounding_shift": "1",  # how far writing the design to 6 digits moved a mode (relative to the drive)
    "rounding_bound": "1",  # how far it can move one, at most (first order)
    "design_scaled_max": "1",
    "time_s_all_starts": "s",
    "cases_per_s": "1/s",
    "workers": "1",
    "missed": "1",  # an infeasible case's relative excess over each limit
}

#: Mass-normalized mode shapes (v^T M v = 1): translations in kg^-1/2, rotations in kg^-1/2 m^-1.
SHAPE_UNITS = {c: ("kg^-1/2" if u == "m" else "kg^-1/2*m^-1") for c, u in zip(COORDINATES, COORDINATE_UNITS)}


def per(numerator: str, denominator: str) -> str:
    """The unit of a quotient as the ``units`` blocks write it.

    Examples
    --------
    >>> per("Hz", "N/m"), per("1", "deg"), per("m", "m"), per("m/s", "1")
    ('Hz/(N/m)', '1/deg', '1', 'm/s')
    """
    if denominator == "1":
        return numerator
    if numerator == denominator:
        return "1"
    return f"{numerator}/({denominator})" if any(c in denominator for c in "*/^") else f"{numerator}/{denominator}"


def _from_name(key: str) -> str | None:
    if key in NAMED_UNITS:
        return NAMED_UNITS[key]
    if key in METRICS:
        return METRICS[key].unit
    for suffix, unit in SUFFIX_UNITS:
        if key.endswith(suffix) and len(key) > len(suffix):
            return unit
    if any(w in key for w in RATIO_WORDS):
        return "1"
    return None


def unit_of(path: tuple[str, ...]) -> str | None:
    """The SI unit of the number at ``path`` (keys from the summary's top; list positions left out), or None.

    The key's own name decides (a metric, a parameter, a unit suffix, a ratio word); a coordinate key
    (``y``, ``psi``) takes its parent's unit (``force_amplitude_N.y`` is N) or else the coordinate's own;
    otherwise the nearest parent whose name has a unit (``spectrum_peaks_hz.free`` is Hz).
    """
    *parents, key = path
    parent = parents[-1] if parents else ""
    if parent in ("parameters", "design", "closest_design") and key in PARAMETER_UNITS:
        return PARAMETER_UNITS[key]
    if parent == "coupling_point":
        return "m"
    dotted = next((i for i, k in enumerate(path) if "." in k), None)
    if dotted is not None:  # under a dotted config key (a study case's overrides): the config's unit
        return config_key_unit((*path[dotted].split("."), *path[dotted + 1 :]))
    if key in COORDINATES:
        if parent == "shape":
            return SHAPE_UNITS[key]
        inherited = next((u for u in map(_from_name, reversed(parents)) if u is not None), None)
        return inherited or dict(zip(COORDINATES, COORDINATE_UNITS))[key]
    own = _from_name(key)
    if own is not None:
        return own
    return next((u for u in map(_from_name, reversed(parents)) if u is not None), None)


def numeric_paths(data, path: tuple[str, ...] = (), unit: str | None = None):
    """Every (path, value, stated unit) of a number (not a bool) in nested dicts and lists; list positions left
    out. A dict with a ``unit`` string states the unit of its numbers (``{"value": 61.9, "unit": "N"}``)."""
    if isinstance(data, dict):
        stated = data.get("unit") if isinstance(data.get("unit"), str) else None
        for k, v in data.items():
            yield from numeric_paths(v, (*path, str(k)), stated)
    elif isinstance(data, (list, tuple)):
        for v in data:
            yield from numeric_paths(v, path, unit)
    elif isinstance(data, np.ndarray):
        yield from numeric_paths(data.ravel()[:1].tolist(), path, unit)
    elif isinstance(data, (int, float, np.integer, np.floating)) and not isinstance(data, (bool, np.bool_)):
        yield path, data, unit


#: Summary blocks that hold config sections (their units are the config schema's): block path -> config path.
CONFIG_BLOCKS = {
    ("formulation",): ("optimize",),
    ("simulation",): ("simulation",),
    ("process", "settings"): ("process",),
    ("springs", "geometry"): ("springs",),
}


def _config_block(path: tuple[str, ...]) -> tuple[str, ...] | None:
    return next((b for b in CONFIG_BLOCKS if path[: len(b)] == b), None)


def config_key_unit(parts: tuple[str, ...]) -> str:
    """The SI unit of the config field at ``parts`` (``("optimize", "limits", "foundation_force")``): a design
    variable's bounds take their parameter's unit, a coordinate's limit the coordinate's, other fields the
    schema's; a config number without a unit is a count or a ratio ("1")."""
    from ..config.describe import config_unit  # the schema is built on first use

    if "variables" in parts[:-1]:
        return PARAMETER_UNITS.get(parts[parts.index("variables") + 1], "1")
    if parts[:2] == ("sensitivity", "ranges") and len(parts) > 2:  # [low, high] of a parameter
        return PARAMETER_UNITS.get(parts[2], "1")
    unit = config_unit(tuple(parts))
    if unit is None and parts[-1] in COORDINATES:
        return dict(zip(COORDINATES, COORDINATE_UNITS))[parts[-1]]
    return unit or "1"


def _config_unit(path: tuple[str, ...]) -> str:
    block = _config_block(path)
    return config_key_unit((*CONFIG_BLOCKS[block], *path[len(block) :]))


def units_block(summary: dict, skip: tuple[str, ...] = ("meta", "methods", "method_descriptions", "units")) -> dict:
    """``{dotted path: unit}`` for every number of ``summary`` (SI units; list positions left out).

    A number whose unit no rule gives is listed with unit ``None`` (a test keeps that list empty). A block that
    is a summary itself (it has its own ``units``: an optimization's baseline and optimized analyses) is left out.
    """
    out = {}
    own = {k: v for k, v in summary.items() if k not in skip and not (isinstance(v, dict) and "units" in v)}
    for path, _, stated in numeric_paths(own):
        key = ".".join(path)
        if key not in out:
            out[key] = stated if stated is not None else (_config_unit(path) if _config_block(path) else unit_of(path))
    return out
