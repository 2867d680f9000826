"""The CLI, in-process: outputs, replacement of a previous run, clean errors and exit codes."""

import csv
import json
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import BASELINE, ROOT

from vsopt.cli import main

SUMMARY_KEYS = {
    "parameters",
    "natural_frequencies_hz",
    "damped_frequencies_hz",
    "damping_ratios",
    "modes",
    "spectrum_peaks_hz",
    "steady_amplitude",
    "sieve",
    "meta",
    "methods",
    "warnings",
    "spectrum_drive_amplitude",
    "free_decay_modes",
    "dominant_coordinates",
}
SIEVE_KEYS = {"along_mean", "along_spread", "transverse_ratio_max", "ellipticity_max", "direction_error_max"}
FIGURES = [
    "free_time.png",
    "free_spectrum.png",
    "forced_time.png",
    "forced_spectrum.png",
    "sieve_trajectories.png",
    "mode_shapes.png",
    "frequency_response.png",
]


def earlier_run(out, config, name, text):
    """A folder written by an earlier vsopt run of ``config`` (with its marker), holding one file."""
    from vsopt.config import load_config
    from vsopt.report.output import Owner, atomic_directory

    with atomic_directory(out, Owner.of_config("run", load_config(config))) as tmp:
        (tmp / name).write_text(text)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "baseline"
    earlier_run(out, BASELINE, "stale.txt", "from an earlier run")
    assert main(["run", str(BASELINE), "--out", str(out), "--quiet"]) == 0
    return out


