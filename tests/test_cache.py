"""The cache of compiled CasADi code (vsopt/cache.py): hits build nothing, bad entries are rebuilt,
and what is compiled computes exactly what the interpreter computes."""

import json
import shutil
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from vsopt.cache import (
    CacheSettingError,
    CompiledCache,
    cached_function,
    cached_nlpsol,
    compile_mode,
    find_compiler,
    find_large_compiler,
)

needs_compiler = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
QUIET = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": 1e-10}


def parametric_nlp(shift: float = 0.0):
    """A small parametric NLP with an exact Hessian: min (1 - x0)^2 + p0 (x1 - x0^2)^2, x0^2 + x1^2 <= p1."""
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 2)
    f = (1 - x[0]) ** 2 + p[0] * (x[1] - x[0] ** 2) ** 2 + shift * x[1]
    g = x[0] ** 2 + x[1] ** 2 - p[1]
    return ca.Function("nlp", [x, p], [f, g], ["x", "p"], ["f", "g"])


def solve(solver):
    sol = solver(x0=[-1.2, 1.0], p=[100.0, 1.5], lbg=-np.inf, ubg=0.0)
    stats = solver.stats()
    assert stats["success"], stats["return_status"]
    return np.array(sol["x"]).ravel(), float(sol["f"]), stats["iter_count"]


def cache_in(folder, mode="wait"):
    return CompiledCache(folder, find_compiler(), mode)


@needs_compiler
def test_second_build_is_a_hit_and_equals_the_interpreter(tmp_path):
    reference = solve(ca.nlpsol("ref", "ipopt", parametric_nlp(), QUIET))
    cache = cache_in(tmp_path)
    first, built = cached_nlpsol("s", parametric_nlp(), QUIET, cache)
    second, hit = cached_nlpsol("s", parametric_nlp(), QUIET, cache)  # a rebuilt graph: the same key
    assert (built.state, hit.state) == ("compiled", "hit")
    assert built.key == hit.key and hit.library is not None
    assert "cached" in hit.method() and "compiled in this run" in built.method()
    for solver in (first, second):
        x, f, iterations = solve(solver)
        # the same IEEE operations in the same order: identical iterates, not merely close ones
        assert np.array_equal(x, reference[0]) and f == reference[1] and iterations == reference[2]


@needs_compiler
def test_the_key_follows_the_graph(tmp_path):
    cache = cache_in(tmp_path)
    _, a = cached_nlpsol("s", parametric_nlp(), QUIET, cache)
    _, b = cached_nlpsol("s", parametric_nlp(shift=1e-3), QUIET, cache)
    _, c = cached_nlpsol("s", parametric_nlp(), {**QUIET, "ipopt.hessian_approximation": "limited-memory"}, cache)
    assert len({a.key, b.key, c.key}) == 3
    assert a.state == b.state == c.state == "compiled"


@needs_compiler
@pytest.mark.parametrize("damage", ["library", "manifest", "checksum", "missing"])
def test_a_corrupt_entry_is_rebuilt_never_trusted(tmp_path, damage):
    cache = cache_in(tmp_path)
    _, built = cached_nlpsol("s", parametric_nlp(), QUIET, cache)
    so, manifest = tmp_path / f"{built.key}.so", tmp_path / f"{built.key}.json"
    if damage == "library":
        # a new file, as another process would leave it: this process still maps the old one
        so.unlink()
        so.write_bytes(b"\x7fELF not a library")
    elif damage == "manifest":
        manifest.write_text("{ truncated")
    elif damage == "checksum":
        meta = json.loads(manifest.read_text())
        manifest.write_text(json.dumps({**meta, "sha256": "0" * 64}))
    else:
        so.unlink()
    assert cache.library(built.key) is None
    solver, again = cached_nlpsol("s", parametric_nlp(), QUIET, cache)
    assert again.state == "compiled"  # rebuilt, not loaded
    assert cache.library(built.key) == so
    assert np.array_equal(solve(solver)[0], solve(ca.nlpsol("ref", "ipopt", parametric_nlp(), QUIET))[0])
    assert cached_nlpsol("s", parametric_nlp(), QUIET, cache)[1].state == "hit"


