"""The command line's surface (issue 11): global -q/-V, --help, --set, check, init, schema, file kinds,
progress bars off a terminal, missing extras; in-process calls of vsopt.cli.main."""

import json
import math
import sys

import pytest
from conftest import BASELINE, OPTIMIZE, ROOT

import vsopt
from vsopt.cli import main
from vsopt.config import load_config
from vsopt.config.loader import load_data, load_text
from vsopt.config.starter import EXAMPLES, example_text
from vsopt.errors import ConfigError

STUDY = ROOT / "configs" / "studies" / "beta_sweep.yaml"
FAST = ["--set", "free=null", "--set", "forced=null"]  # harmonic steady state only: a run in about a second


def test_help_has_examples_and_exit_codes(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "examples:" in out and "vsopt init my_separator.yaml" in out and "--set parameters.beta=" in out
    for code in ("0 ", "1 ", "2 ", "130 "):
        assert f"\n  {code}" in out.split("exit codes:")[1], code
    for command in ("run", "study", "sensitivity", "check", "init", "schema"):
        assert command in out


def test_version(capsys):
    assert main(["-V"]) == 0
    assert capsys.readouterr().out.strip() == f"vsopt {vsopt.__version__}"
    assert main(["--version"]) == 0


def test_bad_arguments_return_2(capsys):
    assert main([]) == 2
    assert main(["frobnicate"]) == 2
    assert "invalid choice" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv", [["-q", "check", str(BASELINE)], ["check", str(BASELINE), "-q"], ["check", "-q", str(BASELINE)]]
)
def test_quiet_before_or_after_the_subcommand(argv, capsys):
    assert main(argv) == 0
    assert capsys.readouterr().out == ""


