"""The validated, immutable configuration (pydantic models, unknown keys rejected).

Every physical field is declared with its SI unit; the loader turns strings with
units into SI floats once (:func:`vsopt.config.units.to_si`). Field descriptions
say the unit.
"""

from __future__ import annotations

import difflib
import math
import re
from typing import Annotated, Literal, Optional

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    WithJsonSchema,
    create_model,
    model_validator,
)

from ..model.parameters import COORDINATES, PARAMETER_INFO, PARAMETER_UNITS, PARAMETERS
from .text import excerpt
from .units import to_si


def _quantity(unit: str, *, positive: bool = False, nonnegative: bool = False, nonzero: bool = False):
    def check(v: float) -> float:
        if positive and v <= 0:
            raise ValueError(f"must be > 0 {unit}")
        if nonnegative and v < 0:
            raise ValueError(f"must be >= 0 {unit}")
        if nonzero and v == 0:
            raise ValueError("must not be zero")
        return v

    return Annotated[float, BeforeValidator(lambda v: to_si(v, unit)), AfterValidator(check), quantity_json(unit)]


def quantity_schema(unit: str) -> dict:
    """A quantity's JSON Schema: a number in SI (``unit``) or a string with a unit, as the loader reads."""
    example = {"m": "235 mm", "rad": "30 deg", "rad/s": "1000 rpm", "s": "2 s", "1": "1.5"}.get(unit, f"1 {unit}")
    return {
        "anyOf": [
            {"type": "number", "description": f"SI value in {unit}"},
            {"type": "string", "description": f"a value with a unit, e.g. {example!r}"},
        ],
        "x-unit": unit,
    }


def quantity_json(unit: str) -> WithJsonSchema:
    """:func:`quantity_schema` for a field."""
    return WithJsonSchema(quantity_schema(unit))


def coordinate_map_json(units: dict[str, str], meaning: str) -> WithJsonSchema:
    """The JSON Schema of a mapping of coordinates to quantities, each in its own unit (``units``), as a config
    writes it (pydantic's own schema would say the converted floats); ``meaning`` describes an entry, ``{c}`` the
    coordinate. An entry left out is absent (null: an empty mapping)."""
    mapping = {
        "type": "object",
        "properties": {
            c: {**quantity_schema(u), "description": meaning.format(c=c), "default": None} for c, u in units.items()
        },
        "additionalProperties": False,
    }
    return WithJsonSchema({"anyOf": [mapping, {"type": "null"}]})


#: The longest results-folder name (well inside every file system's 255 bytes).
NAME_MAX = 100


def plain_name_problem(name) -> str | None:
    """Why ``name`` cannot be one plain folder name, or None (no ``.``/``..``, no separator, not hidden)."""
    if not isinstance(name, str) or not name:
        return "expected a non-empty folder name"
    if name in (".", ".."):
        return f"{name!r} names a folder itself, not a new one"
    if any(c in name for c in "/\\\0") or not name.isprintable():
        return "a name is one folder name: no path separators or control characters"
    if name.startswith("."):
        return "a name may not start with '.' (a hidden folder)"
    if len(name) > NAME_MAX:
        return f"a name has at most {NAME_MAX} characters, got {len(name)}"
    return None


def _folder_name(v: str) -> str:
    problem = plain_name_problem(v)
    if problem is None and not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", v):
        problem = "expected letters, digits, '_', '-' and '.', starting with a letter, digit or '_'"
    if problem is not None:
        raise ValueError(f"not a plain folder name for the results: {problem}")
    return v


#: The ``name:`` of a config or study: the folder results/<name>/, so one plain folder name.
FolderName = Annotated[str, AfterValidator(_folder_name)]


def _parameter(name: str):
    """A model parameter's field: its unit and plausible range from the one parameter table."""
    info = PARAMETER_INFO[name]

    def check(v: float) -> float:
        problem = info.problem(v)
        if problem is not None:
            raise ValueError(problem)
        return v

    return Annotated[
        float, BeforeValidator(lambda v: to_si(v, info.unit)), AfterValidator(check), quantity_json(info.unit)
    ]


Length = _quantity("m")
PositiveLength = _quantity("m", positive=True)
Angle = _quantity("rad")
Duration = _quantity("s", positive=True)
NonnegativeTime = _quantity("s", nonnegative=True)
Frequency = _quantity("Hz", positive=True)
PositiveNumber = _quantity("1", positive=True)
AngularVelocity = _quantity("rad/s", positive=True)
Inertia = _quantity("kg*m^2", positive=True)


def default(model: type[BaseModel], field: str):
    """The schema's default of ``model.field``: the one place a default is typed (code outside the config
    that needs the same default reads it here)."""
    return model.model_fields[field].get_default(call_default_factory=True)