def test_run_writes_summary(run_dir):
    s = json.loads((run_dir / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(s)
    assert len(s["natural_frequencies_hz"]) == 6 and s["natural_frequencies_hz"] == sorted(s["natural_frequencies_hz"])
    assert set(s["steady_amplitude"]) == {"x", "y", "z", "psi", "theta", "phi"}
    assert SIEVE_KEYS <= set(s["sieve"])
    assert {"vsopt", "casadi", "numpy", "config_hash"} <= set(s["meta"])
    assert abs(s["steady_amplitude"]["y"] - 1.30e-3) < 0.005e-3
    assert s["methods"]["steady_amplitude"] == "simulated" and s["dominant_coordinates"] == ["y", "psi"]
    assert all(len(m["dominant"]) >= 1 for m in s["modes"])


def test_run_writes_figures_timeseries_and_report(run_dir):
    for name in FIGURES:
        data = (run_dir / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000, name
    with np.load(run_dir / "timeseries.npz", allow_pickle=False) as z:
        assert z["forced_q"].shape == (10001, 6) and z["free_ddq"].shape == (10001, 6)
    report = (run_dir / "report.md").read_text()
    for name in FIGURES:
        assert f"]({name})" in report
    assert "only by GC y" in report and "the largest motion is y" in report


def test_run_writes_csv_tables_with_units(run_dir):
    """The time series beside the npz with named columns and units; the per-point sieve metrics of each method."""
    with np.load(run_dir / "timeseries.npz", allow_pickle=False) as z:
        for name in ("free", "forced"):
            rows = list(csv.reader((run_dir / f"timeseries_{name}.csv").open()))
            assert rows[0][:3] == ["t [s]", "x [m]", "y [m]"] and "dpsi [rad/s]" in rows[0]
            assert rows[0][-1] == "ddphi [rad/s^2]"
            data = np.array(rows[1:], dtype=float)
            assert data.shape == (10001, 19)
            np.testing.assert_array_equal(data[:, 0], z[f"{name}_t"])  # the same numbers, read back exactly
            np.testing.assert_array_equal(data[:, 1:7], z[f"{name}_q"])
            np.testing.assert_array_equal(data[:, 13:], z[f"{name}_ddq"])
    rows = list(csv.reader((run_dir / "sieve_points.csv").open()))
    header, body = rows[0], rows[1:]
    assert header[0] == "method" and all(h.endswith("]") for h in header[1:]), header
    assert {"along [m]", "transverse_ratio [1]", "ellipticity [1]", "direction_error [rad]"} <= set(header)
    assert [r[0] for r in body] == ["harmonic"] * 25 + ["simulated"] * 25  # the 5 x 5 grid, both methods
    s = json.loads((run_dir / "summary.json").read_text())
    along = np.array([float(r[header.index("along [m]")]) for r in body if r[0] == "simulated"])
    assert along.mean() == pytest.approx(s["sieve"]["along_mean"], rel=1e-12)
    error = max(float(r[header.index("direction_error [rad]")]) for r in body if r[0] == "simulated")
    assert error == pytest.approx(s["sieve"]["direction_error_max"], rel=1e-12)


def test_second_run_replaces_the_folder(run_dir):
    assert not (run_dir / "stale.txt").exists()
    assert [p.name for p in run_dir.parent.iterdir() if p.name.startswith(".")] == [".baseline.vsopt-lock"]


def test_bad_config_exits_2_without_traceback_or_output(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(BASELINE.read_text().replace("  kz: 189460.3 N/m", "  kz: -1 N/m"))
    out = tmp_path / "out"
    assert main(["run", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "parameters.kz" in err and "must be >= 0" in err and "Traceback" not in err
    assert not out.exists()


def test_failed_simulation_exits_1_and_keeps_previous_results(tmp_path, capsys):
    cfg = tmp_path / "diverge.yaml"
    cfg.write_text(
        BASELINE.read_text().replace("  max_num_steps: 100000", "  max_num_steps: 100000\n  max_angle: 1.0e-6")
    )
    out = tmp_path / "out"
    earlier_run(out, cfg, "keep.txt", "previous")
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "diverged" in err and "max_angle" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.joinpath("out").iterdir()) == [".vsopt-output", "keep.txt"]
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".out")] == [".out.vsopt-lock"]


def test_integrator_failure_names_the_setting(tmp_path, capsys):
    cfg = tmp_path / "steps.yaml"
    cfg.write_text(BASELINE.read_text().replace("  max_num_steps: 100000", "  max_num_steps: 5"))
    assert main(["run", str(cfg), "--out", str(tmp_path / "out"), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "integration failed" in err and "max_num_steps" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "argv",
    [[], ["fly"], ["run"], ["run", "a.yaml", "--bogus"]],
    ids=["none", "unknown-command", "no-config", "unknown-flag"],
)
def test_bad_arguments_exit_2(argv, capsys):
    assert main(argv) == 2  # argparse's exit is returned as the code, like every other
    assert "usage" in capsys.readouterr().err


def test_module_entry_point_reports_missing_file():
    proc = subprocess.run(
        [sys.executable, "-m", "vsopt", "run", "missing.yaml"], capture_output=True, text=True, cwd=ROOT
    )
    assert proc.returncode == 2
    assert "file not found" in proc.stderr and "Traceback" not in proc.stderr


def test_readme_starts_with_the_two_commands():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```(?:bash|sh)?\n(.*?)```", text, re.DOTALL).group(1)
    commands = [c for c in block.strip().splitlines() if c.strip() and not c.startswith("#")]
    assert len(commands) == 2
    assert "vsopt run configs/baseline.yaml" in commands[0] and "pip install" in commands[0]
    assert "pytest" in commands[1] and "pip install" in commands[1]
    ci = (ROOT / ".ci" / "run").read_text()
    assert "pytest" in ci


def test_a_new_run_keeps_the_sensitivity_report(tmp_path):
    """`vsopt sensitivity` writes into results/<name>/sensitivity/; `vsopt run` replaces the rest only."""
    from vsopt.config import load_config
    from vsopt.report.output import Owner, atomic_directory

    out = tmp_path / "baseline"
    with atomic_directory(out / "sensitivity", Owner.of_config("sensitivity", load_config(BASELINE)), keep=()) as tmp:
        (tmp / "report.md").write_text("from vsopt sensitivity")
    earlier_run(out, BASELINE, "old.txt", "from an earlier run")
    assert main(["run", str(BASELINE), "--out", str(out), "--quiet"]) == 0
    assert (out / "sensitivity" / "report.md").read_text() == "from vsopt sensitivity"
    assert not (out / "old.txt").exists() and (out / "summary.json").exists()