@needs_compiler
def test_background_compile_serves_the_next_run(tmp_path):
    cache = cache_in(tmp_path, "background")
    solver, queued = cached_nlpsol("s", parametric_nlp(), QUIET, cache)
    assert queued.state == "interpreted" and queued.note == "queued for later runs"
    # a second process meanwhile does not start a second compiler
    _, meanwhile = cached_nlpsol("s", parametric_nlp(), QUIET, cache)
    assert meanwhile.state == "hit" or meanwhile.note == "compiling elsewhere for later runs"
    deadline = time.monotonic() + 120
    while cache.library(queued.key) is None and time.monotonic() < deadline:
        assert cache.failed(queued.key) is None, cache.failed(queued.key)
        time.sleep(0.2)
    later, hit = cached_nlpsol("s", parametric_nlp(), QUIET, cache)
    assert hit.state == "hit"
    assert not (tmp_path / f"{queued.key}.lock").exists()
    assert not list(tmp_path.glob(".job-*"))  # the job's scratch folder is gone
    assert np.array_equal(solve(later)[0], solve(solver)[0])


def test_without_compiler_or_cache_everything_is_interpreted(tmp_path, monkeypatch):
    solver, lookup = cached_nlpsol("s", parametric_nlp(), QUIET, CompiledCache(tmp_path, None, "wait"))
    assert lookup.state == "interpreted" and "no C compiler" in lookup.method()
    assert list(tmp_path.iterdir()) == []
    x = ca.SX.sym("x")
    f = ca.Function("sq", [x], [x**2])
    assert cached_function(f, CompiledCache(tmp_path, None, "wait"))[1].state == "interpreted"
    monkeypatch.setenv("VSOPT_CACHE", "off")
    monkeypatch.setenv("VSOPT_CACHE_DIR", str(tmp_path / "never"))
    _, lookup = cached_nlpsol("s", parametric_nlp(), QUIET)
    assert lookup.state == "interpreted" and "cache off" in lookup.note
    assert not (tmp_path / "never").exists()
    assert solve(solver)[1] == pytest.approx(solve(ca.nlpsol("ref", "ipopt", parametric_nlp(), QUIET))[1], rel=0, abs=0)


def test_bad_settings_are_named(monkeypatch):
    from vsopt.cache import max_c_bytes

    monkeypatch.setenv("VSOPT_COMPILE", "sometimes")
    with pytest.raises(
        CacheSettingError, match="VSOPT_COMPILE='sometimes'.*expected one of background, wait, functions, never"
    ):
        compile_mode()
    monkeypatch.setenv("VSOPT_CACHE_MAX_MB", "lots")
    with pytest.raises(
        CacheSettingError, match="VSOPT_CACHE_MAX_MB='lots' is not a size; expected a number of megabytes"
    ):
        max_c_bytes()


def test_the_suite_uses_its_own_cache_folder(isolated_cache, monkeypatch):
    monkeypatch.delenv("VSOPT_CACHE", raising=False)
    cache = CompiledCache.from_environment()
    assert cache.folder == isolated_cache and cache.mode == "functions"


@needs_compiler
def test_a_compiled_function_and_its_bulk_evaluation_equal_the_interpreter(tmp_path):
    from vsopt.cache import batched, compiled_batch

    p = ca.SX.sym("p", 3)
    f = ca.Function("outputs", [p], [ca.densify(ca.vertcat(ca.sin(p[0]) * p[1], p[2] / (1 + p[0] ** 2), 0))])
    cache = cache_in(tmp_path)
    compiled, lookup = cached_function(f, cache)
    assert lookup.state == "compiled" and cached_function(f, cache)[1].state == "hit"
    P = np.random.default_rng(1).normal(size=(10, 3))
    expected = np.array(f.map(10)(P.T)).T
    assert np.array_equal(np.array(compiled.map(10)(P.T)).T, expected)
    mapped = batched(f, 4)
    _, lookup = cached_function(f, cache, extra=(mapped,))
    batch = compiled_batch(lookup, mapped)
    assert (batch.n_in, batch.n_out, batch.chunk) == (3, 3, 4)
    assert np.array_equal(batch(P), expected)  # 10 rows: two full chunks and a padded one


