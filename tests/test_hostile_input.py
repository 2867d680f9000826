"""Hostile input (issue 10; issue 9's YAML 1.2 item): refused in one line, exit 2, bounded in time and memory.

Inputs that hung or exhausted memory before the fix are read in a child process with a timeout and
an address-space limit (``resource.setrlimit``), so that a regression fails its test instead of
hanging the suite; the others are read in-process. NOTES-input.md tabulates every input with its
outcome.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from conftest import BASELINE, OPTIMIZE, ROOT

from vsopt.config import load_config
from vsopt.config.loader import MAX_FILE_BYTES
from vsopt.config.schema import MAX_SIEVE_POINTS
from vsopt.config.units import to_si
from vsopt.config.yaml_io import MAX_DEPTH, dump_yaml, read_yaml
from vsopt.errors import ConfigError
from vsopt.study.cases import load_study
from vsopt.study.schema import MAX_CASES

BASE_TEXT = BASELINE.read_text()
OPT_TEXT = OPTIMIZE.read_text()

#: A child that reads a config or study must finish well within this (it takes about a second).
CHILD_SECONDS = 60
#: ... and within this address space (the import of numpy, pydantic and pint needs about 400 MB).
CHILD_BYTES = 1_500_000_000


def with_line(text: str, key: str, value: str) -> str:
    """``text`` with the first line ``  key: ...`` replaced by ``  key: value`` (the YAML as a person writes it)."""
    new, n = re.subn(
        rf"^(\s+{re.escape(key)}:)[^\n]*", lambda m: f"{m.group(1)} {value}", text, count=1, flags=re.MULTILINE
    )
    if n != 1:
        raise KeyError(key)
    return new


def alias_bomb(levels: int = 9, item: str = "0") -> str:
    """Anchors b0..b{levels-1}, each ten aliases of the one before: 10**levels values in a few lines."""
    lines = [f"b0: &b0 [{', '.join([item] * 10)}]"]
    lines += [f"b{i}: &b{i} [{', '.join([f'*b{i - 1}'] * 10)}]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


def write(folder: Path, name: str, text: str | bytes) -> Path:
    path = folder / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


# -- inputs that hung or blew up memory before: read in a bounded child -------------------------------

_CHILD = textwrap.dedent(
    """
    import resource, sys
    resource.setrlimit(resource.RLIMIT_AS, (int(sys.argv[3]), int(sys.argv[3])))
    from vsopt.errors import ConfigError
    from vsopt.config import load_config
    from vsopt.study.cases import load_study
    try:
        (load_study if sys.argv[1] == "study" else load_config)(sys.argv[2])
    except ConfigError as exc:
        print("\\n".join(exc.problems))
        sys.exit(exc.exit_code)
    print("ACCEPTED")
    """
)


def read_bounded(kind: str, path: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    try:
        return subprocess.run(
            [sys.executable, "-c", _CHILD, kind, str(path), str(CHILD_BYTES)],
            capture_output=True,
            text=True,
            timeout=CHILD_SECONDS,
            env=env,
            cwd=path.parent,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"reading {path.name} took more than {CHILD_SECONDS} s")


def _fifo(folder: Path) -> Path:
    path = folder / "pipe.yaml"
    os.mkfifo(path)  # opening it would block until a writer comes
    return path


def _study(folder: Path, text: str) -> Path:
    write(folder, "baseline.yaml", BASE_TEXT)
    return write(folder, "study.yaml", "base: baseline.yaml\n" + text)


def _points(n: int) -> str:
    return with_line(BASE_TEXT, "grid", "null\n  points: [" + ", ".join(["[0, 0.1, 0.1]"] * n) + "]")


def _config(text_of):
    """A builder writing the config text ``text_of()`` (built lazily: some are megabytes)."""
    return lambda folder: write(folder, "c.yaml", text_of())


def _with(key: str, value: str) -> str:
    return with_line(BASE_TEXT, key, value)


_GRID = "grid:\n" + "".join(f"  parameters.{k}: [{', '.join(map(str, range(1, 101)))}]\n" for k in ("M", "kx", "ky"))
_BOMB_OVERRIDE = "overrides:\n  parameters.M: *b8\ncases:\n  - {parameters.beta: 0}\n"

BOUNDED = [
    # (id, kind, build(folder) -> path, expected in the one problem line)
    ("unit-power-tower-9", "config", _config(lambda: _with("M", '"9**9**9 kg"')), "no arithmetic"),
    ("unit-power-tower-2", "config", _config(lambda: _with("M", '"2**2**2**2**2**2 kg"')), "no arithmetic"),
    ("unit-power-overflow", "config", _config(lambda: _with("M", '"10**400 kg"')), "no arithmetic"),
    ("alias-bomb-in-a-value", "config", _config(lambda: alias_bomb() + _with("M", "*b8")), "more than 100,000 values"),
    (
        "alias-bomb-in-sieve-points",
        "config",
        _config(lambda: alias_bomb(8, "[0, 0.1, 0.1]") + _with("grid", "null\n  points: *b7")),
        "more than 100,000 values",
    ),
    (
        "alias-bomb-in-a-study-override",
        "study",
        lambda d: _study(d, alias_bomb() + _BOMB_OVERRIDE),
        "more than 100,000 values",
    ),
    (
        "file-of-5-MB",
        "config",
        _config(lambda: BASE_TEXT + "extra: [" + ", ".join(["1"] * 1_700_000) + "]\n"),
        "larger than 1,000,000 bytes",
    ),
    ("dev-zero", "config", lambda d: Path("/dev/zero"), "not a regular file"),
    ("fifo", "config", _fifo, "not a regular file"),
    ("grid-of-a-million-cases", "study", lambda d: _study(d, _GRID), "1,000,000 cases"),
    (
        "20000-samples",
        "study",
        lambda d: _study(d, "samples:\n  count: 20000\n  ranges: {parameters.M: [60, 70]}\n"),
        "less than or equal to 10000",
    ),
    ("20000-sieve-points", "config", _config(lambda: _points(20000)), "20,000 points"),
]


@pytest.mark.parametrize("kind,build,needle", [c[1:] for c in BOUNDED], ids=[c[0] for c in BOUNDED])
def test_hostile_input_is_refused_within_bounds(tmp_path, kind, build, needle):
    proc = read_bounded(kind, build(tmp_path))
    assert proc.returncode == 2, f"exit {proc.returncode}:\n{proc.stdout}\n{proc.stderr[-2000:]}"
    problems = proc.stdout.strip().splitlines()
    assert len(problems) == 1 and needle in problems[0], proc.stdout  # one line: no newline inside
    assert len(problems[0]) < 300 and "Traceback" not in proc.stderr


# -- inputs that gave a traceback or a wrong acceptance: read in-process --------------------------------


def _design(variables: str, sieve: str | None = None) -> str:
    beta = "    beta: {lower: 0 deg, upper: 90 deg}\n"
    text = OPT_TEXT.replace(beta, beta + variables)
    return text if sieve is None else with_line(text, "grid", sieve)


_KY = "ky:  {lower: 1200.25 N/m, upper: 19204.0 N/m}"
_FORCED = "  duration: 10 s\n  settle: 6 s"
_BLOCKS = "extra:\n" + "".join("  " * i + "a:\n" for i in range(1, 100)) + "  " * 100 + "1\n"
_RANGE = "is outside the plausible range"

REFUSED = [
    # (id, the file's content (None: a directory), expected in the one problem line)
    (
        "nesting-1000-levels",
        BASE_TEXT + "extra: " + "[" * 1000 + "]" * 1000 + "\n",
        f"nested more than {MAX_DEPTH} levels",
    ),
    ("nesting-100-block-levels", BASE_TEXT + _BLOCKS, f"nested more than {MAX_DEPTH} levels"),
    ("kx-1e308", _with("kx", "1.0e+308"), f"parameters.kx: 1e+308 N/m {_RANGE}"),
    ("M-1e-308", _with("M", "1.0e-308"), f"parameters.M: 1e-308 kg {_RANGE}"),
    ("omega-1e9-rpm", _with("omega", "1e9 rpm"), f"drive.omega: 1.0472e+08 rad/s {_RANGE}"),
    ("a-directory", None, "is a directory; expected a YAML file"),
    ("a-binary-file", bytes(range(256)) * 16, "a binary file"),
    (
        "latin-1-text",
        BASE_TEXT.replace("paper's", "p\u00e4per's").encode("latin-1"),
        "is not UTF-8 text: byte 0xe4 on line 1",
    ),
    ("control-character", BASE_TEXT.replace("name: baseline", "name: base\x01line"), "unacceptable character #x0001"),
    ("integer-of-5000-digits", _with("M", "1" + "0" * 5000), "an integer of 5001 digits"),
    ("integer-of-400-digits", _with("M", "1" + "0" * 400), "an integer of 401 digits"),
    ("list-as-a-key", BASE_TEXT + "? [1, 2]\n: 3\n", "a mapping key must be a plain value"),
    ("tagged-float-not-a-number", _with("M", "!!float heavy"), "'heavy' is not a number"),
    ("recursive-alias", BASE_TEXT + "extra: &x [1, *x]\n", "refers to a value that contains it"),
    (
        "output-step-1-ns",
        BASE_TEXT.replace("output_step: 1 ms", "output_step: 1 ns"),
        "free.duration / simulation.output_step = 10 s / 1e-09 s = 1e+10 samples, more than the 1,000,000 allowed",
    ),
    (
        "duration-1e9-s",
        BASE_TEXT.replace("duration: 10 s\n\nforced", "duration: 1e9 s\n\nforced"),
        "1e+12 samples, more than the 1,000,000 allowed",
    ),
    (
        "duration-not-whole-steps",
        BASE_TEXT.replace(_FORCED, _FORCED.replace("10 s", "10.0005 s")),
        "forced.duration (10.0005 s) must be a whole number (>= 2) of output steps (0.001 s)",
    ),
    ("2501-sieve-points", _points(MAX_SIEVE_POINTS + 1), "2,501 points, more than the 2,500 allowed"),
    ("quantity-of-200-characters", _with("M", "1" + " " * 200 + "kg"), "more than the 80 a quantity may have"),
    (
        "design-ky-negative",
        OPT_TEXT.replace(_KY, "ky: {lower: -20000 N/m, upper: -1000 N/m}"),
        "optimize.variables: ky.lower: must be >= 0 N/m",
    ),
    (
        "design-beta-to-180-deg",
        OPT_TEXT.replace("upper: 90 deg}", "upper: 180 deg}"),
        f"beta.upper: 3.14159 rad {_RANGE} 0 to 1.5708 rad (0 to 90 deg)",
    ),
    (
        "design-initial-negative",
        OPT_TEXT.replace(_KY, "ky: {lower: 0 N/m, upper: 19204.0 N/m, initial: -5 N/m}"),
        "optimize.variables: ky.initial: must be >= 0 N/m",
    ),
    ("design-M-from-zero", _design("    M: {lower: 0 kg, upper: 100 kg}\n"), "M.lower: must be > 0 kg"),
    ("design-kx-to-1e308", _design("    kx: {lower: 1e5, upper: 1e308}\n"), f"kx.upper: 1e+308 N/m {_RANGE}"),
    (
        "design-y1-on-the-grid",
        _design("    y1: {lower: 200 mm, upper: 300 mm}\n"),
        "the sieve grid spans |y| <= y1, |z| <= z1 at the config's values and would not move with y1",
    ),
    ("design-z1-on-the-grid", _design("    z1: {lower: 250 mm, upper: 350 mm}\n"), "would not move with z1"),
    (
        "sensitivity-range-beyond-90-deg",
        BASE_TEXT + "sensitivity:\n  ranges: {beta: [0 deg, 120 deg]}\n",
        f"beta.high: 2.0944 rad {_RANGE}",
    ),
]


@pytest.mark.parametrize("content,needle", [c[1:] for c in REFUSED], ids=[c[0] for c in REFUSED])
def test_bad_input_is_refused_in_one_line(tmp_path, content, needle):
    path = tmp_path if content is None else write(tmp_path, "c.yaml", content)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert info.value.exit_code == 2
    assert len(info.value.problems) == 1, info.value.problems
    problem = info.value.problems[0]
    assert needle in problem and len(problem) < 300 and "\n" not in problem, problem


def test_a_huge_bad_value_is_quoted_as_an_excerpt(tmp_path):
    """A long list in a number's place: the message quotes a few items, not the list."""
    text = with_line(BASE_TEXT, "M", "[" + ", ".join(["heavy"] * 50_000) + "]")
    with pytest.raises(ConfigError) as info:
        load_config(write(tmp_path, "c.yaml", text))
    assert "parameters.M" in str(info.value) and len(str(info.value)) < 400


