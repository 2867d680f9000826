from pathlib import Path

import pytest

from vsopt.analysis.harmonic import build_harmonic_function
from vsopt.config import load_config
from vsopt.model import ModelVariant, SeparatorModel

ROOT = Path(__file__).resolve().parents[1]
BASELINE = ROOT / "configs" / "baseline.yaml"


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


OPTIMIZE = ROOT / "configs" / "optimize.yaml"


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