class Strict(BaseModel):
    """Base: frozen, unknown keys rejected, no NaN/inf."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, validate_default=True)

    def model_copy(self, *, update=None, deep: bool = False):
        """A copy; with ``update`` validated like the file (pydantic's own copy would skip validation
        and accept, say, a mass of -5). Unset fields stay unset, so defaults and exclusive pairs hold."""
        if not update:
            return super().model_copy(deep=deep)
        data = self.model_dump(exclude_unset=True)
        data.update(update)
        return type(self).model_validate(data)


class ModelSettings(Strict):
    kinematics: Literal["small_angle", "exact"] = Field("small_angle", description="eq. 6-8 or eq. 3-5")
    spring_frame: Literal["corrected", "paper"] = Field(
        "corrected", description="leaf-spring frame turned by -beta (corrected) or +beta (eq. 10 literally)"
    )


def _parameter_field(info) -> tuple:
    """(annotation, Field) of one parameter in its config section, from the parameter table."""
    if info.optional:
        return Optional[_parameter(info.name)], Field(
            None, description=f"{info.desc}, {info.unit} (give r_c, or x5 and y5)"
        )
    return _parameter(info.name), Field(description=f"{info.desc}, {info.unit}")


def _section_fields(section: str) -> dict:
    return {p.name: _parameter_field(p) for p in PARAMETERS if p.section == section}


class _MachineRules(Strict):
    @model_validator(mode="after")
    def _coupling_point(self):
        direct = (self.x5 is not None, self.y5 is not None)
        if self.r_c is not None and any(direct):
            raise ValueError("give either r_c (coupling on the shaft line) or x5 and y5 (coupling point), not both")
        if self.r_c is None and not all(direct):
            raise ValueError("missing coupling position: give r_c, or both x5 and y5")
        return self


# The two sections' fields are the parameter table's (vsopt.model.parameters.PARAMETERS), in its order.
MachineParameters = create_model(
    "MachineParameters",
    __base__=_MachineRules,
    __module__=__name__,
    __doc__="Section 5 of the paper. SI units; strings with units accepted.",
    **_section_fields("parameters"),
)
Drive = create_model(
    "Drive",
    __base__=Strict,
    __module__=__name__,
    __doc__="The unbalanced shafts (eq. 14): F = m_d e omega^2.",
    **_section_fields("drive"),
)


def _state_map(unit_for: dict[str, str], meaning: str):
    def convert(v):
        if v is None:
            return {}
        if not isinstance(v, dict):
            raise ValueError(
                f"expected a mapping of coordinates ({', '.join(COORDINATES)}) to values, got {excerpt(v)}"
            )
        out = {}
        for k, val in v.items():
            if k not in unit_for:
                raise ValueError(f"unknown coordinate {excerpt(k)}; expected one of {', '.join(COORDINATES)}")
            try:
                out[k] = to_si(val, unit_for[k])
            except ValueError as exc:
                raise ValueError(f"{k}: {exc}") from None
        return out

    return Annotated[dict[str, float], BeforeValidator(convert), coordinate_map_json(unit_for, meaning)]


_POS_UNITS = dict(zip(COORDINATES, ("m", "m", "m", "rad", "rad", "rad")))
_VEL_UNITS = dict(zip(COORDINATES, ("m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")))


class FreeVibration(Strict):
    """Section 6.1: release from an initial displacement, no drive."""

    initial: _state_map(_POS_UNITS, "initial {c} (0 where absent)") = Field(
        default_factory=dict, description="initial displacement per coordinate"
    )
    initial_velocity: _state_map(_VEL_UNITS, "initial velocity of {c} (0 where absent)") = Field(
        default_factory=dict, description="initial velocity"
    )
    duration: Duration = Field(description="simulated time, s")


class ForcedVibration(Strict):
    """Section 6.2: from rest under the drive."""

    duration: Duration = Field(description="simulated time, s")
    settle: NonnegativeTime = Field(description="transient discarded before steady-state analysis, s")

    @model_validator(mode="after")
    def _settle_shorter(self):
        if self.settle >= self.duration:
            raise ValueError(f"settle ({self.settle} s) must be shorter than duration ({self.duration} s)")
        return self


class Simulation(Strict):
    integrator: Literal["cvodes", "idas", "rk", "collocation"] = "cvodes"
    multistep: Literal["adams", "bdf"] = Field("adams", description="cvodes linear multistep method")
    abstol: PositiveNumber = 1e-10
    reltol: PositiveNumber = 1e-8
    output_step: Duration = Field(1e-3, description="output sample step, s")
    max_num_steps: Annotated[int, Field(gt=0)] = 100000
    max_angle: Angle = Field(0.5, description="an orbit beyond this angle (rad) is reported as diverged")


#: The most sieve points: the grid's 50 x 50 (each point is a column of every metric's CasADi Function).
MAX_SIEVE_POINTS = 2500


def _bounded_points(v):
    # Before the items are validated one by one: a million points are refused at once.
    if isinstance(v, (list, tuple)) and len(v) > MAX_SIEVE_POINTS:
        raise ValueError(f"{len(v):,} points, more than the {MAX_SIEVE_POINTS:,} allowed (the 50 x 50 grid's)")
    return v


class SieveGrid(Strict):
    """Points on the sifting surface (body frame)."""

    grid: Optional[tuple[Annotated[int, Field(ge=2, le=50)], Annotated[int, Field(ge=2, le=50)]]] = Field(
        (5, 5), description="ny x nz grid over the rectangle of the leaf-spring attachment points (x = 0)"
    )
    points: Annotated[Optional[list[tuple[Length, Length, Length]]], BeforeValidator(_bounded_points)] = Field(
        None, description=f"explicit points [x, y, z], m (at most {MAX_SIEVE_POINTS})"
    )

    @model_validator(mode="after")
    def _one_kind(self):
        if self.points is not None and len(self.points) == 0:
            raise ValueError("points must not be empty")
        return self


class FrequencyResponse(Strict):
    f_min: Frequency = 0.5
    f_max: Frequency = 80.0
    points: Annotated[int, Field(ge=10, le=100000)] = 1000

    @model_validator(mode="after")
    def _ordered(self):
        if self.f_min >= self.f_max:
            raise ValueError(f"f_min ({self.f_min} Hz) must be below f_max ({self.f_max} Hz)")
        return self


#: The most output samples of one simulation (1,000 s at 1 ms; the paper's runs are 10,000): each
#: holds 18 numbers of the states and accelerations, and every figure and spectrum reads them all.
MAX_SAMPLES = 1_000_000


def _sample_problem(section: str, duration: float, step: float) -> str | None:
    """Why ``duration`` cannot be simulated at the output ``step``, or None."""
    n = duration / step
    if n > MAX_SAMPLES:
        return (
            f"{section}.duration / simulation.output_step = {duration:g} s / {step:g} s = {n:.3g} samples, "
            f"more than the {MAX_SAMPLES:,} allowed"
        )
    if round(n) < 2 or abs(round(n) * step - duration) > 1e-9 * duration:
        return f"{section}.duration ({duration:g} s) must be a whole number (>= 2) of output steps ({step:g} s)"
    return None


class Config(Strict):
    """A whole vsopt configuration file."""

    name: Optional[FolderName] = None
    model: ModelSettings = Field(default_factory=ModelSettings)
    parameters: MachineParameters
    drive: Drive
    free: Optional[FreeVibration] = None
    forced: Optional[ForcedVibration] = None
    simulation: Simulation = Field(default_factory=Simulation)
    sieve: SieveGrid = Field(default_factory=SieveGrid)
    frequency_response: FrequencyResponse = Field(default_factory=FrequencyResponse)
    optimize: Optional["Optimize"] = None
    sensitivity: Optional["SensitivitySettings"] = None
    transient: Optional["TransientSettings"] = None
    springs: Optional["LeafSprings"] = None
    process: Optional["Process"] = None

    @model_validator(mode="after")
    def _whole_file_rules(self):
        for section in ("free", "forced"):
            run = getattr(self, section)
            problem = None if run is None else _sample_problem(section, run.duration, self.simulation.output_step)
            if problem is not None:
                raise ValueError(problem)
        if self.optimize is not None and self.forced is None:
            raise ValueError(
                "an optimize: section needs a forced: section (duration, settle) to verify the optimum by simulation"
            )
        lim = self.optimize.limits if self.optimize is not None else None
        stress = [k for k in ("spring_stress", "goodman_safety") if lim is not None and getattr(lim, k) is not None]
        if stress and self.springs is None:
            raise ValueError(
                f"optimize.limits.{stress[0]} needs a springs: section (the leaves' length, width, thickness, "
                "youngs_modulus, ultimate_strength, endurance_limit): the stress follows from the leaf geometry, "
                "which the stiffnesses alone do not give"
            )
        if lim is not None and lim.goodman_safety is not None and self.springs is not None:
            left = (
                self.springs.ultimate_strength / self.springs.mean_stress
                if self.springs.mean_stress > 0
                else float("inf")
            )
            if left <= lim.goodman_safety:
                raise ValueError(
                    f"optimize.limits.goodman_safety ({lim.goodman_safety:g}) cannot be met by any design: the mean "
                    f"stress alone (springs.mean_stress {self.springs.mean_stress:.4g} Pa) leaves a Goodman factor of "
                    f"{left:.4g}; expected a limit below {left:.4g}"
                )
        if self.optimize is not None:
            _material_rules(self.optimize, self.process)
        moving = [n for n in ("y1", "z1") if self.optimize is not None and n in self.optimize.variables]
        if moving and self.sieve.points is None:
            raise ValueError(
                f"optimize.variables.{moving[0]}: the sieve grid spans |y| <= y1, |z| <= z1 at the config's values and "
                f"would not move with {moving[0]}, so the optimizer would judge the wrong surface; "
                f"keep {moving[0]} fixed, or give explicit sieve.points (points fixed on the frame)"
            )
        return self


def _material_rules(opt, process) -> None:
    """The material in the design problem (issue 13): what a transport objective, a transport or Kv limit and
    the inclination as a design variable need of the process: section."""
    lim = opt.limits
    uses = [f"objective kind {opt.objective.kind}"] if opt.objective.transport else []
    uses += [f"limits.{k}" for k in ("throw_index", "transport_min", "transport_spread") if getattr(lim, k) is not None]
    if "inclination" in opt.variables:
        uses.append("variables.inclination")
    if not uses:
        return
    if process is None:
        raise ValueError(
            f"optimize: {', '.join(uses)} need a process: section (the deck's inclination, gravity, friction)"
        )
    if (opt.objective.transport or lim.transport) and lim.throw_index is None:
        raise ValueError(
            f"optimize: {', '.join(u for u in uses if u != 'limits.throw_index')} need limits.throw_index, a band [min, max] "
            f"inside (1, {KV_ONE_PERIOD:.4f}]: the NLP's transport is the throw solution (a), which holds in the throw "
            "regime only"
        )
    if lim.throw_index is not None and process.restitution != 0:
        raise ValueError(
            f"optimize: the throw solution (a) in the NLP assumes plastic impact; process.restitution is "
            f"{process.restitution:g}, expected 0"
        )
    if "inclination" in opt.variables and process.gravity_direction is not None:
        raise ValueError(
            "optimize.variables.inclination turns the deck about z: give process.inclination, not "
            "process.gravity_direction"
        )


# -- the design problem (issue 3) ------------------------------------------------


#: A value in the unit of the key it is under (a design variable's bound, a parameter's range): a number in that SI
#: unit or a string with a unit; the unit depends on the key, so the schema states none.
KEYED_QUANTITY = {
    "anyOf": [
        {"type": "number", "description": "SI value in the unit of the parameter it bounds"},
        {"type": "string", "description": "a value with a unit, e.g. '20 kN/m'"},
    ]
}


class DesignVariable(Strict):
    """One model parameter set free between bounds (SI after loading)."""

    lower: Annotated[float, WithJsonSchema(KEYED_QUANTITY)] = Field(
        description="lower bound, in the parameter's unit (units allowed)"
    )
    upper: Annotated[float, WithJsonSchema(KEYED_QUANTITY)] = Field(
        description="upper bound, in the parameter's unit (units allowed)"
    )
    initial: Optional[Annotated[float, WithJsonSchema(KEYED_QUANTITY)]] = Field(
        None, description="start value (default: the config's value, clipped to the bounds)"
    )

    @model_validator(mode="after")
    def _ordered(self):
        if not self.lower < self.upper:
            raise ValueError(f"lower ({self.lower:.6g}) must be below upper ({self.upper:.6g})")
        if self.initial is not None and not self.lower <= self.initial <= self.upper:
            raise ValueError(f"initial ({self.initial:.6g}) must lie within [{self.lower:.6g}, {self.upper:.6g}]")
        return self


#: Design variables that are not model parameters: the deck's inclination (``process.inclination``), rad.
PROCESS_VARIABLES = {"inclination": "rad"}


#: A parameter's [low, high] (``sensitivity.ranges``), as a config writes it.
RANGE_JSON = WithJsonSchema(
    {
        "anyOf": [
            {
                "type": "object",
                "additionalProperties": {
                    "type": "array",
                    "prefixItems": [KEYED_QUANTITY, KEYED_QUANTITY],
                    "minItems": 2,
                    "maxItems": 2,
                },
            },
            {"type": "null"},
        ]
    }
)


#: The throw index at which a flight lasts exactly one period, sqrt(1 + pi^2) (the same value as
#: :data:`vsopt.analysis.material.deck.KV_ONE_PERIOD`, which the config may not import; a test keeps them equal).
KV_ONE_PERIOD = math.sqrt(1.0 + math.pi**2)

#: |alpha| must stay below this (a deck at 90 deg stands on its edge).
_RIGHT_ANGLE = math.pi / 2


def _known_parameter(name) -> None:
    if name not in PARAMETER_UNITS:
        hint = difflib.get_close_matches(str(name), PARAMETER_UNITS, n=1)
        extra = f" (did you mean {hint[0]!r}?)" if hint else ""
        raise ValueError(f"unknown parameter {excerpt(name)}{extra}; expected one of {', '.join(PARAMETER_UNITS)}")


def _in_range(name: str, what: str, value: float) -> None:
    """A value given for parameter ``name`` obeys the parameter's own rules (one table)."""
    problem = PARAMETER_INFO[name].problem(value)
    if problem is not None:
        raise ValueError(f"{name}.{what}: {problem}")


