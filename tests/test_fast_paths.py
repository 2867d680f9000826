"""The fast paths of a command agree with what they replace: each against the slower original, in one run.

* point displacements in bulk (numpy, R once an instant) against the CasADi map of ``displacement_point``
  over every (instant, point), for both kinematic variants;
* the flat-top window and the prominent-peak search (numpy) against scipy.signal;
* the unit table of :mod:`vsopt.config.units` against pint.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vsopt.analysis import spectrum
from vsopt.analysis.sieve import surface_points
from vsopt.config import units
from vsopt.model import ModelVariant, SeparatorModel

EPS = np.finfo(float).eps


@pytest.fixture(scope="module", params=["small_angle", "exact"])
def variant_model(request):
    return SeparatorModel.build(ModelVariant(request.param))


def casadi_displacement(model, q, params, pts):
    """The original: displacement_point mapped over every (instant, point) pair."""
    f = model.displacement_point.map(q.shape[0] * pts.shape[0])
    d = np.array(f(np.repeat(q, len(pts), axis=0).T, params.vector(), np.tile(pts, (len(q), 1)).T)).T
    return d.reshape(len(q), len(pts), 3)


@pytest.mark.parametrize("angle", [1e-3, 0.3])  # the separator's milliradians, and far beyond the small-angle range
def test_bulk_displacement_matches_casadi(variant_model, params, angle):
    rng = np.random.default_rng(7)
    q = np.hstack([rng.normal(0, 2e-3, (200, 3)), rng.normal(0, angle, (200, 3))])
    pts = surface_points(params, (5, 5))
    fast = variant_model.displacement(q, params, pts)
    slow = casadi_displacement(variant_model, q, params, pts)
    assert fast.shape == slow.shape == (200, 25, 3)
    # the same sums in another order: a few roundings of the largest term, |q| + |R r| + |r|
    scale = np.abs(q[:, None, :3]).max() + 2 * np.abs(pts).max()
    assert np.max(np.abs(fast - slow)) <= 8 * EPS * scale
    # and it is a displacement, not zero: eq. (9) at one point by hand, small-angle R = I + [angles]x
    if variant_model.variant.kinematics == "small_angle":
        psi, theta, phi = q[0, 3:]
        R = np.array([[1, -phi, theta], [phi, 1, -psi], [-theta, psi, 1]])
        np.testing.assert_allclose(fast[0, 3], q[0, :3] + R @ pts[3] - pts[3], rtol=0, atol=8 * EPS * scale)


def test_bulk_displacement_at_rest_is_zero(variant_model, params):
    pts = surface_points(params, (3, 3))
    assert np.array_equal(variant_model.displacement(np.zeros((2, 6)), params, pts), np.zeros((2, 9, 3)))


@pytest.mark.parametrize("n", [1, 2, 3, 10, 11, 1000, 10001])
def test_flat_top_window_is_scipys(n):
    scipy_signal = pytest.importorskip("scipy.signal")
    assert np.array_equal(spectrum.flat_top_window(n), scipy_signal.windows.flattop(n, sym=False))


def test_prominent_peaks_are_scipys():
    """Random records, continuous and with plateaus (integers), at random thresholds; and a real spectrum."""
    scipy_signal = pytest.importorskip("scipy.signal")
    rng = np.random.default_rng(3)
    for trial in range(1500):
        n = int(rng.integers(1, 300))
        x = rng.integers(0, 6, n).astype(float) if trial % 2 else rng.random(n)
        p = float(rng.random() * 2)
        assert np.array_equal(spectrum.prominent_peaks(x, p), scipy_signal.find_peaks(x, prominence=p)[0]), (x, p)
    t = np.arange(4000) * 1e-3
    x = np.sin(2 * np.pi * 17.3 * t) * np.exp(-t) + 0.3 * np.sin(2 * np.pi * 41 * t) + 1e-3 * rng.normal(size=t.size)
    for window in spectrum.WINDOWS:
        _, P = spectrum.amplitude_spectrum(t, x, window)
        for rel in (0.001, 0.01, 0.1):
            expected = scipy_signal.find_peaks(P[1:], prominence=rel * P[1:].max())[0]
            assert expected.size >= 2
            assert np.array_equal(spectrum.prominent_peaks(P[1:], rel * P[1:].max()), expected)


def test_local_maxima_flat_tops_and_ends():
    assert list(spectrum.local_maxima(np.array([3.0, 1, 2, 2, 2, 1, 5]))) == [3]  # the middle of the plateau
    assert list(spectrum.local_maxima(np.array([1.0, 2, 2]))) == []  # a plateau running to the end is no peak
    assert list(spectrum.local_maxima(np.array([1.0, 2, 2, 1]))) == [1]  # even plateau: the middle rounded down


#: Field units a quantity is converted to (those of the config schema).
FIELD_UNITS = ("kg", "m", "s", "Hz", "N", "N/m", "N/m^2", "N*s/m", "kg*m^2", "m/s", "rad", "rad/s", "rad/s^2", "1")
#: Compounds a config writes, read by the table.
COMPOUNDS = [
    ("1.8e6 N/m", "N/m"),
    ("1500 N*s/m", "N*s/m"),
    ("0.31 kg*m^2", "kg*m^2"),
    ("3 kN/m", "N/m"),
    ("2 m/s^2", "m/s^2"),
    ("2 m/s**2", "m/s^2"),
    ("4 mm/ms", "m/s"),
    ("1000 rpm", "rad/s"),
    ("16 Hz", "rad/s"),
    ("30 deg/s", "rad/s"),
    ("5 deg/s^2", "rad/s^2"),
    ("7 g*cm^2", "kg*m^2"),
    ("210 GPa", "N/m^2"),
    ("1e-3 mm", "m"),
    ("-3 deg", "rad"),
    ("0.5 kN*s/m", "N*s/m"),
]


def _pint_si(text: str, target: str) -> float | None:
    """The original rule, pint only: number and unit, cycles per second on a shaft; None for a wrong dimension."""
    pint = pytest.importorskip("pint")
    ureg = units.registry()
    number, _, rest = text.partition(" ")
    q = ureg.Quantity(float(number), ureg.parse_units(rest.replace("^", "**")))
    if target == "rad/s" and not (set(dict(q.unit_items())) & units.ANGLE_UNITS):
        q = q * (2 * math.pi)
    try:
        return float(q.to(target.replace("^", "**")).magnitude)
    except pint.DimensionalityError:
        return None


@pytest.mark.parametrize("name", sorted(units.FAST_UNITS))
def test_each_table_unit_agrees_with_pint(name):
    """Every entry of the table, into every field unit of its dimension (as pint reads it), and refused where
    pint refuses it; its pint name is pint's own (which decides whether it is an angle)."""
    pint_name = units.FAST_UNITS[name][2]
    assert dict(units.registry().Quantity(1, name).unit_items()) == {pint_name: 1}
    converted = 0
    for target in FIELD_UNITS:
        expected = _pint_si(f"2.5 {name}", target)
        if expected is None:
            with pytest.raises(units.UnitError, match="wrong dimension"):
                units.to_si(f"2.5 {name}", target)
        else:
            assert units.table_si(2.5, name, target) == pytest.approx(expected, rel=4 * EPS, abs=0)
            converted += 1
    assert converted >= 1


