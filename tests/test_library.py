"""The library facade (issue 11): vsopt.load from a path, text, a dict or a loaded config, validated
overrides, analyse / optimize / sensitivity, short reprs; validated copies of config sections."""

import math
import subprocess
import sys

import pytest
from conftest import BASELINE
from pydantic import ValidationError

import vsopt
from vsopt.config.yaml_io import read_yaml
from vsopt.errors import ConfigError, MissingExtraError

FAST = {"free": None, "forced": None}  # harmonic steady state only


def test_import_is_lazy():
    code = (
        "import sys, vsopt; print(sorted(m for m in ('casadi', 'pydantic', 'numpy', 'vsopt.api') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
    assert {"load", "analyse", "optimize", "run_study", "sensitivity"} <= set(dir(vsopt))
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        vsopt.nonsense  # noqa: B018


def test_load_path_text_dict_agree():
    text = BASELINE.read_text()
    by_path, by_text, by_dict = vsopt.load(BASELINE), vsopt.load(text), vsopt.load(read_yaml(text, "x"))
    assert by_path.hash == by_text.hash == by_dict.hash
    assert by_path.name == by_text.name == by_dict.name == "baseline"
    assert vsopt.load(str(BASELINE)).source == str(BASELINE)
    data = read_yaml(text, "x")
    data.pop("name")
    assert vsopt.load(data).name == "config" and vsopt.load(data, name="mine").name == "mine"


def test_overrides_are_validated_like_the_file():
    case = vsopt.load(BASELINE, overrides={"parameters.beta": "30 deg", "parameters.M": "70 kg"})
    assert case.config.parameters.beta == pytest.approx(math.radians(30), rel=1e-15)
    assert case.config.parameters.M == 70.0
    with pytest.raises(ConfigError, match=r"parameters\.M: must be > 0 kg \(got -5\)"):
        vsopt.load(BASELINE, overrides={"parameters.M": -5})
    with pytest.raises(ConfigError, match=r"did you mean 'parameters\.beta'"):
        vsopt.load(BASELINE, overrides={"parameters.bet": 1})
    with pytest.raises(ConfigError, match="parameters.M is not a section"):
        vsopt.load(BASELINE, overrides={"parameters.M.x": 1})
    with pytest.raises(ConfigError, match="missing value"):
        vsopt.load(BASELINE, overrides={"parameters.M": None})  # None deletes the entry; M is required


def test_changing_a_loaded_case_validates_and_keeps_the_original():
    base = vsopt.load(BASELINE)
    changed = vsopt.load(base, overrides={"parameters.beta": "45 deg"})
    assert changed.config.parameters.beta == pytest.approx(math.pi / 4, rel=1e-15)
    assert base.config.parameters.beta == 0.0 and changed.name == base.name and changed.hash != base.hash
    assert vsopt.load(changed.text, name="again").hash == changed.hash  # the text is the changed config
    with pytest.raises(ConfigError, match="parameters.beta"):
        base.with_overrides({"parameters.beta": "120 deg"})


def test_model_copy_validates():
    params = vsopt.load(BASELINE).config.parameters
    assert params.model_copy(update={"M": 70.0}).M == 70.0
    with pytest.raises(ValidationError, match="must be > 0 kg"):
        params.model_copy(update={"M": -5})
    with pytest.raises(ValidationError, match="give either r_c"):
        params.model_copy(update={"x5": 0.1, "y5": 0.0})  # r_c is set: the exclusive pair still holds
    assert params.model_copy() == params


def test_load_bad_sources():
    with pytest.raises(ConfigError, match="not found"):
        vsopt.load("no/such/file.yaml")
    with pytest.raises(ConfigError, match="expected a path, YAML text, a dict"):
        vsopt.load(42)
    with pytest.raises(ConfigError, match="use vsopt study"):
        vsopt.load({"base": "x.yaml", "grid": {"parameters.beta": [0, 1]}})


def test_analyse_and_its_repr():
    result = vsopt.analyse(vsopt.load(BASELINE, overrides=FAST))
    text = repr(result)
    assert len(text) < 1000 and text.startswith("AnalysisResult of baseline")
    assert "natural frequencies [Hz] (eigen-analysis): 3.3066, 17.514, 19.482, 36.549, 41.33, 65.295" in text
    assert "steady amplitude (harmonic): y 1.3025 mm, psi 0.52866 mrad" in text
    assert "sieve (harmonic): along 1.3036 mm, spread 0.206" in text
    html = result._repr_html_()
    assert html.count("<tr>") == text.count("\n") and "<table>" in html and len(html) < 2000


def test_analysis_repr_names_the_simulated_method(baseline_result):
    text = repr(baseline_result)
    assert len(text) < 1000 and "steady amplitude (simulated): y 1.3025 mm, psi 0.52866 mrad" in text


def test_optimize_and_its_repr(quick_optimization):
    result = quick_optimization
    text = repr(result)
    assert len(text) < 1000 and text.startswith("OptimizationResult of optimize")
    assert "status: optimal" in text and "harmonic path (IPOPT): optimal" in text
    assert "verification by simulation: passed" in text and "sieve verified (simulated)" in text
    assert f"objective {result.final.best.objective:.7g}" in text
    assert "<table>" in result._repr_html_()


def test_facade_calls_survive_importing_the_subpackages():
    import vsopt.optimize.run
    import vsopt.sensitivity.run

    assert callable(vsopt.optimize) and callable(vsopt.sensitivity)
    assert vsopt.optimize.run.run_optimization is not None  # still the package


def test_optimize_needs_an_optimize_section():
    with pytest.raises(ConfigError, match="optimize: missing section"):
        vsopt.optimize(vsopt.load(BASELINE, overrides=FAST))


def test_sensitivity_without_salib(monkeypatch):
    monkeypatch.setitem(sys.modules, "SALib", None)
    with pytest.raises(MissingExtraError, match=r"install vsopt\[sensitivity\]"):
        vsopt.sensitivity(BASELINE)


@pytest.fixture(scope="module")
def short_run():
    return vsopt.analyse(vsopt.load(BASELINE, overrides={"free": None, "forced": {"duration": "2 s", "settle": "1 s"}}))


def test_to_dataframe_time_series(short_run):
    import numpy as np

    ts = short_run.forced
    frame = ts.to_dataframe()
    assert frame.index.name == "t [s]" and np.array_equal(frame.index.to_numpy(), ts.t)
    assert list(frame.columns[:6]) == ["x [m]", "y [m]", "z [m]", "psi [rad]", "theta [rad]", "phi [rad]"]
    assert frame.shape == (len(ts.t), 18)
    assert np.array_equal(frame["y [m]"].to_numpy(), ts.q[:, 1])
    assert np.array_equal(frame["dpsi [rad/s]"].to_numpy(), ts.dq[:, 3])
    assert np.array_equal(frame["ddphi [rad/s^2]"].to_numpy(), ts.ddq[:, 5])


def test_to_dataframe_sieve_points_and_modes(short_run):
    import numpy as np

    s = short_run.sieve
    frame = s.to_dataframe()
    assert len(frame) == len(s.points) == 25
    assert np.array_equal(frame["along [m]"].to_numpy(), s.along)
    assert frame["along [m]"].mean() == pytest.approx(s.aggregates["along_mean"], rel=1e-12)
    assert frame["transverse_ratio [1]"].max() == pytest.approx(s.aggregates["transverse_ratio_max"], rel=1e-12)
    assert np.array_equal(frame[["point_x [m]", "point_y [m]", "point_z [m]"]].to_numpy(), s.points)
    modes = short_run.modal.to_dataframe()
    assert list(modes.index) == [1, 2, 3, 4, 5, 6]
    assert np.array_equal(modes["frequency [Hz]"].to_numpy(), short_run.modal.natural_frequencies_hz)
    assert list(modes["dominant"]) == [", ".join(m.dominant) for m in short_run.modal.modes]
    shares = modes[[c for c in modes.columns if c.startswith("energy_share_")]].to_numpy()
    assert np.allclose(shares.sum(axis=1), 1.0, rtol=0, atol=1e-12)  # kinetic-energy fractions of each mode


def test_to_dataframe_without_pandas(short_run, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    message = r"to_dataframe\(\) needs the package pandas.*install vsopt\[dataframe\]"
    with pytest.raises(MissingExtraError, match=message):
        short_run.modal.to_dataframe()


def test_load_dict_with_python_types_keeps_a_readable_text():
    data = read_yaml(BASELINE.read_text(), "x")
    data["sieve"] = {"points": [(0.0, 0.1, 0.1), (0.0, -0.1, 0.1)]}  # tuples: YAML has no tag for them
    case = vsopt.load(data, overrides={"parameters.M": "70 kg"})
    again = case.with_overrides({"parameters.beta": "10 deg"})
    assert [tuple(p) for p in again.config.sieve.points] == [(0.0, 0.1, 0.1), (0.0, -0.1, 0.1)]
    assert again.config.parameters.M == 70.0
    assert vsopt.load(case.text).hash == case.hash


def test_overrides_keep_the_files_comments():
    """Scalar overrides and deletions are written into the file's own text (what an exported optimum starts
    from); a section set as a whole is written fresh. Either way the text reads back as the config."""
    source = BASELINE.read_text()
    case = vsopt.load(BASELINE, overrides={"parameters.beta": "30 deg", "simulation.reltol": 1e-9, "free": None})
    assert "beta: 30 deg                # the paper's range is 0 to 90 deg" in case.text
    kept = [line for line in source.splitlines() if line.lstrip().startswith("#")]
    assert kept and all(line in case.text.splitlines() for line in kept)
    assert "free" not in read_yaml(case.text, "x") and vsopt.load(case.text).hash == case.hash
    assert "# the paper's range" in case.with_overrides({"parameters.M": 70}).text
    whole = vsopt.load(BASELINE, overrides={"forced": {"duration": "2 s", "settle": "1 s"}})
    assert "#" not in whole.text and vsopt.load(whole.text).hash == whole.hash


def test_analyse_reuses_a_model_of_the_same_variant():
    import numpy as np

    case = vsopt.load(BASELINE, overrides=FAST)
    model = vsopt.build_model(case)
    changed = vsopt.load(case, overrides={"parameters.beta": "30 deg"})
    again, fresh = vsopt.analyse(changed, model=model), vsopt.analyse(changed)
    assert again.params.beta == pytest.approx(math.radians(30), rel=1e-15)
    for a, b in (
        (again.modal.natural_frequencies_hz, fresh.modal.natural_frequencies_hz),
        (again.harmonic.X, fresh.harmonic.X),
        (again.frf.amplitude, fresh.frf.amplitude),
    ):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=0)
    with pytest.raises(ValueError, match="kinematics='small_angle'.*the case needs.*kinematics='exact'"):
        vsopt.analyse(vsopt.load(case, overrides={"model.kinematics": "exact"}), model=model)
