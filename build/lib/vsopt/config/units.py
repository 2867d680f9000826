"""Units at the edge: turn "235 mm", "30 deg" or "1000 rpm" into SI floats, once.

Plain numbers are taken as SI. Strings are parsed by pint and converted to the
field's SI unit; a wrong dimension or an unknown unit is a :class:`UnitError`
that names the value and what was expected.
"""

from __future__ import annotations

import math
from functools import lru_cache

import pint

#: Units of angle. pint treats the radian as dimensionless, so "16 Hz" would be
#: taken as 16 rad/s; for an angular velocity a value without one of these units
#: is read as cycles per second (Hz means revolutions per second: x 2 pi).
_ANGLE_UNITS = frozenset(
    {"radian", "degree", "revolution", "turn", "arcminute", "arcsecond", "revolutions_per_minute", "revolutions_per_second"}
)

#: Human names of the SI units used by vsopt, for messages.
DIMENSION_NAMES = {
    "kg": "a mass",
    "kg*m^2": "a moment of inertia",
    "N/m": "a stiffness",
    "N*s/m": "a damping coefficient",
    "m": "a length",
    "rad": "an angle",
    "rad/s": "an angular velocity",
    "s": "a time",
    "Hz": "a frequency",
    "m/s": "a velocity",
    "rad/s^2": "an angular acceleration",
    "N": "a force",
    "1": "a plain number",
}


class UnitError(ValueError):
    """A value that cannot be read as a quantity of the expected unit."""


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    """The one pint registry (built lazily; read-only after construction)."""
    return pint.UnitRegistry()


def _expected(unit: str) -> str:
    return f"{DIMENSION_NAMES.get(unit, 'a quantity')} in {unit} (a number in SI or a string such as '{_example(unit)}')"


def _example(unit: str) -> str:
    return {"m": "235 mm", "rad": "30 deg", "rad/s": "1000 rpm", "s": "10 s", "Hz": "80 Hz"}.get(unit, f"1.5 {unit}")


def to_si(value, unit: str) -> float:
    """Convert ``value`` (number or string with a unit) to a float in ``unit``.

    Examples
    --------
    >>> to_si("235 mm", "m")
    0.235
    >>> round(to_si("1000 rpm", "rad/s"), 4)
    104.7198
    """
    if isinstance(value, bool) or value is None:
        raise UnitError(f"got {value!r}; expected {_expected(unit)}")
    if isinstance(value, (int, float)):
        out = float(value)
    elif isinstance(value, str):
        out = _parse(value, unit)
    else:
        raise UnitError(f"got {value!r} ({type(value).__name__}); expected {_expected(unit)}")
    if not math.isfinite(out):
        raise UnitError(f"got {value!r}, which is not finite; expected {_expected(unit)}")
    return out


def _parse(text: str, unit: str) -> float:
    ureg = registry()
    try:
        q = ureg.Quantity(text.strip())
    except pint.UndefinedUnitError as exc:
        raise UnitError(f"unknown unit {', '.join(map(repr, exc.unit_names))} in {text!r}; expected {_expected(unit)}") from None
    except Exception:
        raise UnitError(f"cannot read {text!r} as a quantity; expected {_expected(unit)}") from None
    if not isinstance(q, pint.Quantity):  # a bare number in a string, e.g. "0.5"
        return float(q)
    if unit == "rad/s" and not (set(dict(q.unit_items())) & _ANGLE_UNITS):
        q = q * (2 * math.pi)  # Hz or 1/s on a shaft: cycles per second
    try:
        return float(q.to(unit.replace("^", "**")).magnitude)
    except pint.DimensionalityError:
        raise UnitError(f"{text!r} has the wrong dimension ({q.dimensionality}); expected {_expected(unit)}") from None
