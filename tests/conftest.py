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