@needs_compiler
def test_generated_c_too_large_is_not_compiled_and_not_retried(tmp_path, monkeypatch):
    monkeypatch.setenv("VSOPT_CACHE_MAX_MB", "0.0001")
    cache = cache_in(tmp_path)
    solver, lookup = cached_nlpsol("s", parametric_nlp(), QUIET, cache)
    assert lookup.state == "interpreted" and "exceeds the" in lookup.note
    assert cache.failed(lookup.key) is not None and not list(tmp_path.glob("*.so"))
    again = cached_nlpsol("s", parametric_nlp(), QUIET, cache)[1]
    assert again.state == "interpreted" and again.note.startswith("compiling failed before")
    assert solve(solver)[1] == solve(ca.nlpsol("ref", "ipopt", parametric_nlp(), QUIET))[1]
    # the message says to raise the limit: raised, the entry is tried again (the failure was the limit's)
    monkeypatch.setenv("VSOPT_CACHE_MAX_MB", "16")
    assert cache.failed(lookup.key) is None
    raised = cached_nlpsol("s", parametric_nlp(), QUIET, cache)[1]
    assert raised.state == "compiled" and raised.key == lookup.key
    # a failure recorded without its settings (a cache from before they were kept) is tried again too
    (tmp_path / f"{lookup.key}.failed").write_text(json.dumps({"error": "RuntimeError: too large"}))
    assert cache.failed(lookup.key) is None


def small_problem(limits):
    import yaml

    from tests.conftest import OPTIMIZE
    from vsopt.analysis.pipeline import build_model
    from vsopt.analysis.sieve import surface_points
    from vsopt.config.loader import LoadedConfig, read_yaml, validate
    from vsopt.optimize.design import DesignSpace
    from vsopt.optimize.paths import HarmonicPath
    from vsopt.optimize.problem import DesignProblem

    data = read_yaml(OPTIMIZE.read_text(), "optimize_amplitude.yaml")
    data["sieve"] = {"grid": [2, 2]}
    data["optimize"]["variables"] = {k: data["optimize"]["variables"][k] for k in ("ky", "beta")}
    data["optimize"]["limits"] = limits
    loaded = LoadedConfig(validate(data, "small.yaml"), "small", "small.yaml", yaml.safe_dump(data))
    model = build_model(loaded)
    design = DesignSpace.from_config(loaded.config.optimize, loaded.parameters())
    points = surface_points(loaded.parameters(), loaded.config.sieve.grid)
    return DesignProblem(model, design, loaded.config.optimize, HarmonicPath(model, points))


def test_a_design_problem_is_keyed_by_its_structure():
    """Rebuilt in the same process (a second run), the NLP has the same key, so a compiled entry would
    serve it; another limit is another key. NLPs stay interpreted in the suite (VSOPT_COMPILE=functions)."""
    a = small_problem({"transverse_ratio": 0.05, "max_angle": "5 deg"})
    b = small_problem({"transverse_ratio": 0.05, "max_angle": "5 deg"})
    c = small_problem({"transverse_ratio": 0.06, "max_angle": "5 deg"})
    assert a.build.key == b.build.key != c.build.key
    assert a.build.state == "interpreted" and a.build.note == "VSOPT_COMPILE=functions"
    assert a.solve(a.start()).objective == b.solve(b.start()).objective
    summary = a.solution(a.solve(a.start()), ()).solver_summary()
    assert summary["derivatives"] == "CasADi virtual machine (VSOPT_COMPILE=functions)"