def _design_variables(v):
    """Convert each variable's bounds with the unit of the parameter it names; check them like the parameter."""
    if not isinstance(v, dict) or not v:
        raise ValueError("expected a non-empty mapping of parameter names to {lower, upper[, initial]}")
    out = {}
    for name, spec in v.items():
        if name not in PROCESS_VARIABLES:
            _known_parameter(name)
        if not isinstance(spec, dict):
            raise ValueError(
                f"{name}: expected a mapping with lower, upper and optionally initial, got {excerpt(spec)}"
            )
        conv = {}
        for key, val in spec.items():
            if key in ("lower", "upper", "initial") and val is not None:
                try:
                    conv[key] = to_si(val, PROCESS_VARIABLES.get(name) or PARAMETER_UNITS[name])
                except ValueError as exc:
                    raise ValueError(f"{name}.{key}: {exc}") from None
                if name in PROCESS_VARIABLES:
                    if not abs(conv[key]) < _RIGHT_ANGLE:
                        raise ValueError(
                            f"{name}.{key}: {math.degrees(conv[key]):.6g} deg must lie strictly between "
                            "-90 and 90 deg (the deck's inclination)"
                        )
                else:
                    _in_range(name, key, conv[key])
            else:
                conv[key] = val
        out[name] = conv
    return out