def test_many_problems_are_counted_not_listed(tmp_path):
    text = with_line(BASE_TEXT, "grid", "null\n  points: [" + ", ".join(["[0, heavy, 0]"] * 1000) + "]")
    with pytest.raises(ConfigError) as info:
        load_config(write(tmp_path, "c.yaml", text))
    assert len(info.value.problems) == 21 and info.value.problems[-1] == "... and 980 more problems"


_PURE_PYTHON = textwrap.dedent(
    """
    import resource, sys
    resource.setrlimit(resource.RLIMIT_AS, (int(sys.argv[1]), int(sys.argv[1])))
    import yaml
    yaml.__with_libyaml__ = False  # as on a PyYAML built without libyaml
    from vsopt.config.yaml_io import read_yaml
    from vsopt.errors import ConfigError
    for text in sys.argv[2:]:
        try:
            print(read_yaml(text, "t"))
        except ConfigError as exc:
            print(exc.problems[0])
    """
)


def test_the_pure_python_parser_is_bounded_too():
    docs = ["a: " + "[" * 1000 + "]" * 1000, alias_bomb(), "a: x\x01", "kx: 1.8e6"]
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _PURE_PYTHON, str(CHILD_BYTES), *docs],
            capture_output=True,
            text=True,
            timeout=CHILD_SECONDS,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"the pure-Python parser took more than {CHILD_SECONDS} s")
    lines = proc.stdout.splitlines()
    assert proc.returncode == 0 and len(lines) == 4, proc.stdout + proc.stderr[-2000:]
    assert f"nested more than {MAX_DEPTH} levels" in lines[0] and "more than 100,000 values" in lines[1]
    assert "unacceptable character #x0001" in lines[2] and lines[3] == "{'kx': 1800000.0}"


