"""Units at the edge: turn "235 mm", "30 deg" or "1000 rpm" into SI floats, once.

Plain numbers are taken as SI. Strings are converted to the field's SI unit; a wrong dimension or an
unknown unit is a :class:`UnitError` that names the value and what was expected.

The units a config usually holds ("235 mm", "30 deg", "1.8e6 N/m", "1000 rpm") are read from the
table :data:`FAST_UNITS` (products and quotients of its names only); anything else, and every
refusal, goes to pint, whose import and registry (about 0.5 s each) are then paid once. A test checks
every entry of the table against pint.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache

from .text import excerpt

#: Units of angle. pint treats the radian as dimensionless, so "16 Hz" would be
#: taken as 16 rad/s; for an angular velocity a value without one of these units
#: is read as cycles per second (Hz means revolutions per second: x 2 pi).
ANGLE_UNITS = frozenset(
    {
        "radian",
        "degree",
        "revolution",
        "turn",
        "arcminute",
        "arcsecond",
        "revolutions_per_minute",
        "revolutions_per_second",
    }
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
def registry():
    """The one pint registry (imported and built on first use; read-only after construction)."""
    import pint

    return pint.UnitRegistry()


#: Units read without pint: name -> (factor to SI, exponents of (kg, m, s), pint's name of the unit).
#: Angles are dimensionless, as in pint; pint's name says whether a unit is an angle (:data:`ANGLE_UNITS`).
FAST_UNITS = {
    "kg": (1.0, (1, 0, 0), "kilogram"),
    "g": (1e-3, (1, 0, 0), "gram"),
    "m": (1.0, (0, 1, 0), "meter"),
    "cm": (1e-2, (0, 1, 0), "centimeter"),
    "mm": (1e-3, (0, 1, 0), "millimeter"),
    "s": (1.0, (0, 0, 1), "second"),
    "ms": (1e-3, (0, 0, 1), "millisecond"),
    "min": (60.0, (0, 0, 1), "minute"),
    "Hz": (1.0, (0, 0, -1), "hertz"),
    "N": (1.0, (1, 1, -2), "newton"),
    "kN": (1e3, (1, 1, -2), "kilonewton"),
    "Pa": (1.0, (1, -1, -2), "pascal"),
    "kPa": (1e3, (1, -1, -2), "kilopascal"),
    "MPa": (1e6, (1, -1, -2), "megapascal"),
    "GPa": (1e9, (1, -1, -2), "gigapascal"),
    "rad": (1.0, (0, 0, 0), "radian"),
    "deg": (math.pi / 180, (0, 0, 0), "degree"),
    "rpm": (2 * math.pi / 60, (0, 0, -1), "revolutions_per_minute"),
}

#: A unit the table reads: names of :data:`FAST_UNITS` joined by * and /, each with an optional
#: single-digit exponent (read left to right, as pint reads them).
_FAST_TERM = re.compile(r"([*/]?)([A-Za-z]+)(?:\*\*([-+]?\d))?")


def table_units(expression: str) -> tuple[float, tuple[int, int, int], bool] | None:
    """Factor to SI, dimension and whether an angle unit is named, of a unit the table reads; else None."""
    factor, dims, angle, pos = 1.0, (0, 0, 0), False, 0
    while pos < len(expression):
        m = _FAST_TERM.match(expression, pos)
        if m is None or (pos == 0) != (m.group(1) == "") or m.group(2) not in FAST_UNITS:
            return None
        f, d, name = FAST_UNITS[m.group(2)]
        p = int(m.group(3) or 1) * (-1 if m.group(1) == "/" else 1)
        factor *= f**p
        dims = tuple(a + p * b for a, b in zip(dims, d))
        angle = angle or name in ANGLE_UNITS
        pos = m.end()
    return (factor, dims, angle) if pos else None


def table_si(magnitude: float, expression: str, unit: str) -> float | None:
    """``magnitude`` in ``expression`` converted to ``unit`` by the table, or None where pint must read it."""
    given, wanted = (
        table_units(expression),
        table_units(unit.replace("^", "**")) if unit != "1" else (1.0, (0, 0, 0), False),
    )
    if given is None or wanted is None or given[1] != wanted[1]:
        return None  # not in the table, or the wrong dimension: pint reads it and words the refusal
    scale = given[0] / wanted[0]
    if unit == "rad/s" and not given[2]:
        scale *= 2 * math.pi  # Hz or 1/s on a shaft: cycles per second (as below)
    # a submultiple (mm, g, ms, mN...) as a division by its whole divisor: "235 mm" is 235 / 1000 = 0.235,
    # the float a person means, where 235 * 1e-3 is 0.23500000000000001 (1e-3 is not exact in binary)
    divisor = round(1.0 / scale) if 0.0 < scale < 1.0 else 0
    out = magnitude / divisor if divisor and abs(divisor * scale - 1.0) < 1e-12 else magnitude * scale
    return out if math.isfinite(out) else None  # beyond a float: pint words it


def _expected(unit: str) -> str:
    return (
        f"{DIMENSION_NAMES.get(unit, 'a quantity')} in {unit} (a number in SI or a string such as '{_example(unit)}')"
    )


def _example(unit: str) -> str:
    return {"m": "235 mm", "rad": "30 deg", "rad/s": "1000 rpm", "s": "10 s", "Hz": "80 Hz"}.get(unit, f"1.5 {unit}")


def to_si(value, unit: str) -> float:
    """Convert ``value`` (number or string with a unit) to a float in ``unit``.

    Examples
    --------
    >>> to_si("290 mm", "m")
    0.29
    >>> round(to_si("1000 rpm", "rad/s"), 4)
    104.7198
    >>> to_si("1.8e6", "N/m")
    1800000.0
    """
    if isinstance(value, bool) or value is None:
        raise UnitError(f"got {excerpt(value)}; expected {_expected(unit)}")
    if isinstance(value, (int, float)):
        try:
            out = float(value)
        except OverflowError:  # an integer beyond any float (str() of it may itself be refused)
            digits = int(value.bit_length() * 0.30103) + 1
            raise UnitError(
                f"got an integer of about {digits} digits, beyond any float; expected {_expected(unit)}"
            ) from None
    elif isinstance(value, str):
        out = _parse(value, unit)
    else:
        raise UnitError(f"got {excerpt(value)} ({type(value).__name__}); expected {_expected(unit)}")
    if not math.isfinite(out):
        raise UnitError(f"got {excerpt(value)}, which is not finite; expected {_expected(unit)}")
    return out


#: The longest quantity string read ("1.5e6 N*s/m" is 11 characters).
MAX_QUANTITY_CHARS = 80

#: A number as a person writes it: sign, digits (with _ grouping), decimals, exponent; or nan/inf,
#: which are then refused as not finite with their own message.
_NUMBER = re.compile(
    r"\s*([-+]?(?:(?:\d(?:_?\d)*(?:\.(?:\d(?:_?\d)*)?)?|\.\d(?:_?\d)*)(?:[eE][-+]?\d+)?"
    r"|(?:nan|inf(?:inity)?)(?![^\W\d])))",
    re.IGNORECASE,
)

#: Tokens of a unit expression: names (pint's, with prefixes), operators, parentheses, the small
#: integer exponents of the unit's own algebra (m^2, s**-1, m²), and the 1 of "1/s".
_TOKEN = re.compile(
    r"(?P<space>\s+)|(?P<name>[^\W\d]+|[°%])|(?P<pow>\^|\*\*)(?P<exp>[-+]?\d)(?![\d.])|(?P<super>[⁻]?[¹²³])"
    r"|(?P<op>[*/·])|(?P<paren>[()])|(?P<one>1)(?=\s*/)"
)
_MAX_PARENS = 3


def _unit_expression(text: str) -> str | None:
    """The unit part in pint's syntax, or None where it is more than a unit.

    Only names, ``*``, ``/``, spaces, up to three levels of parentheses and single-digit
    exponents are accepted: pint would evaluate any arithmetic it is given
    (``9**9**9`` runs for minutes, ``2**2**2**2**2**2`` takes gigabytes), and a unit
    never needs more.
    """
    out, pos, depth, prev = [], 0, 0, None
    if text.startswith("/"):  # "100 /s": per second
        text = "1" + text
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            return None
        kind = m.lastgroup if m.lastgroup != "exp" else "pow"
        if kind in ("pow", "super") and prev not in ("name", "close"):
            return None  # an exponent of nothing, or of an exponent (a tower)
        if kind == "paren":
            depth += 1 if m.group() == "(" else -1
            if depth < 0 or depth > _MAX_PARENS:
                return None
            kind = "open" if m.group() == "(" else "close"
        if kind == "pow":
            out.append("**" + m.group("exp"))
        elif kind == "op":
            out.append("*" if m.group() == "·" else m.group())
        else:
            out.append(m.group())
        if kind != "space":
            prev = kind
        pos = m.end()
    if depth != 0 or prev in ("op", "open", "one", None):
        return None
    return "".join(out)


def _parse(text: str, unit: str) -> float:
    shown = excerpt(text)
    if len(text) > MAX_QUANTITY_CHARS:
        raise UnitError(
            f"{shown} is {len(text)} characters, more than the {MAX_QUANTITY_CHARS} a quantity may have; "
            f"expected {_expected(unit)}"
        )
    number = _NUMBER.match(text)
    if number is None:
        raise UnitError(f"cannot read {shown}: expected a number then a unit, {_expected(unit)}")
    magnitude = float(number.group(1).replace("_", ""))
    rest = text[number.end() :].strip()
    if not rest:  # a bare number in a string, e.g. "0.5": SI, as a plain number is
        return magnitude
    expression = _unit_expression(rest)
    if expression is None:
        raise UnitError(
            f"cannot read {shown}: expected a number then a unit such as 'N*s/m' or 'kg*m^2' "
            f"(no arithmetic); expected {_expected(unit)}"
        )
    fast = table_si(magnitude, expression, unit)
    if fast is not None:
        return fast
    import pint

    ureg = registry()
    try:
        units = ureg.parse_units(expression)
    except pint.UndefinedUnitError as exc:
        given = exc.unit_names if isinstance(exc.unit_names, (list, tuple)) else [exc.unit_names]
        names = ", ".join(excerpt(n) for n in given)
        raise UnitError(f"unknown unit {names} in {shown}; expected {_expected(unit)}") from None
    except Exception:
        raise UnitError(f"cannot read {shown} as a quantity; expected {_expected(unit)}") from None
    try:
        q = ureg.Quantity(magnitude, units)
    except Exception:  # e.g. an offset unit (degC) in a product
        raise UnitError(f"cannot read {shown} as a quantity; expected {_expected(unit)}") from None
    if unit == "rad/s" and not (set(dict(q.unit_items())) & ANGLE_UNITS):
        q = q * (2 * math.pi)  # Hz or 1/s on a shaft: cycles per second
    try:
        return float(q.to(unit.replace("^", "**")).magnitude)
    except pint.DimensionalityError:
        raise UnitError(f"{shown} has the wrong dimension ({q.dimensionality}); expected {_expected(unit)}") from None
    except (OverflowError, ZeroDivisionError):
        raise UnitError(f"{shown} is beyond the range of a float; expected {_expected(unit)}") from None


#: How a person writes a quantity of each SI unit in a config (the optimizer's export): the unit and the
#: factor from SI. Units not listed are written in SI.
WRITTEN_UNITS = {"m": ("mm", 1e3), "rad": ("deg", 180 / math.pi), "N/m": ("kN/m", 1e-3)}

#: Significant digits of a written quantity: 5e-7 relative, below anything a drawing or a test bench holds.
WRITTEN_DIGITS = 6


def written(value: float, unit: str, digits: int = WRITTEN_DIGITS) -> str:
    """``value`` (SI, in ``unit``) as a person writes it: "19.204 kN/m", "-250.002 mm", "39.0127 deg".

    Examples
    --------
    >>> written(19203.9978, "N/m")
    '19.204 kN/m'
    >>> written(-0.2500020096, "m")
    '-250.002 mm'
    >>> written(0.68085, "rad")
    '39.0098 deg'
    """
    shown, factor = WRITTEN_UNITS.get(unit, (unit, 1.0))
    return f"{float(value) * factor:.{digits}g} {shown}"
