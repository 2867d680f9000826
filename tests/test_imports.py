"""What a command imports: nothing it does not use (a structural check of sys.modules, not a timing).

Each case runs in a fresh interpreter and lists the heavy packages present in sys.modules afterwards:
``import vsopt`` and ``vsopt --help`` load none of them (argparse only); ``vsopt check`` no drawing,
numerics beyond the config or unit registry; ``vsopt run --no-figures`` no drawing, no page, no
statistics, signal processing, data frames, cluster or unit registry.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Packages a command loads only when it uses them.
HEAVY = (
    "matplotlib",
    "plotly",
    "jinja2",
    "dask",
    "distributed",
    "SALib",
    "pandas",
    "pint",
    "scipy",
    "scipy.stats",
    "scipy.signal",
    "scipy.integrate",
    "scipy.optimize",
    "casadi",
    "numpy",
    "pydantic",
    "yaml",
    "tqdm",
)


def loaded_after(code: str) -> set[str]:
    """The HEAVY packages in sys.modules after running ``code`` in a fresh interpreter (from the repository)."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    out = subprocess.run(
        [sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, timeout=300, check=False
    )
    assert out.returncode == 0, out.stderr
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


def cli(*argv: str) -> str:
    return f"from vsopt.cli import main\ncode = main({list(argv)!r})\nassert code == 0, code"


def test_import_vsopt_loads_nothing_heavy():
    assert loaded_after("import vsopt") == set()


def test_help_is_argparse_only():
    assert loaded_after("import vsopt.cli") == set()
    assert loaded_after(cli("--help")) == set()
    assert loaded_after(cli("run", "--help")) == set()


def test_check_reads_the_config_only():
    loaded = loaded_after(cli("-q", "check", "configs/baseline.yaml"))
    assert {"pydantic", "yaml"} <= loaded, "it did validate the config"
    assert loaded.isdisjoint({"matplotlib", "plotly", "scipy", "pint", "SALib", "dask", "pandas", "tqdm"})


@pytest.mark.parametrize("figures", [("--no-figures",), ("--figures", "html")])
def test_a_run_imports_what_it_draws_and_no_more(tmp_path, figures):
    loaded = loaded_after(cli("-q", "run", "configs/baseline.yaml", "-o", str(tmp_path / "out"), *figures))
    assert (tmp_path / "out" / "summary.json").is_file()
    assert {"casadi", "numpy"} <= loaded, "it did compute"
    assert ("plotly" in loaded) == ("html" in figures)
    assert loaded.isdisjoint(
        {
            "matplotlib",
            "SALib",
            "dask",
            "distributed",
            "pandas",
            "pint",
            "scipy.stats",
            "scipy.signal",
            "scipy.integrate",
            "scipy.optimize",
        }
    )
