"""Batch studies: case ids, executors agree, nothing lost on SIGKILL, failures isolated, bad files."""

import csv
import io
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import OPTIMIZE, ROOT, unit_problems

from vsopt.cli import main
from vsopt.errors import ConfigError
from vsopt.study.cases import load_study
from vsopt.study.executors import DaskCluster, ProcessPool
from vsopt.study.runner import run_study
from vsopt.study.worker import run_case

FAST = {  # harmonic path only, one start: a case takes well under a second
    "optimize.path": "harmonic",
    "optimize.solver.multistart": 2,
    "optimize.variables.beta": None,
    "frequency_response.points": 50,
}


def study_file(folder: Path, name: str, **content) -> Path:
    data = {"name": name, "base": str(OPTIMIZE), **content}
    data.setdefault("overrides", FAST)
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def metrics(rows):
    return {r["id"]: r["result"]["metrics"] for r in rows if r["status"] == "ok"}


def test_case_ids_are_stable_and_follow_the_content(tmp_path):
    a = load_study(study_file(tmp_path, "ids", grid={"parameters.beta": ["0 deg", "20 deg", "40 deg"]}))
    b = load_study(study_file(tmp_path, "ids", grid={"parameters.beta": ["0 deg", "20 deg", "40 deg"]}))
    assert [c.id for c in a.cases] == [c.id for c in b.cases] and len({c.id for c in a.cases}) == 3
    c = load_study(study_file(tmp_path, "ids", grid={"parameters.beta": ["0 deg", "20 deg", "45 deg"]}))
    assert [x.id for x in c.cases][:2] == [x.id for x in a.cases][:2] and c.cases[2].id != a.cases[2].id
    # the same content written differently is the same case
    d = load_study(study_file(tmp_path, "ids", grid={"parameters.z5": ["-300 mm", -0.3]}))
    assert len(d.cases) == 1
    assert a.cases[1].values["parameters.beta"] == pytest.approx(np.radians(20))


def test_a_case_config_keeps_the_base_configs_comments(tmp_path):
    """A case's config is the base's text with the overrides written in (vsopt.config.yaml_io.edit_yaml, as
    `vsopt run --set`): the base's comments stay, and the text reads back as the overridden data; a list override,
    not edited in place, is written fresh, the same data."""
    from vsopt.config.overrides import apply_overrides
    from vsopt.config.yaml_io import read_yaml

    base_text = OPTIMIZE.read_text()
    comments = [line.split("#", 1)[1] for line in base_text.splitlines() if "#" in line]
    assert len(comments) > 20
    grids = {"cm": {"parameters.beta": ["20 deg"]}, "fresh": {"parameters.beta": ["20 deg"], "sieve.grid": [[3, 3]]}}
    for name, grid in grids.items():
        (case,) = load_study(study_file(tmp_path, name, grid=grid)).cases
        expected = apply_overrides(read_yaml(base_text, "base"), {**FAST, **case.overrides}, "base")
        assert read_yaml(case.text, "case") == {**expected, "name": f"{name}-{case.id}"}
        kept = [c for c in comments if c in case.text]
        assert kept == (comments if name == "cm" else []), name
    assert "  beta: 20 deg " in load_study(tmp_path / "cm.yaml").cases[0].text  # written in place, in its line


def test_samples_are_reproducible_and_within_their_ranges(tmp_path):
    spec = {
        "method": "lhs",
        "count": 20,
        "seed": 4,
        "relative": {"parameters.ky": 0.1},
        "ranges": {"parameters.z5": [-0.35, -0.3]},
    }
    a = load_study(study_file(tmp_path, "s", samples=spec))
    b = load_study(study_file(tmp_path, "s", samples=spec))
    assert [c.id for c in a.cases] == [c.id for c in b.cases] and len(a.cases) == 21  # + nominal
    ky = np.array([c.values["parameters.ky"] for c in a.cases[1:]])
    assert np.all(np.abs(ky / 4801.0 - 1) <= 0.1)
    # Latin hypercube: one sample in each of the 20 strata of every range
    strata = np.floor((ky / 4801.0 - 0.9) / 0.2 * 20).astype(int)
    assert sorted(strata) == list(range(20))


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    folder = tmp_path_factory.mktemp("small")
    return load_study(study_file(folder, "small", grid={"parameters.beta": ["0 deg", "10 deg", "20 deg"]}))


