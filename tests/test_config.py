"""Bad input gets a clear message naming the key, the value and what was expected."""

import re
from pathlib import Path

import pytest
import yaml
from conftest import BASELINE

from vsopt.config import load_config
from vsopt.config.units import to_si
from vsopt.errors import ConfigError

BASE_TEXT = BASELINE.read_text()


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "case.yaml"
    path.write_text(text)
    return path


def edit(mutate) -> str:
    data = yaml.safe_load(BASE_TEXT)
    mutate(data)
    return yaml.safe_dump(data, sort_keys=False)


def _set(section, key, value):
    def mutate(d):
        d[section][key] = value

    return mutate


def _drop(section, key):
    def mutate(d):
        del d[section][key]

    return mutate


CASES = [
    ("typo", _set("parameters", "kxx", 5.0), ["parameters.kxx", "unknown key", "parameters.kx"]),
    ("unknown-section", lambda d: d.update(solver={"a": 1}), ["solver", "unknown key"]),
    ("missing", _drop("parameters", "kz"), ["parameters.kz", "missing"]),
    ("wrong-type", _set("parameters", "M", [1, 2]), ["parameters.M", "expected a mass in kg"]),
    ("not-a-number", _set("parameters", "M", "heavy"), ["parameters.M", "heavy"]),
    ("bool", _set("drive", "e", True), ["drive.e", "True"]),
    ("nan", _set("parameters", "kx", float("nan")), ["parameters.kx", "not finite"]),
    ("inf", _set("drive", "omega", float("inf")), ["drive.omega", "not finite"]),
    ("nan-string", _set("parameters", "y1", "nan mm"), ["parameters.y1", "not finite"]),
    ("zero-mass", _set("parameters", "M", 0), ["parameters.M", "must be > 0 kg", "0"]),
    ("negative-mass", _set("parameters", "M", "-3 kg"), ["parameters.M", "must be > 0"]),
    ("zero-inertia", _set("parameters", "Jy1", 0.0), ["parameters.Jy1", "must be > 0"]),
    ("negative-stiffness", _set("parameters", "ky", -4801), ["parameters.ky", "must be >= 0 N/m", "-4801"]),
    ("negative-damping", _set("parameters", "bz5", "-1 N*s/m"), ["parameters.bz5", "must be >= 0"]),
    ("zero-duration", lambda d: d["free"].update(duration=0), ["free.duration", "must be > 0 s"]),
    ("unknown-unit", _set("parameters", "y1", "235 mmm"), ["parameters.y1", "unknown unit", "mmm"]),
    ("wrong-dimension", _set("parameters", "y1", "235 kg"), ["parameters.y1", "wrong dimension", "expected a length"]),
    ("beta-range", _set("parameters", "beta", "120 deg"), ["parameters", "beta", "0 to 90 deg"]),
    ("coupling-both", _set("parameters", "x5", 0.1), ["r_c", "x5", "not both"]),
    (
        "bad-initial-coordinate",
        lambda d: d["free"].update(initial={"w": 1}),
        ["free.initial", "unknown coordinate 'w'"],
    ),
    ("settle-too-long", lambda d: d["forced"].update(settle="20 s"), ["forced", "settle", "shorter than duration"]),
    ("bad-integrator", _set("simulation", "integrator", "euler"), ["simulation.integrator", "cvodes"]),
    ("bad-kinematics", _set("model", "kinematics", "linear"), ["model.kinematics", "small_angle"]),
]


@pytest.mark.parametrize("mutate,needles", [(m, n) for _, m, n in CASES], ids=[c[0] for c in CASES])
def test_bad_config_is_named(tmp_path, mutate, needles):
    path = write(tmp_path, edit(mutate))
    with pytest.raises(ConfigError) as info:
        load_config(path)
    text = str(info.value)
    for needle in needles:
        assert needle in text, f"{needle!r} missing from the message:\n{text}"
    assert info.value.exit_code == 2


def test_yaml_syntax_error_names_its_line(tmp_path):
    lines = BASE_TEXT.splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("  kz:"))
    lines[k] = "  kz: [189460.3 N/m"
    with pytest.raises(ConfigError) as info:
        load_config(write(tmp_path, "\n".join(lines)))
    assert "YAML syntax error" in str(info.value)
    assert re.search(r"line \d+", str(info.value))


def test_duplicate_key_is_refused(tmp_path):
    text = BASE_TEXT.replace("  ky: 4801.0 N/m\n", "  ky: 4801.0 N/m\n  ky: 5000 N/m\n")
    with pytest.raises(ConfigError, match="duplicate key 'ky'"):
        load_config(write(tmp_path, text))


def test_yaml_is_read_with_a_safe_loader(tmp_path):
    text = BASE_TEXT.replace("name: baseline", "name: !!python/object/apply:os.system ['echo hacked']")
    with pytest.raises(ConfigError, match="YAML"):
        load_config(write(tmp_path, text))


def test_missing_file():
    with pytest.raises(ConfigError, match="file not found"):
        load_config("no/such/file.yaml")


def test_units_are_converted_once_to_si(tmp_path):
    text = edit(lambda d: (d["parameters"].update(beta="30 deg"), d["drive"].update(omega="1000 rpm", e="0.92 cm")))
    p = load_config(write(tmp_path, text)).parameters()
    assert p.beta == pytest.approx(0.5235987755982988, rel=1e-15)
    assert p.omega == pytest.approx(1000 * 2 * 3.141592653589793 / 60, rel=1e-15)
    assert p.e == pytest.approx(0.0092, rel=1e-12)
    assert p.y1 == pytest.approx(0.235, rel=1e-15)


@pytest.mark.parametrize(
    "value,unit,expected",
    [("235 mm", "m", 0.235), ("16 Hz", "rad/s", 32 * 3.141592653589793), ("2 kN/m", "N/m", 2000.0), (5, "m", 5.0)],
    ids=["mm", "Hz-on-a-shaft", "kN/m", "plain-si"],
)
def test_to_si(value, unit, expected):
    assert to_si(value, unit) == pytest.approx(expected, rel=1e-12)


def test_baseline_holds_every_paper_parameter(baseline):
    p = baseline.parameters()
    paper = dict(
        M=67.1,
        Jx1=2.97,
        Jy1=1.77,
        Jz1=2.89,
        kx=882143.2,
        ky=4801.0,
        kz=189460.3,
        bx=273.5,
        by=63.5,
        bz=77.0,
        kx5=9996.7,
        ky5=9996.7,
        kz5=54699.9,
        bx5=126.4,
        by5=126.4,
        bz5=87.4,
        y1=0.235,
        z1=0.29,
        r_c=0.05,
        z5=-0.32,
        beta=0.0,
        m_d=9.14,
        e=0.0092,
        omega=104.72,
    )
    for k, v in paper.items():
        assert getattr(p, k) == pytest.approx(v, rel=1e-12, abs=1e-15), f"baseline {k} vs paper section 5/6"
    cfg = baseline.config
    assert cfg.free.initial == {"y": pytest.approx(0.05)}