@pytest.mark.parametrize("text, target", COMPOUNDS)
def test_table_compounds_agree_with_pint(text, target):
    number, _, rest = text.partition(" ")
    fast = units.table_si(float(number), rest.replace("^", "**"), target)
    assert fast is not None, "read by the table"
    assert fast == pytest.approx(_pint_si(text, target), rel=4 * EPS, abs=0)
    assert units.to_si(text, target) == fast


def test_the_example_configs_need_no_pint():
    """A subprocess loads every shipped config: the table reads all their units, so pint is never imported."""
    import subprocess
    import sys
    from pathlib import Path

    code = (
        "import sys, glob\nfrom vsopt.config import load_config\n"
        "paths = sorted(glob.glob('configs/*.yaml'))\nfor p in paths: load_config(p)\n"
        "print(len(paths), 'pint' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=str(Path(__file__).resolve().parents[1]),
    )
    n, loaded = out.stdout.split()
    assert int(n) >= 5 and loaded == "False"


@pytest.mark.parametrize(
    "text, target", [("3 mm", "s"), ("5 blorbs", "m"), ("2 m m", "m"), ("1e308 GPa", "N/m^2"), ("2 meter", "m")]
)
def test_beyond_the_table_pint_reads_or_refuses(text, target):
    """A wrong dimension, a unit beyond the table, an overflow: pint reads it, or refuses it in its words."""
    number, _, rest = text.partition(" ")
    assert units.table_si(float(number), rest, target) is None
    if text == "2 meter":
        assert units.to_si(text, target) == 2.0
    else:
        with pytest.raises(units.UnitError):
            units.to_si(text, target)