# -- what a person writes is accepted -------------------------------------------------------------------


def test_numbers_a_person_writes_are_si(tmp_path):
    """YAML 1.1 reads 1.8e6 as a string (its floats need a dot and a signed exponent); vsopt reads YAML 1.2."""
    text = BASE_TEXT
    for key, value in {
        "kx": "1.8e6",
        "ky": "4.801e3",
        "kz": "1.894603E+5",
        "y1": '"0.235"',
        "z1": "290e-3",
        "M": "'67.1'",
        "bx": "2_73.5",
    }.items():
        text = with_line(text, key, value)
    p = load_config(write(tmp_path, "c.yaml", text)).parameters()
    assert (p.kx, p.ky, p.kz, p.y1, p.z1, p.M, p.bx) == (1.8e6, 4801.0, 189460.3, 0.235, 0.29, 67.1, 273.5)


@pytest.mark.parametrize(
    "value,unit,expected",
    [
        ("1.8e6", "N/m", 1.8e6),
        ("0.5", "m", 0.5),
        ("1.5 kg m^2", "kg*m^2", 1.5),
        ("1.5 kg*m**2", "kg*m^2", 1.5),
        ("1.5 kg m²", "kg*m^2", 1.5),
        ("3 N*s/m", "N*s/m", 3.0),
        ("3 N s/m", "N*s/m", 3.0),
        ("5 1/s", "Hz", 5.0),
        ("100 /s", "Hz", 100.0),
        ("1000 rpm", "rad/s", 1000 * 2 * 3.141592653589793 / 60),
        ("1e6 N m^-1", "N/m", 1e6),
        ("-320 mm", "m", -0.32),
        (".5 m", "m", 0.5),
        ("235mm", "m", 0.235),
        ("30°", "rad", 0.5235987755982988),
        ("2 kN/m", "N/m", 2000.0),
        ("5 %", "1", 0.05),
    ],
    ids=lambda v: str(v) if isinstance(v, str) else None,
)
def test_units_people_write_are_read(value, unit, expected):
    assert to_si(value, unit) == pytest.approx(expected, rel=1e-14)


