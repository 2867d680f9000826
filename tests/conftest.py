from pathlib import Path

import pytest

from vsopt.analysis.harmonic import build_harmonic_function
from vsopt.config import load_config
from vsopt.model import ModelVariant, SeparatorModel

ROOT = Path(__file__).resolve().parents[1]
BASELINE = ROOT / "configs" / "baseline.yaml"


@pytest.fixture(scope="session", autouse=True)
def isolated_cache(request, tmp_path_factory):
    """Tests never read or write the user's cache folder (vsopt.cache): they keep their own, in pytest's
    cache (.pytest_cache/d/vsopt-cache, kept between runs: a second run of the suite compiles nothing),
    or a session folder when pytest's cache is off (-p no:cacheprovider). NLPs stay interpreted
    (compiling one takes minutes of the suite's two cores); small Functions are compiled once.
    Subprocesses (CLI tests, study workers) inherit the settings; VSOPT_CACHE=off in the environment
    is kept (the suite then runs interpreted)."""
    mp = pytest.MonkeyPatch()
    cache = getattr(request.config, "cache", None)
    folder = cache.mkdir("vsopt-cache") if cache is not None else tmp_path_factory.mktemp("vsopt-cache")
    mp.setenv("VSOPT_CACHE_DIR", str(folder))
    mp.setenv("VSOPT_COMPILE", "functions")
    yield Path(folder)
    mp.undo()


@pytest.fixture(scope="session")
def baseline():
    return load_config(BASELINE)


@pytest.fixture(scope="session")
def params(baseline):
    return baseline.parameters()


@pytest.fixture(scope="session")
def models():
    return {
        (k, s): SeparatorModel.build(ModelVariant(k, s))
        for k in ("small_angle", "exact")
        for s in ("corrected", "paper")
    }


@pytest.fixture(scope="session")
def model(models):
    return models[("small_angle", "corrected")]


@pytest.fixture(scope="session")
def harmonic_fn(model):
    return build_harmonic_function(model)


@pytest.fixture(scope="session")
def baseline_result(baseline):
    from vsopt.analysis.pipeline import run_analysis

    return run_analysis(baseline)


OPTIMIZE = ROOT / "configs" / "optimize_amplitude.yaml"


@pytest.fixture(scope="session")
def quick_optimization():
    """The amplitude problem on the harmonic path from one start (seconds), verified by simulation."""
    import vsopt

    return vsopt.optimize(
        vsopt.load(OPTIMIZE, overrides={"optimize.path": "harmonic", "optimize.solver.multistart": 0})
    )


def write_config(folder: Path, name: str, base: Path = OPTIMIZE, **sections) -> Path:
    """A config derived from ``base``: each keyword replaces (dict: updates) one top-level section."""
    import yaml

    data = yaml.safe_load(base.read_text())
    for key, value in sections.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    data["name"] = name
    path = Path(folder) / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="session")
def optimize_variables():
    import yaml

    return yaml.safe_load(OPTIMIZE.read_text())["optimize"]["variables"]


def single_mass(params, zeta: float = 0.0):
    """The separator reduced to one mass on springs along y: (parameters, k, omega_n).

    beta = 0 and the coupling at O1: with the attachment points at x = 0 and +-z1 the leaf springs'
    y forces produce no moment in the linearization, and a coupling at O1 none either, so y
    decouples with k = 4 ky + ky5; the damping c = 2 zeta sqrt(k M) is shared as c/5 by the four
    leaves and the coupling, every other damping zero.
    """
    import numpy as np

    base = params.replace(beta=0.0, r_c=0.0, x5=0.0, y5=0.0, z5=0.0, bx=0.0, by=0.0, bz=0.0, bx5=0.0, by5=0.0, bz5=0.0)
    k = 4 * base.ky + base.ky5
    c = 2 * zeta * np.sqrt(k * base.M)
    return base.replace(by=c / 5, by5=c / 5), k, np.sqrt(k / base.M)


def unit_problems(summary: dict) -> list[str]:
    """Why ``summary`` (a summary.json's content) breaks the unit rule: a number without a unit in its ``units``
    block, or a ``units`` entry for no number. Empty when every number has its unit."""
    from vsopt.report.units import numeric_paths

    skip = ("meta", "methods", "method_descriptions", "units")
    own = {k: v for k, v in summary.items() if k not in skip and not (isinstance(v, dict) and "units" in v)}
    keys = {".".join(p) for p, _, _ in numeric_paths(own)}
    units = summary.get("units", {})
    problems = [f"{k}: no unit" for k in sorted(keys) if units.get(k) is None]
    problems += [f"{k}: a unit for no number" for k in sorted(set(units) - keys)]
    for k, v in summary.items():  # the sub-summaries (an optimization's baseline and optimized) by the same rule
        if isinstance(v, dict) and "units" in v:
            problems += [f"{k}.{p}" for p in unit_problems(v)]
    return problems