class Objective(Strict):
    """minimize  -along_mean / along_reference + weights x (mean squared transverse ratio, ellipticity; spread^2).

    ``kind: max_transport`` replaces the first term by -transport_mean / transport_reference (the material's
    mean transport velocity by the throw solution (a), issue 13); ``kind: target_transport`` holds the mean at
    ``transport_target`` and minimizes the transport spread over the surface (plus the weighted terms).
    """

    kind: Literal["along", "max_transport", "target_transport"] = Field(
        "along",
        description="along (the along amplitude), max_transport, or target_transport (least spread at a target)",
    )
    transport_reference: _quantity("m/s", positive=True) = Field(
        0.1, description="transport velocity that scales the max_transport objective, m/s"
    )
    transport_target: Optional[_quantity("m/s", positive=True)] = Field(
        None, description="target_transport: the mean transport velocity to reach, m/s"
    )

    along_reference: PositiveLength = Field(1e-3, description="amplitude that scales the objective, m")
    transverse_weight: _quantity("1", nonnegative=True) = Field(
        0.0, description="weight of the mean squared transverse ratio"
    )
    ellipticity_weight: _quantity("1", nonnegative=True) = Field(
        0.0, description="weight of the mean squared ellipticity"
    )
    spread_weight: _quantity("1", nonnegative=True) = Field(
        0.0, description="weight of the squared along-amplitude spread"
    )

    @model_validator(mode="after")
    def _target(self):
        if self.kind == "target_transport" and self.transport_target is None:
            raise ValueError("kind target_transport needs transport_target (the mean transport velocity, e.g. 0.2 m/s)")
        if self.kind != "target_transport" and self.transport_target is not None:
            raise ValueError(f"transport_target is used by kind target_transport only (kind is {self.kind})")
        return self

    @property
    def transport(self) -> bool:
        """The objective is the material's transport (needs the throw solution in the NLP)."""
        return self.kind != "along"