def test_yaml_reads_the_1_2_core_schema():
    data = read_yaml("a: [1e6, 1.8e6, 012, 0o17, 0x1F, .5, -1E-3, 1_000, no, on, yes, True, ~, 2024-01-01]\n", "t")
    assert data == {"a": [1e6, 1.8e6, 12, 15, 31, 0.5, -1e-3, 1000, "no", "on", "yes", True, None, "2024-01-01"]}


def test_yaml_dump_quotes_what_would_read_back_as_a_number():
    data = {"name": "1e6", "values": [1e-5, 0.235, "no", None, True], "text": "0o17"}
    assert read_yaml(dump_yaml(data), "t") == data


def test_aliases_within_the_limits_are_read(tmp_path):
    """Anchors, aliases and merge keys are fine where they stand for a few values."""
    text = BASE_TEXT.replace("  kx5: 9996.7 N/m", "  kx5: &k5 9996.7 N/m").replace("  ky5: 9996.7 N/m", "  ky5: *k5")
    assert load_config(write(tmp_path, "c.yaml", text)).parameters().ky5 == 9996.7
    merged = read_yaml("base: &b {duration: 10 s, settle: 6 s}\nforced:\n  <<: *b\n  settle: 5 s\n", "t")
    assert merged["forced"] == {"duration": "10 s", "settle": "5 s"}
    assert read_yaml(alias_bomb(4), "t")["b3"][0][0][0] == [0] * 10  # 10**4 values: fine