def test_process_pool_dask_and_one_by_one_agree(small, tmp_path):
    from distributed import Client, LocalCluster

    one_by_one = {c.id: run_case({"id": c.id, "mode": c.mode, "text": c.text}) for c in small.cases}
    assert all(o["status"] == "ok" for o in one_by_one.values()), one_by_one
    with ProcessPool(2) as pool:
        r_pool = run_study(small, pool, tmp_path / "pool")
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        with DaskCluster(client=client) as dask:
            r_dask = run_study(small, dask, tmp_path / "dask")
    assert r_pool.success and r_dask.success
    ref = {k: o["result"]["metrics"] for k, o in one_by_one.items()}
    for run in (r_pool, r_dask):
        got = metrics(run.rows)
        assert set(got) == set(ref)
        for k in ref:
            for m in ("along_mean", "transverse_ratio_max", "ellipticity_max", "along_spread", "objective"):
                assert got[k][m] == pytest.approx(ref[k][m], rel=1e-8, abs=1e-12), (k, m)
    # each worker process built the model and the NLP once, then reused them
    builds = [r["build_seconds"] for r in r_pool.rows]
    assert sum(b > 0 for b in builds) <= 2


def test_a_killed_study_resumes_with_every_case_exactly_once(tmp_path):
    grid = {"parameters.beta": [f"{b} deg" for b in (0, 4, 8, 12, 16, 20)]}
    path = study_file(tmp_path, "killed", grid=grid)
    out = tmp_path / "out"
    db = out / "study.sqlite"
    proc = subprocess.Popen(
        [sys.executable, "-m", "vsopt", "study", str(path), "--out", str(out), "--workers", "1", "--quiet"],
        cwd=ROOT,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 120
    first = 0
    while time.time() < deadline and proc.poll() is None:
        if db.exists():
            try:
                first = sqlite3.connect(db).execute("SELECT COUNT(*) FROM cases").fetchone()[0]
            except sqlite3.OperationalError:
                first = 0
            if first >= 1:
                break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert 1 <= first < 6, f"the study should be killed mid-run ({first} cases stored)"
    rows = sqlite3.connect(db).execute("SELECT id, session FROM cases").fetchall()
    first_ids = {i for i, _ in rows}
    assert main(["study", str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    con = sqlite3.connect(db)
    final = con.execute("SELECT id, session, attempts, status FROM cases").fetchall()
    ids = [c.id for c in load_study(path).cases]
    assert sorted(i for i, *_ in final) == sorted(ids)  # every case, once
    assert all(a == 1 and s == "ok" for _, _, a, s in final)
    sessions = {i: s for i, s, *_ in final}
    assert {sessions[i] for i in first_ids} == {rows[0][1]}  # finished cases were not run again
    summary = json.loads((out / "summary.json").read_text())
    assert summary["counts"]["skipped_this_session"] == len(first_ids)


def test_a_failing_case_is_isolated_and_retried_only_on_request(tmp_path, capsys):
    cases = [
        {"parameters.beta": "10 deg"},
        {"parameters.M": "-5 kg"},  # invalid config
        {"optimize.variables": {"kz": {"lower": "180 kN/m", "upper": "200 kN/m"}}},  # infeasible
    ]
    path = study_file(tmp_path, "failing", cases=cases)
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "2", "--quiet"]) == 1
    s = json.loads((out / "summary.json").read_text())
    by = {json.dumps(c["overrides"], sort_keys=True): c for c in s["cases"]}
    assert by[json.dumps(cases[0])]["status"] == "ok"
    assert by[json.dumps(cases[1])]["status"] == "failed"
    assert "parameters.M: must be > 0" in by[json.dumps(cases[1])]["error"]
    infeasible = by[json.dumps(cases[2], sort_keys=True)]
    assert infeasible["status"] == "infeasible" and infeasible["error"] is None  # a result, not a failure
    assert "frequency_margin" in infeasible["missed"] and infeasible["starts"] == 20
    assert s["counts"]["ok"] == 1 and s["counts"]["infeasible"] == 1 and s["counts"]["failed"] == 1
    assert "1 of 3 cases failed" in capsys.readouterr().err
    csv_text = (out / "cases.csv").read_text()
    assert csv_text.count("\n") == 4 and "failed" in csv_text and "infeasible" in csv_text
    # a rerun skips everything; --retry-failed runs the failed case again (the infeasible one is finished)
    assert main(["study", str(path), "--out", str(out), "--quiet"]) == 1
    assert json.loads((out / "summary.json").read_text())["counts"]["ran_this_session"] == 0
    assert main(["study", str(path), "--out", str(out), "--quiet", "--retry-failed"]) == 1
    s = json.loads((out / "summary.json").read_text())
    assert s["counts"]["ran_this_session"] == 0  # the invalid config is recorded without a worker
    assert sorted(c["attempts"] for c in s["cases"]) == [1, 1, 2]


def test_a_study_of_ok_and_infeasible_cases_succeeds(tmp_path, capsys):
    """An infeasible case (no design meets the limits, every start infeasible) is recorded apart from
    failures, shown in cases.csv and report.md, and does not fail the study (exit 0)."""
    path = study_file(
        tmp_path,
        "mixed",
        grid={"optimize.variables.kz.upper": ["200 kN/m", "757841.2 N/m"]},
        overrides={**FAST, "optimize.variables": {"kz": {"lower": "180 kN/m", "upper": "200 kN/m"}}},
    )
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "1"]) == 0
    printed = capsys.readouterr()
    assert "2 cases: 1 ok, 1 infeasible, 0 failed" in printed.out and "error" not in printed.err
    s = json.loads((out / "summary.json").read_text())
    assert s["counts"]["ok"] == 1 and s["counts"]["infeasible"] == 1 and s["counts"]["failed"] == 0
    assert unit_problems(s) == []  # the cases' metrics, designs, limits missed, timing: each number has its unit
    header = next(csv.reader(io.StringIO((out / "cases.csv").read_text())))
    assert {
        "along_mean [m]",
        "direction_error_max [rad]",
        "nearest_mode_relative [1]",
        "f1_hz [Hz]",
        "seconds [s]",
        "optimize.variables.kz.upper [N/m]",
        "design.kz [N/m]",
    } <= set(header), header
    bare = [h for h in header if not h.endswith("]")]
    assert bare == ["id", "status", "overrides", "verified", "session", "missed", "error"]  # text and flags only
    rows = {r["status"]: r for r in csv.DictReader(io.StringIO((out / "cases.csv").read_text()))}
    assert set(rows) == {"ok", "infeasible"} and "frequency_margin" in rows["infeasible"]["missed"]
    assert rows["ok"]["missed"] == "" and rows["infeasible"]["error"] == ""
    report = (out / "report.md").read_text()
    assert "1 ok, 1 infeasible (no design meets the limits), 0 failed" in report
    assert "## Infeasible cases" in report and "## Failed cases" not in report