def _band(v):
    """[min, max] of the throw index: both inside the throw regime (1, sqrt(1 + pi^2)], min below max."""
    if v is None:
        return None
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ValueError(f"expected [min, max], got {excerpt(v)}")
    lo, hi = (to_si(x, "1") for x in v)
    if not lo < hi:
        raise ValueError(f"min ({lo:.6g}) must be below max ({hi:.6g})")
    if not 1.0 < lo:
        raise ValueError(
            f"min ({lo:.6g}) must be above 1: below Kv = 1 the material does not lift off, and the throw "
            "solution's lift-off phase asin(1/Kv) has an infinite derivative at 1"
        )
    if hi > KV_ONE_PERIOD * (1 + 1e-12):
        raise ValueError(
            f"max ({hi:.6g}) must not exceed sqrt(1 + pi^2) = {KV_ONE_PERIOD:.6f}: beyond it a flight lasts "
            "longer than one period and the throw solution (a) does not hold"
        )
    return (lo, hi)


class Limits(Strict):
    """Constraints of the design problem; a limit set to null is dropped."""

    transverse_ratio: Optional[_quantity("1", positive=True)] = Field(
        0.05, description="max transverse/along at every point"
    )
    ellipticity: Optional[_quantity("1", positive=True)] = Field(
        0.05, description="max minor/major semi-axis at every point"
    )
    along_spread: Optional[_quantity("1", positive=True)] = Field(
        0.10, description="max (max - min)/mean of the along amplitude"
    )
    along_min: Optional[PositiveLength] = Field(None, description="min along amplitude at every point, m")
    along_mean: Optional[PositiveLength] = Field(None, description="min mean along amplitude over the surface, m")
    frequency_margin: Optional[Annotated[float, Field(gt=0, lt=1)]] = Field(
        0.20, description="every natural frequency at least this fraction away from the excitation frequency"
    )
    max_angle: Optional[_quantity("rad", positive=True)] = Field(
        0.08726646259971647, description="|psi|, |theta|, |phi| on the orbit (small-angle assumption), rad"
    )
    amplitude: _state_map(_POS_UNITS, "max amplitude of {c} (none where absent)") = Field(
        default_factory=dict, description="max amplitude per coordinate"
    )
    foundation_force: Optional[_quantity("N", positive=True)] = Field(
        None, description="max resultant dynamic force of the springs and coupling on the foundation, N"
    )
    transmissibility: Optional[_quantity("1", positive=True)] = Field(
        None, description="max resultant force on the foundation over the exciting force m_d e omega^2"
    )
    isolation_ratio: Optional[Annotated[float, Field(gt=1)]] = Field(
        None, description="min f_drive / f_n for every natural frequency below the drive (needs frequency_margin)"
    )
    passage_amplitude: Optional[PositiveLength] = Field(
        None,
        description="max steady amplitude of O1 along the excitation at any speed below the drive under "
        "m_d e Omega^2 (passage through resonance; needs frequency_margin), m",
    )
    passage_force: Optional[_quantity("N", positive=True)] = Field(
        None,
        description="max steady resultant force on the foundation at any speed below the drive under "
        "m_d e Omega^2 (passage through resonance; needs frequency_margin), N",
    )
    passage_method: Literal["resonance", "grid"] = Field(
        "resonance",
        description="how the NLP evaluates the passage limits: the harmonic solution at each mode's "
        "single-mode peak and at the drive (resonance), or on a grid of 12 speeds around each mode and 8 up to the "
        "drive (grid; 7.5x the NLP unknowns in configs/optimize.yaml); the fine sweep verifies either "
        "(vsopt/optimize/passage.py)",
    )
    spring_stress: Optional[_quantity("Pa", positive=True)] = Field(
        None,
        description="max bending stress amplitude of the leaf springs at the operating point, at every corner "
        "of every leaf (needs a springs: section), Pa",
    )
    goodman_safety: Optional[_quantity("1", positive=True)] = Field(
        None,
        description="min Goodman safety factor of the leaf springs at the operating point (needs a springs: section)",
    )
    throw_index: Annotated[Optional[tuple[float, float]], BeforeValidator(_band)] = Field(
        None,
        description="[min, max] band of the throw index Kv at every sieve point, inside (1, sqrt(1 + pi^2)] "
        "(the throw regime, where the throw solution (a) holds), e.g. [2, 3.29]",
    )
    transport_min: Optional[_quantity("m/s", positive=True)] = Field(
        None, description="min transport speed of the material at every sieve point (throw solution (a)), m/s"
    )
    transport_spread: Optional[_quantity("1", positive=True)] = Field(
        None, description="max (max - min)/mean of the transport speed over the surface (throw solution (a))"
    )

    @property
    def transport(self) -> bool:
        """A limit on the material's transport is set (needs the throw solution in the NLP)."""
        return self.transport_min is not None or self.transport_spread is not None

    @model_validator(mode="after")
    def _modes_needed(self):
        # these limits are written on the margin's mode unknowns (vsopt/optimize/margin.py)
        need = [k for k in ("isolation_ratio", "passage_amplitude", "passage_force") if getattr(self, k) is not None]
        if need and self.frequency_margin is None:
            raise ValueError(
                f"limits {', '.join(need)} need a frequency_margin (they are written on its mode unknowns); "
                "set optimize.limits.frequency_margin"
            )
        return self