def test_check_prints_the_resolved_config(capsys):
    assert main(["check", str(OPTIMIZE)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"# {OPTIMIZE}: valid")
    assert "M: 67.1 kg" in out and "r_c: 0.05 m" in out and "omega: 104.72 rad/s" in out
    assert "max_num_steps: 100000" in out  # a default the file does not give
    # what it prints is a config that validates to the same content (units read back exactly)
    assert load_text(out, "check output").hash == load_config(OPTIMIZE).hash


def test_check_with_set(capsys):
    assert main(["check", str(BASELINE), "--set", "parameters.beta=45 deg", "--set", 'parameters.y1="250 mm"']) == 0
    again = load_text(capsys.readouterr().out, "check output").config.parameters
    assert again.beta == pytest.approx(math.pi / 4, rel=1e-15) and again.y1 == pytest.approx(0.25, rel=1e-15)


@pytest.mark.parametrize(
    "assignment, message",
    [
        ("parameters.bet=45 deg", "parameters.bet: unknown key (did you mean 'parameters.beta'?)"),
        ("parameters.beta=-5 deg", "parameters.beta: must be >= 0 rad"),
        ("parameters.beta=45 furlongs", "parameters.beta"),
        ("parameters.beta", "expected key=value such as parameters.beta="),
        ("=3", "expected key=value"),
        ("parameters.beta=", "expected a value after '='"),
        ("parameters.M.x=1", "parameters.M.x: parameters.M is not a section"),
    ],
)
def test_set_bad_input(assignment, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(BASELINE), "-o", str(out), "--set", assignment]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()  # refused before anything is written


def test_set_twice_refused(capsys):
    assert main(["check", str(BASELINE), "--set", "parameters.beta=1 deg", "--set", "parameters.beta=2 deg"]) == 2
    assert "parameters.beta: given twice" in capsys.readouterr().err


def test_run_with_set_and_out_no_carriage_returns(tmp_path, capsys):
    out = tmp_path / "beta30"
    assert main(["run", str(BASELINE), "-o", str(out), "--set", "parameters.beta=30 deg", *FAST]) == 0
    captured = capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["parameters"]["beta"] == pytest.approx(math.radians(30), rel=1e-15)
    assert "natural frequencies [Hz]" in captured.out
    # stderr is not a terminal here: no progress bar, so no carriage-return redraws in a log
    assert "\r" not in captured.err and "step" not in captured.err


def test_progress_bar_only_on_a_terminal(monkeypatch):
    from vsopt import cli

    class Terminal:
        def isatty(self):
            return True

    assert cli._no_bar(False) is True  # pytest's captured stderr is not a terminal
    monkeypatch.setattr(sys, "stderr", Terminal())
    assert cli._no_bar(False) is False and cli._no_bar(True) is True


def test_sensitivity_set_validated(tmp_path, capsys):
    assert main(["sensitivity", str(BASELINE), "-o", str(tmp_path / "s"), "--set", "drive.omeg=3"]) == 2
    assert "drive.omeg: unknown key (did you mean 'drive.omega'?)" in capsys.readouterr().err


def test_run_of_a_study_file_and_the_reverse(tmp_path, capsys):
    assert main(["run", str(STUDY), "-o", str(tmp_path / "a")]) == 2
    expected = f"this is a study file (a base: and no config sections), not a config: use vsopt study {STUDY}"
    assert expected in capsys.readouterr().err
    assert main(["check", str(STUDY)]) == 2
    assert "use vsopt study" in capsys.readouterr().err
    assert main(["study", str(BASELINE), "-o", str(tmp_path / "b")]) == 2
    assert f"not a study file: use vsopt run {BASELINE}" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@pytest.mark.parametrize("kind, section", [("baseline", "forced"), ("optimize", "optimize")])
def test_init_writes_a_commented_starter(kind, section, tmp_path, capsys):
    path = tmp_path / "my_sep.yaml"
    assert main(["init", str(path), "--from", kind]) == 0
    text = path.read_text()
    assert text.startswith("# Starter written by `vsopt init") and "\nname: my_sep\n" in text
    assert text.count("#") > 5  # the example's comments are kept
    loaded = load_config(path)
    assert loaded.name == "my_sep" and getattr(loaded.config, section) is not None
    assert f"wrote {path}" in capsys.readouterr().out


def test_init_study_writes_study_and_base(tmp_path):
    from vsopt.study.cases import load_study

    path = tmp_path / "sweep.yaml"
    assert main(["init", str(path), "--from", "study", "-q"]) == 0
    ls = load_study(path)
    assert ls.name == "sweep" and ls.base.name == "sweep_base" and len(ls.cases) == 10
    assert (tmp_path / "sweep_base.yaml").read_text().count("\nname: sweep_base\n") == 1


def test_init_refuses_to_overwrite(tmp_path, capsys):
    path = tmp_path / "mine.yaml"
    path.write_text("my own notes\n")
    assert main(["init", str(path)]) == 2
    err = capsys.readouterr().err
    # it says the file exists and what to do (init has no --force: the file is the user's), not "invalid config"
    assert err.startswith(f"vsopt: error: {path} exists already, so nothing was written.") and err.count("\n") == 1
    assert "has no --force" in err and "remove or rename it yourself" in err and "choose another NAME.yaml" in err
    assert "invalid configuration" not in err and "Traceback" not in err
    assert path.read_text() == "my own notes\n"
    assert main(["init", str(path), "--force"]) == 2  # no such option: refused by the parser, the file untouched
    assert "unrecognized arguments: --force" in capsys.readouterr().err and path.read_text() == "my own notes\n"
    # a study starter whose base exists writes neither file, and says which file is in the way
    (tmp_path / "s_base.yaml").write_text("keep\n")
    assert main(["init", str(tmp_path / "s.yaml"), "--from", "study"]) == 2
    assert f"{tmp_path / 's_base.yaml'} (the base config of s.yaml) exists already" in capsys.readouterr().err
    assert not (tmp_path / "s.yaml").exists() and (tmp_path / "s_base.yaml").read_text() == "keep\n"


@pytest.mark.parametrize(
    "name, message",
    [
        ("notes.txt", "expected a file name ending in .yaml"),
        ("my sep.yaml", "becomes the results folder's name"),
        (".hidden.yaml", "becomes the results folder's name"),
    ],
)
def test_init_bad_names(name, message, tmp_path, capsys):
    assert main(["init", str(tmp_path / name)]) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_init_unknown_starter(tmp_path, capsys):
    assert main(["init", str(tmp_path / "x.yaml"), "--from", "nonsense"]) == 2
    assert "invalid choice" in capsys.readouterr().err


def test_init_then_run_in_an_empty_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["init", "x.yaml"]) == 0
    assert main(["run", "x.yaml", "-q", *FAST]) == 0
    assert json.loads((tmp_path / "results" / "x" / "summary.json").read_text())["natural_frequencies_hz"][
        0
    ] == pytest.approx(3.3066, abs=1e-4)