def test_a_store_from_before_the_infeasible_status_admits_it(tmp_path):
    """An existing study.sqlite whose CHECK constraint knew only ok and failed keeps its rows and takes 'infeasible'."""
    from vsopt.study.store import SCHEMA, Store

    path = tmp_path / "study.sqlite"
    old = sqlite3.connect(path)
    old.execute(SCHEMA.replace("('ok', 'infeasible', 'failed')", "('ok', 'failed')"))
    old.execute(
        "INSERT INTO cases (id, study, mode, overrides, status, session, finished_at) VALUES "
        "('a', 's', 'optimize', '{}', 'ok', 'x', 1.0)"
    )
    old.commit()
    with pytest.raises(sqlite3.IntegrityError):
        old.execute(
            "INSERT INTO cases (id, study, mode, overrides, status, session, finished_at) VALUES "
            "('b', 's', 'optimize', '{}', 'infeasible', 'x', 2.0)"
        )
    old.close()
    with Store(path) as store:
        store.record("b", "s", "optimize", {}, {"status": "infeasible", "result": {"missed": {}}}, "y")
        assert store.statuses() == {"a": "ok", "b": "infeasible"}
    with Store(path) as store:  # opening a current store again changes nothing
        assert [r["id"] for r in store.rows()] == ["a", "b"]