#: Intervals of each periodic transcription when ``optimize.periodic.intervals`` is not given.
DEFAULT_INTERVALS = {"collocation": 24, "shooting": 20}


class Periodic(Strict):
    """Transcription of the periodic orbit used by the periodic path."""

    transcription: Literal["collocation", "shooting"] = "collocation"
    intervals: Optional[Annotated[int, Field(ge=4, le=400)]] = Field(
        None, description="default " + ", ".join(f"{n} ({t})" for t, n in DEFAULT_INTERVALS.items())
    )
    degree: Annotated[int, Field(ge=1, le=9)] = 3
    scheme: Literal["radau", "legendre"] = Field("legendre", description="Legendre (Gauss) points: order 2 degree")

    def interval_count(self) -> int:
        """The intervals given, or the transcription's default (:data:`DEFAULT_INTERVALS`)."""
        return self.intervals or DEFAULT_INTERVALS[self.transcription]


class Solver(Strict):
    max_iter: Annotated[int, Field(gt=0)] = 500
    tol: PositiveNumber = 1e-8
    multistart: Annotated[int, Field(ge=0, le=1000)] = Field(0, description="extra starts sampled in the bounds")
    seed: int = 0
    print_level: Annotated[int, Field(ge=0, le=12)] = 0
    confirm_infeasible: Annotated[int, Field(ge=1, le=1000)] = Field(
        20, description="starts (seeded, in all) that must all be infeasible before a case is reported infeasible"
    )


class Verification(Strict):
    along_rtol: PositiveNumber = Field(2e-3, description="re-simulated vs optimized along amplitude, relative")
    ratio_atol: PositiveNumber = Field(
        2e-3, description="re-simulated vs optimized transverse ratio and ellipticity, absolute"
    )
    transport_rtol: Annotated[float, Field(gt=0, lt=1)] = Field(
        0.05,
        description="particle simulation (b) vs the NLP's throw solution (a): transport speed at every point, relative "
        "((a) neglects slip in contact: docs/process.md)",
    )
    flight_rtol: Annotated[float, Field(gt=0, lt=1)] = Field(
        1e-6, description="particle simulation (b) vs throw solution (a): flight time at every point, relative"
    )


class Optimize(Strict):
    """The design problem: variables, objective, limits, evaluation path, solver."""

    variables: Annotated[dict[str, DesignVariable], BeforeValidator(_design_variables)] = Field(
        description="model parameters set free, each {lower, upper[, initial]} in its unit; also the deck's "
        "inclination (rad, strictly within +-90 deg; needs a process: section with inclination)"
    )
    objective: Objective = Field(default_factory=Objective)
    limits: Limits = Field(default_factory=Limits)
    path: Literal["harmonic+periodic", "harmonic", "periodic"] = Field(
        "harmonic+periodic", description="harmonic, periodic, or harmonic then periodic refinement"
    )
    periodic: Periodic = Field(default_factory=Periodic)
    solver: Solver = Field(default_factory=Solver)
    verification: Verification = Field(default_factory=Verification)


def _ranges(v):
    """{name: [low, high]} with each bound in the parameter's unit (units allowed)."""
    if v is None:
        return {}
    if not isinstance(v, dict):
        raise ValueError("expected a mapping of parameter names to [low, high]")
    out = {}
    for name, pair in v.items():
        _known_parameter(name)
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            raise ValueError(f"{name}: expected [low, high], got {excerpt(pair)}")
        try:
            lo, hi = (to_si(x, PARAMETER_UNITS[name]) for x in pair)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
        _in_range(name, "low", lo)
        _in_range(name, "high", hi)
        if not lo < hi:
            raise ValueError(f"{name}: low ({lo:.6g}) must be below high ({hi:.6g})")
        out[name] = (lo, hi)
    return out