def test_the_largest_sieve_and_study_allowed_are_read(tmp_path):
    cfg = load_config(write(tmp_path, "c.yaml", _points(MAX_SIEVE_POINTS)))
    assert len(cfg.config.sieve.points) == MAX_SIEVE_POINTS
    assert MAX_FILE_BYTES >= 20 * len(_points(MAX_SIEVE_POINTS))  # the largest sieve is a small file
    study = _study(tmp_path, "grid:\n  parameters.beta: [0, 10 deg]\n  parameters.M: [60, 70, 80]\n")
    assert len(load_study(study).cases) == 6 <= MAX_CASES


def test_design_y1_with_explicit_points_is_accepted(tmp_path):
    """Explicit points are fixed on the frame: moving the springs under them is a well-posed design."""
    text = _design("    y1: {lower: 200 mm, upper: 300 mm}\n", sieve="null\n  points: [[0, 0.1, 0.1], [0, -0.1, 0.2]]")
    cfg = load_config(write(tmp_path, "c.yaml", text))
    assert cfg.config.optimize.variables["y1"].upper == pytest.approx(0.3)


# -- through the command line: exit 2, one problem, no traceback, nothing written -------------------------

CLI = [
    ("dev-zero", lambda d: Path("/dev/zero"), "not a regular file"),
    ("kx-1e308", _config(lambda: _with("kx", "1.0e+308")), "plausible range"),
    ("unit-power-tower", _config(lambda: _with("M", '"9**9**9 kg"')), "no arithmetic"),
    (
        "design-ky-negative",
        _config(lambda: OPT_TEXT.replace(_KY, "ky: {lower: -20000 N/m, upper: -1000 N/m}")),
        "ky.lower",
    ),
]


@pytest.mark.parametrize("build,needle", [c[1:] for c in CLI], ids=[c[0] for c in CLI])
def test_cli_refuses_with_exit_2_and_writes_nothing(tmp_path, build, needle):
    out = tmp_path / "out"
    try:
        argv = [sys.executable, "-m", "vsopt", "run", str(build(tmp_path)), "--out", str(out), "--quiet"]
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=CHILD_SECONDS, cwd=ROOT)
    except subprocess.TimeoutExpired:
        pytest.fail(f"vsopt run took more than {CHILD_SECONDS} s")
    assert proc.returncode == 2, proc.stderr[-2000:]
    problems = [line for line in proc.stderr.splitlines() if line.startswith("  - ")]
    assert len(problems) == 1 and needle in problems[0] and "Traceback" not in proc.stderr, proc.stderr
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) in ([], ["c.yaml"])