def test_an_edited_study_reports_cases_that_no_longer_belong(tmp_path):
    out = tmp_path / "out"
    path = study_file(tmp_path, "edited", grid={"parameters.beta": ["0 deg", "10 deg"]})
    assert main(["study", str(path), "--out", str(out), "--quiet"]) == 0
    old = {c.id for c in load_study(path).cases}
    path = study_file(tmp_path, "edited", grid={"parameters.beta": ["0 deg", "15 deg"]})
    assert main(["study", str(path), "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    new = {c.id for c in load_study(path).cases}
    assert s["stale_ids"] == sorted(old - new) and len(s["stale_ids"]) == 1
    assert s["counts"]["ran_this_session"] == 1
    assert s["stale_ids"][0] in (out / "report.md").read_text()


def test_a_crashed_worker_fails_only_its_case():
    payloads = [{"id": f"c{i}", "value": i, "die": i == 2} for i in range(5)]
    from crash_helper import run_or_die

    with ProcessPool(2) as pool:
        out = {p["id"]: o for p, o in pool.run(run_or_die, payloads)}
    assert set(out) == {p["id"] for p in payloads}
    assert out["c2"]["status"] == "failed" and "worker crashed" in out["c2"]["error"]
    assert all(out[f"c{i}"]["status"] == "ok" and out[f"c{i}"]["result"]["metrics"]["value"] == i for i in (0, 1, 3, 4))


@pytest.mark.parametrize(
    "content, expected",
    [
        ({"grid": {"parameters.beta": [0]}, "gird": {}}, ["gird: unknown key"]),
        ({"grid": {}}, ["needs cases"]),
        ({"grid": {"parameters.beta": []}}, ["grid.parameters.beta: empty list"]),
        ({"base": "missing.yaml", "grid": {"parameters.beta": [0]}}, ["base: missing.yaml", "file not found"]),
        ({"grid": {"parameters beta": [0]}}, ["grid.parameters beta"]),
        (
            {"samples": {"count": 5, "relative": {"parameters.kyy": 0.1}}},
            ["samples.relative.parameters.kyy", "no numeric value"],
        ),
        ({"samples": {"count": 5, "relative": {"parameters.ky": 1.5}}}, ["samples.relative.parameters.ky"]),
        ({"mode": "fast", "grid": {"parameters.beta": [0]}}, ["mode"]),
    ],
)
def test_invalid_study_files_exit_2(tmp_path, capsys, content, expected):
    data = {"name": "bad", "base": str(OPTIMIZE), **content}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["study", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    for text in expected:
        assert text in err, (text, err)
    assert "Traceback" not in err and not (tmp_path / "out").exists()


def test_bad_study_arguments_exit_2(tmp_path, capsys):
    assert main(["study", "x.yaml", "--workers", "0"]) == 2
    assert "positive whole number" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="study file not found"):
        load_study(tmp_path / "nope.yaml")


def test_cli_runs_on_a_dask_scheduler_address(tmp_path):
    from distributed import LocalCluster

    path = study_file(tmp_path, "viadask", grid={"parameters.beta": ["0 deg", "10 deg"]})
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        assert (
            main(
                [
                    "study",
                    str(path),
                    "--out",
                    str(tmp_path / "out"),
                    "--scheduler",
                    cluster.scheduler_address,
                    "--quiet",
                ]
            )
            == 0
        )
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["executor"]["kind"] == "dask" and s["counts"]["ok"] == 2