def _parameter_list(v):
    if v is None:
        return None
    if not isinstance(v, list) or not v:
        raise ValueError("expected a non-empty list of parameter names")
    for name in v:
        _known_parameter(name)
    return list(dict.fromkeys(v))


class SensitivitySettings(Strict):
    """`vsopt sensitivity`: which parameters vary, over which ranges, how many samples."""

    parameters: Annotated[Optional[list[str]], BeforeValidator(_parameter_list)] = Field(
        None, description="parameters of the global analysis (default: every parameter whose value is not zero)"
    )
    relative: Annotated[float, Field(gt=0, lt=1)] = Field(0.2, description="default range: nominal x (1 +- relative)")
    ranges: Annotated[dict[str, tuple[float, float]], BeforeValidator(_ranges), RANGE_JSON] = Field(
        default_factory=dict, description="explicit [low, high] per parameter, in its unit"
    )
    samples: Annotated[int, Field(ge=64, le=65536)] = Field(
        1024, description="Sobol base sample count N (a power of 2)"
    )
    morris_trajectories: Annotated[int, Field(ge=4, le=10000)] = 100
    morris_levels: Annotated[int, Field(ge=2, le=20)] = 4
    bootstrap: Annotated[int, Field(ge=10, le=10000)] = 200
    confidence: Annotated[float, Field(gt=0.5, lt=1)] = 0.95
    seed: int = 0

    @model_validator(mode="after")
    def _power_of_two(self):
        if self.samples & (self.samples - 1):
            raise ValueError(f"samples ({self.samples}) must be a power of 2 for Sobol' sequences, e.g. 1024")
        return self


# -- the machine's whole life (issue 12) --------------------------------------------

NonnegativeSpeed = _quantity("rad/s", nonnegative=True)
Torque = _quantity("N*m", nonnegative=True)
Pressure = _quantity("Pa", positive=True)


class SpeedProfileSettings(Strict):
    """A prescribed shaft speed: a linear ramp up from rest, down from the steady orbit, or knots."""

    kind: Literal["ramp_up", "ramp_down", "piecewise"] = Field(description="ramp_up, ramp_down or piecewise")
    ramp: Optional[Duration] = Field(None, description="ramp time (ramp_up, ramp_down), s")
    speed: Optional[AngularVelocity] = Field(None, description="speed ramped to or from (default drive.omega), rad/s")
    points: Optional[list[tuple[NonnegativeTime, NonnegativeSpeed]]] = Field(
        None,
        description="piecewise: [[t, Omega], ...] from t = 0, times increasing; a start above 0 starts on its steady orbit",
    )

    @model_validator(mode="after")
    def _complete(self):
        if self.kind == "piecewise":
            if not self.points or len(self.points) < 2:
                raise ValueError("a piecewise profile needs points: [[t, Omega], ...] with at least two knots")
            times = [t for t, _ in self.points]
            if times[0] != 0 or any(b <= a for a, b in zip(times, times[1:])):
                raise ValueError(f"piecewise profile times must start at 0 s and increase, got {times}")
            if self.ramp is not None or self.speed is not None:
                raise ValueError("a piecewise profile takes points only (no ramp or speed)")
        else:
            if self.ramp is None:
                raise ValueError(f"a {self.kind} profile needs ramp (the ramp time, e.g. 10 s)")
            if self.points is not None:
                raise ValueError(f"a {self.kind} profile takes ramp (and speed), not points")
        return self


class MotorSettings(Strict):
    """A motor whose torque curve drives the shafts; the speed is solved for. ``none``: coast-down on friction."""

    kind: Literal["dc", "induction", "none"] = Field(
        description="dc (L0 (1 - Omega/Omega_idle)), induction (Kloss) or none"
    )
    stall_torque: Optional[Torque] = Field(None, description="DC: torque at rest L0, N m")
    idle_speed: Optional[AngularVelocity] = Field(None, description="DC: no-load speed, rad/s")
    breakdown_torque: Optional[Torque] = Field(None, description="induction: Kloss breakdown torque, N m")
    synchronous_speed: Optional[AngularVelocity] = Field(None, description="induction: synchronous speed, rad/s")
    breakdown_slip: Optional[Annotated[float, Field(gt=0, lt=1)]] = Field(None, description="induction: breakdown slip")
    inertia: Inertia = Field(description="rotor and shafts referred to the shaft line, kg m^2")
    friction_torque: Torque = Field(0.0, description="bearing friction, Coulomb part, N m")
    viscous_friction: _quantity("N*m*s", nonnegative=True) = Field(
        0.0, description="bearing friction, viscous part, N m s"
    )
    start: Literal["rest", "steady"] = Field("rest", description="from rest, or from the steady orbit at drive.omega")

    @model_validator(mode="after")
    def _complete(self):
        need = {
            "dc": ("stall_torque", "idle_speed"),
            "induction": ("breakdown_torque", "synchronous_speed", "breakdown_slip"),
            "none": (),
        }[self.kind]
        missing = [k for k in need if getattr(self, k) is None]
        if missing:
            raise ValueError(f"a {self.kind} motor needs {', '.join(missing)}")
        if self.kind == "none" and self.start == "rest":
            raise ValueError("a coast-down (motor kind none) starts from the steady orbit: set start: steady")
        return self