def test_examples_ship_identical_to_configs():
    on_disk = {p.relative_to(ROOT / "configs").as_posix() for p in (ROOT / "configs").rglob("*.yaml")}
    assert on_disk == set(EXAMPLES)
    for rel in EXAMPLES:
        assert example_text(rel) == (ROOT / "configs" / rel).read_text(encoding="utf-8"), rel


def test_schema_is_json_with_quantities_number_or_string(capsys):
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["title"] == "Config" and {"parameters", "drive"} <= set(schema["required"])
    y1 = schema["$defs"]["MachineParameters"]["properties"]["y1"]
    assert [alt["type"] for alt in y1["anyOf"]] == ["number", "string"] and y1["x-unit"] == "m"
    omega = schema["$defs"]["Drive"]["properties"]["omega"]
    assert omega["x-unit"] == "rad/s"
    assert schema["$defs"]["MachineParameters"]["additionalProperties"] is False


def test_schema_declares_its_draft_and_is_valid_under_it(capsys):
    """`$schema` names the draft the schema follows (pydantic writes 2020-12); a validator chosen by it accepts the
    schema against that draft's meta-schema."""
    import jsonschema

    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert next(iter(schema)) == "$schema" and schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    validator = jsonschema.validators.validator_for(schema, default=None)
    assert validator is jsonschema.Draft202012Validator
    validator.check_schema(schema)


def test_every_shipped_config_is_valid_under_the_schema():
    """What the loader reads, the schema admits: every example config (quantities with units also where a
    before-validator converts per key: free.initial, optimize.variables, limits.amplitude, sensitivity.ranges);
    and it refuses what the loader refuses (an unknown coordinate, a bound without its upper)."""
    import copy

    import jsonschema

    from vsopt.config.describe import config_schema
    from vsopt.config.yaml_io import read_yaml

    schema = config_schema()
    validator = jsonschema.validators.validator_for(schema)(schema)
    for rel in EXAMPLES:
        if not rel.startswith("studies/"):
            data = read_yaml(example_text(rel), rel)
            assert list(validator.iter_errors(data)) == [], rel
    data = read_yaml(example_text("optimize.yaml"), "optimize.yaml")
    data["sensitivity"] = {"ranges": {"ky": ["1 kN/m", "2 kN/m"]}}
    data["free"] = {"initial": {"y": "5 mm", "psi": "1 deg"}, "duration": "1 s"}
    assert list(validator.iter_errors(data)) == []
    for path, bad in ((("free", "initial"), {"w": "5 mm"}), (("optimize", "variables", "ky"), {"lower": "1 N/m"})):
        wrong = copy.deepcopy(data)
        wrong[path[0]][path[1]] = bad if len(path) == 2 else {**wrong[path[0]][path[1]], path[2]: bad}
        assert not validator.is_valid(wrong), path
        with pytest.raises(ConfigError):
            load_data(wrong, "bad")


def _missing(monkeypatch, module):
    monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError


def test_missing_sensitivity_extra(monkeypatch, tmp_path, capsys):
    _missing(monkeypatch, "SALib")
    assert main(["sensitivity", str(BASELINE), "-o", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert 'install vsopt[sensitivity] (pip install "vsopt[sensitivity]"' in err
    assert 'in a checkout of vsopt: pip install -e ".[sensitivity]")' in err
    assert err.count("\n") == 1 and "Traceback" not in err and not (tmp_path / "s").exists()


def test_missing_dask_extra(monkeypatch, tmp_path, capsys):
    _missing(monkeypatch, "distributed")
    assert main(["study", str(STUDY), "-o", str(tmp_path / "s"), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert "install vsopt[dask]" in err and err.count("\n") == 1 and not (tmp_path / "s").exists()


def test_configuration_reference_is_current():
    from vsopt.config.reference import reference_markdown
    from vsopt.config.schema import Config, MachineParameters

    text = reference_markdown()
    assert (ROOT / "docs" / "configuration.md").read_text(encoding="utf-8") == text, (
        "regenerate: python -m vsopt.config.reference > docs/configuration.md"
    )
    for section in Config.model_fields:
        assert f"| **{section}** |" in text or f"| `{section}` |" in text, section
    for name in MachineParameters.model_fields:
        assert f"| `parameters.{name}` | quantity |" in text, name
    assert "| `simulation.max_num_steps` | integer |  | `100000` |" in text  # a default from the schema
    assert "| `drive.omega` | quantity | rad/s |  | yes |" in text


def test_init_then_run_with_the_installed_package_only(tmp_path):
    """`vsopt init x.yaml && vsopt run x.yaml` for a pip-installed user: the package as setuptools installs it
    (build_py: the modules and the package data pyproject.toml names, nothing else of the checkout), run as a
    separate process in an empty folder, so neither configs/ nor the checkout's vsopt/ can be what it reads."""
    import os
    import shutil
    import subprocess

    src, lib, work = tmp_path / "src", tmp_path / "lib", tmp_path / "empty"
    shutil.copytree(ROOT / "vsopt", src / "vsopt", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, src / name)
    build = "import setuptools, sys; sys.argv = ['setup.py', '-q', 'build_py', '--build-lib', sys.argv[1]]; setuptools.setup()"
    subprocess.run([sys.executable, "-c", build, str(lib)], cwd=src, check=True, capture_output=True)
    work.mkdir()
    env = {**os.environ, "PYTHONPATH": str(lib)}
    vsopt_cmd = [sys.executable, "-m", "vsopt"]
    where = subprocess.run(
        [sys.executable, "-c", "import vsopt; print(vsopt.__file__)"],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    assert where == str(lib / "vsopt" / "__init__.py")
    init = subprocess.run(
        [*vsopt_cmd, "init", "x.yaml"], cwd=work, env=env, capture_output=True, text=True, check=False
    )
    assert init.returncode == 0, init.stderr
    # the static PNGs (12 s) need no package data and are drawn by the in-process tests; the page needs the templates
    run = subprocess.run(
        [*vsopt_cmd, "run", "x.yaml", "-q", "--figures", "html"],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    out = work / "results" / "x"
    assert {"summary.json", "report.md", "report.html", "timeseries.npz"} <= {p.name for p in out.iterdir()}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["natural_frequencies_hz"][0] == pytest.approx(3.3066, abs=1e-4)  # the paper's machine
    assert sorted(p.name for p in work.iterdir()) == ["results", "x.yaml"]


def test_a_closed_pipe_stops_the_output_quietly():
    """`vsopt schema | head -1`: the reader leaves after one line; vsopt stops without a message (the status a
    shell reports for a writer killed by SIGPIPE, 141), where it used to print "error: Broken pipe"."""
    import os
    import subprocess

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "vsopt", "schema"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env
    )
    first = proc.stdout.readline()
    proc.stdout.close()  # the reader goes away before vsopt has written the rest
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=60) in (0, 141) and first.startswith(b"{")
    assert err == "", err