@needs_compiler
def test_simulation_on_the_compiled_rhs_matches_the_interpreted_one(model, params, monkeypatch):
    """cvodes on the compiled RHS takes other rounding, so other steps: the motion may differ by the
    integration error, not more. Against a run at 100x tighter tolerances, the compiled run's error is no
    larger than the interpreted run's (twice it, plus ten abstol: cvodes bounds each step's error by
    reltol |x| + abstol); the accelerations at the same states are the same numbers."""
    from vsopt.analysis.simulate import IntegratorSettings, Simulator

    p = params.replace(beta=np.radians(20))
    compiled = Simulator(model)
    assert compiled.rhs_method.startswith("compiled C")
    run = compiled.run(p, 2.0, 1e-3)
    monkeypatch.setenv("VSOPT_CACHE", "off")
    interpreted = Simulator(model)
    assert interpreted.rhs_method.startswith("CasADi virtual machine")
    ref = interpreted.run(p, 2.0, 1e-3)
    s = compiled.settings
    tight = Simulator(model, IntegratorSettings(abstol=s.abstol / 100, reltol=s.reltol / 100)).run(p, 2.0, 1e-3).q
    err_compiled, err_interpreted = np.abs(run.q - tight).max(axis=0), np.abs(ref.q - tight).max(axis=0)
    assert np.all(err_compiled <= 2 * err_interpreted + 10 * s.abstol), (err_compiled, err_interpreted)
    assert np.abs(run.q - ref.q).max() > 0  # other steps indeed (else this test would compare a run with itself)
    X = np.hstack([run.q, run.dq])
    at_same_states = np.array(model.ode.map(len(run.t))(X.T, run.t[None, :], p.vector())).T[:, 6:]
    assert np.array_equal(run.ddq, at_same_states)


def test_a_bad_setting_stops_the_cli_cleanly(tmp_path):
    import os
    import subprocess
    import sys

    from tests.conftest import BASELINE

    out = tmp_path / "out"
    env = {**os.environ, "VSOPT_COMPILE": "sometimes"}
    proc = subprocess.run(
        [sys.executable, "-m", "vsopt", "run", str(BASELINE), "-o", str(out)],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert proc.returncode == 2
    assert "VSOPT_COMPILE='sometimes' is not a compile mode" in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists()


needs_tcc = pytest.mark.skipif(shutil.which("tcc") is None, reason="no tcc (the large-entry compiler)")


@needs_compiler
@needs_tcc
def test_large_entries_go_to_the_large_compiler_and_compute_the_same_bits(tmp_path, monkeypatch):
    """C beyond VSOPT_CACHE_MAX_MB is compiled by tcc (no optimization, fast on huge straight-line code): the
    same IEEE operations in the same order, so the same iterates as the interpreter, to the last bit."""
    monkeypatch.setenv("VSOPT_CACHE_MAX_MB", "0.0001")
    cache = CompiledCache(tmp_path, find_compiler(), "wait", find_large_compiler())
    solver, lookup = cached_nlpsol("s", parametric_nlp(), QUIET, cache)
    assert lookup.state == "compiled" and "tcc (unoptimized)" in lookup.method()
    again = cached_nlpsol("s", parametric_nlp(), QUIET, cache)[1]
    assert again.hit and "tcc (unoptimized), cached" in again.method()
    manifest = json.loads((tmp_path / f"{lookup.key}.json").read_text())
    assert Path(manifest["compiler"]).name == "tcc"
    reference = solve(ca.nlpsol("ref", "ipopt", parametric_nlp(), QUIET))
    x, f, iterations = solve(solver)
    assert np.array_equal(x, reference[0]) and f == reference[1] and iterations == reference[2]
    # and a function with its Jacobian (the simulator's kind of entry)
    fn = parametric_nlp()
    compiled, flookup = cached_function(fn, cache, jacobian=True)
    assert "tcc" in flookup.method()
    args = ([0.3, -0.7], [100.0, 1.5])
    assert all(np.array_equal(np.array(a), np.array(b)) for a, b in zip(compiled(*args), fn(*args)))


@needs_compiler
def test_a_compiler_that_writes_nothing_is_a_failure(tmp_path, monkeypatch):
    monkeypatch.setenv("VSOPT_CACHE_MAX_MB", "0.0001")
    cache = CompiledCache(tmp_path, find_compiler(), "wait", shutil.which("true"))
    _, lookup = cached_nlpsol("s", parametric_nlp(), QUIET, cache)
    assert lookup.state == "interpreted" and "wrote no library" in lookup.note
    assert not list(tmp_path.glob("*.so"))


def test_large_compiler_setting(monkeypatch):
    monkeypatch.setenv("VSOPT_CC_LARGE", "none")
    assert find_large_compiler() is None
    monkeypatch.setenv("VSOPT_CC_LARGE", "no-such-compiler-xyz")
    with pytest.raises(CacheSettingError, match="VSOPT_CC_LARGE='no-such-compiler-xyz' is not a program on PATH"):
        find_large_compiler()