class TransientSettings(Strict):
    """Start-up, run-down or a motor drive with the shaft angle as a state (issue 12, section 1)."""

    duration: Duration = Field(description="simulated time, s")
    profile: Optional[SpeedProfileSettings] = Field(None, description="a prescribed speed profile")
    motor: Optional[MotorSettings] = Field(None, description="a motor torque curve (speed solved for)")
    excitation: Literal["unbalance", "constant"] = Field(
        "unbalance",
        description="unbalance m_d e (Omega^2 sin phi - Omega' cos phi), or constant amplitude m_d e omega^2 sin phi",
    )
    near_band: Annotated[float, Field(gt=0, lt=0.5)] = Field(
        0.05, description="the speed counts as near a natural frequency within this fraction of it"
    )

    @model_validator(mode="after")
    def _one_drive(self):
        if (self.profile is None) == (self.motor is None):
            raise ValueError(
                "a transient: section needs exactly one of profile (a prescribed speed) or motor (a torque curve)"
            )
        return self


class LeafSprings(Strict):
    """Leaf-spring geometry and material (issue 12, section 3); bending about the thin side gives ky."""

    length: PositiveLength = Field(description="free length of each leaf, m")
    width: PositiveLength = Field(description="width (along z_sp), m")
    thickness: PositiveLength = Field(description="thickness (along y_sp, the soft direction), m")
    youngs_modulus: Pressure = Field(description="Young's modulus, Pa")
    ends: Literal["fixed-guided", "cantilever"] = Field("fixed-guided", description="end conditions of each leaf")
    ultimate_strength: Pressure = Field(description="ultimate tensile strength, Pa")
    endurance_limit: Pressure = Field(description="fatigue endurance limit (fully reversed bending), Pa")
    mean_stress: _quantity("Pa", nonnegative=True) = Field(0.0, description="static (preload) bending stress, Pa")
    stiffness_rtol: Annotated[float, Field(gt=0, lt=1)] = Field(
        0.05, description="beam stiffness vs configured ky, kz: relative difference reported as disagreeing above this"
    )

    @model_validator(mode="after")
    def _strengths(self):
        if self.endurance_limit >= self.ultimate_strength:
            raise ValueError(
                f"endurance_limit ({self.endurance_limit:.4g} Pa) must be below ultimate_strength ({self.ultimate_strength:.4g} Pa)"
            )
        if self.mean_stress >= self.ultimate_strength:
            raise ValueError("mean_stress must be below ultimate_strength")
        return self


# -- what the material does (issue 13) ------------------------------------------


class ParticleSimulation(Strict):
    """Method (b): the event-driven simulation of one particle on the deck's periodic motion."""

    max_periods: Annotated[int, Field(ge=4, le=2000)] = Field(200, description="periods simulated at most")
    average_periods: Annotated[int, Field(ge=1, le=200)] = Field(
        1, description="periods averaged once periodic (and at the end when it never gets periodic)"
    )
    periodic_tol: Annotated[float, Field(gt=0, lt=1e-3)] = Field(
        1e-11, description="relative change of the period's transport and flight that counts as periodic"
    )


class Process(Strict):
    """How the machine stands and what the material is (issue 13); gravity acts on the material only.

    The deck is the frame's y-z plane, normal x. ``inclination`` alpha turns it about z:
    gravity in frame coordinates is g (-cos alpha, sin alpha, 0), so alpha > 0 means +y runs down
    the slope and alpha < 0 up it. ``gravity_direction`` gives the direction explicitly instead.
    """

    inclination: Optional[Angle] = Field(None, description="deck inclination alpha about z, rad (+y down the slope)")
    gravity_direction: Optional[tuple[float, float, float]] = Field(
        None, description="direction of gravity in frame coordinates (normalized; x component < 0: the deck faces up)"
    )
    gravity: _quantity("m/s^2", positive=True) = Field(9.81, description="gravitational acceleration, m/s^2")
    friction: _quantity("1", nonnegative=True) = Field(0.5, description="Coulomb friction coefficient material/deck")
    restitution: Annotated[float, Field(ge=0, lt=1)] = Field(0.0, description="normal restitution (0 plastic)")
    bed_mass: Optional[_quantity("kg", nonnegative=True)] = Field(
        None, description="mass of the material bed on the sieve, kg (acts on the frame)"
    )
    bed_loads: tuple[Annotated[float, Field(ge=0, le=2)], ...] = Field(
        (), description="bed masses, as fractions of M, of the load comparison in the report (e.g. [0, 0.1, 0.2])"
    )
    particle: ParticleSimulation = Field(default_factory=ParticleSimulation)

    @model_validator(mode="after")
    def _orientation(self):
        if self.inclination is not None and self.gravity_direction is not None:
            raise ValueError("give either inclination (the deck turned about z) or gravity_direction, not both")
        if self.inclination is not None and not abs(self.inclination) < 1.5707963267948966:
            raise ValueError(f"inclination = {self.inclination:.6g} rad must lie strictly between -90 and 90 deg")
        if self.gravity_direction is not None:
            g = self.gravity_direction
            norm = sum(c * c for c in g) ** 0.5
            if norm == 0:
                raise ValueError("gravity_direction must not be the zero vector")
            if not g[0] / norm < -1e-9:
                raise ValueError(
                    f"gravity_direction {list(g)} has x component >= 0: the deck's normal x must point up "
                    "(gravity's x component must be negative)"
                )
        return self


Config.model_rebuild()
