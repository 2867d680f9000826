"""Study faults: no process outlives a killed study, Ctrl-C keeps what finished, cases lost to the
infrastructure rerun, a damaged store is refused and kept, a silent scheduler does not hang.

Every test is bounded in time: processes that could hang run as subprocesses with timeouts, and
network tests use 127.0.0.1 only.
"""

import json
import os
import random
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import pytest
from conftest import ROOT
from test_study import FAST, study_file

from vsopt.cli import main
from vsopt.report.output import MARKER, Owner, study_folder
from vsopt.study import store as store_module
from vsopt.study.cases import load_study
from vsopt.study.executors import Executor, lost
from vsopt.study.runner import run_study
from vsopt.study.store import Store

TESTS = Path(__file__).resolve().parent
SLOW = {"optimize.solver.multistart": 200}  # about a minute a case (0.2-0.3 s a start): still running then
LINUX_PROC = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process table from /proc")


def _stat(pid: int) -> list[str] | None:
    """Fields of /proc/PID/stat after the command name (state first), or None if there is no such process."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None


def descendants(pid: int) -> dict[int, str]:
    """Every process below ``pid``, with its start time (so that a recycled pid is not mistaken for it)."""
    children: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit() and (st := _stat(int(d.name))) is not None:
            children.setdefault(int(st[1]), []).append(int(d.name))
    out, todo = {}, [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            if (st := _stat(c)) is not None:
                out[c] = st[19]
                todo.append(c)
    return out


def alive(pid: int, started: str) -> bool:
    st = _stat(pid)
    return st is not None and st[19] == started and st[0] != "Z"


def query(db: Path, sql: str) -> list[tuple]:
    con = sqlite3.connect(db)
    try:
        return con.execute(sql).fetchall()
    finally:
        con.close()


def stored_cases(db: Path) -> int:
    try:
        return query(db, "SELECT COUNT(*) FROM cases")[0][0] if db.exists() else 0
    except sqlite3.Error:
        return 0


def start_study(path: Path, out: Path, *extra: str) -> subprocess.Popen:
    """``vsopt study`` in a session of its own (a process group the test can signal and clean up)."""
    return subprocess.Popen(
        [sys.executable, "-m", "vsopt", "study", str(path), "--out", str(out), "--quiet", *extra],
        cwd=ROOT,
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_until(condition, timeout: float, what: str) -> None:
    deadline = time.time() + timeout
    while not condition():
        if time.time() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.05)


def kill_group(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=30)


@LINUX_PROC
def test_no_process_outlives_a_killed_study(tmp_path):
    """SIGKILL of the main process alone: its workers and the resource tracker end within seconds."""
    path = study_file(tmp_path, "orphans", grid={"parameters.beta": [f"{b} deg" for b in (0, 5, 10, 15, 20, 25)]})
    out = tmp_path / "out"
    proc = start_study(path, out, "--workers", "2")
    try:
        wait_until(lambda: stored_cases(out / "study.sqlite") >= 1 or proc.poll() is not None, 120, "the first case")
        assert proc.poll() is None, "the study ended before it could be killed"
        below = descendants(proc.pid)
        assert len(below) >= 3, below  # two workers and the resource tracker
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        killed = time.time()
        deadline = killed + 5.0
        while time.time() < deadline and any(alive(p, s) for p, s in below.items()):
            time.sleep(0.1)
        left = {p for p, s in below.items() if alive(p, s)}
        assert not left, f"{len(left)} of {len(below)} processes outlived the killed study by 5 s"
    finally:
        kill_group(proc)


@LINUX_PROC
def test_ctrl_c_stores_what_finished_and_stops_at_once(tmp_path):
    """SIGINT to the study's process group (what a terminal's Ctrl-C does) while two long cases run."""
    cases = [
        {"parameters.beta": "10 deg"},
        {"parameters.beta": "20 deg", **SLOW},
        {"parameters.beta": "30 deg", **SLOW},
    ]
    path = study_file(tmp_path, "interrupted", cases=cases)
    out = tmp_path / "out"
    db = out / "study.sqlite"
    proc = start_study(path, out, "--workers", "2")
    try:
        wait_until(lambda: stored_cases(db) >= 1 or proc.poll() is not None, 120, "the fast case")
        assert proc.poll() is None, "the study ended before the interrupt"
        below = descendants(proc.pid)
        os.killpg(proc.pid, signal.SIGINT)
        interrupted = time.time()
        _, err = proc.communicate(timeout=40)  # the slow cases need most of a minute more: waiting for them fails here
        took = time.time() - interrupted  # a bound on behaviour (no waiting for running cases), not a speed measurement
    finally:
        kill_group(proc)
    assert proc.returncode == 130, err
    assert took < 20, f"the study took {took:.1f} s to stop after Ctrl-C"
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines == [
        f"vsopt: interrupted: 1 of the 3 cases of this run were stored in {db}; a rerun resumes with the other 2"
    ], err
    assert query(db, "SELECT status FROM cases") == [("ok",)]
    wait_until(lambda: not any(alive(p, s) for p, s in below.items()), 5, "the workers to end")


class _Lossy(Executor):
    """Stands in for a cluster whose scheduler dies: the first ``lose`` cases are lost, the others finish.

    What is tested is how the runner and the CLI treat the outcomes, not the cases' computation, so a
    finished case returns a fixed outcome at once.
    """

    name = "test cluster"

    def __init__(self, lose: int = 0):
        self.lose = lose

    def run(self, fn, payloads):
        for i, p in enumerate(payloads):
            done = {
                "id": p["id"],
                "status": "ok",
                "error": None,
                "result": {"metrics": {"along_mean": 1.0e-3}},
                "seconds": 0.0,
                "build_seconds": 0.0,
            }
            yield p, (lost(p, "FutureCancelledError: scheduler-connection-lost") if i < self.lose else done)


def test_a_case_lost_to_the_infrastructure_is_not_stored_and_reruns(tmp_path, capsys, monkeypatch):
    path = study_file(tmp_path, "lossy", cases=[{"parameters.beta": "0 deg"}, {"parameters.beta": "10 deg"}])
    out = tmp_path / "out"
    monkeypatch.setattr("vsopt.study.executors.ProcessPool", lambda workers=None: _Lossy(lose=1))
    assert main(["study", str(path), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "1 cases were lost to the test cluster (FutureCancelledError: scheduler-connection-lost)" in err
    assert "not stored, so a rerun runs them" in err and "Traceback" not in err
    first = dict(query(out / "study.sqlite", "SELECT id, status FROM cases"))
    assert list(first.values()) == ["ok"]
    # a plain rerun (no --retry-failed) runs the lost case, and only it
    monkeypatch.setattr("vsopt.study.executors.ProcessPool", lambda workers=None: _Lossy(lose=0))
    assert main(["study", str(path), "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["counts"]["ran_this_session"] == 1 and s["counts"]["ok"] == 2
    assert all(c["attempts"] == 1 for c in s["cases"])


@contextmanager
def dask_processes(folder: Path):
    """A Dask scheduler and one worker (no nanny), processes of their own on 127.0.0.1: (scheduler, worker, address)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
    file = folder / "scheduler.json"
    dask = [sys.executable, "-m", "dask"]
    quiet = {"start_new_session": True, "env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    scheduler = subprocess.Popen(
        [*dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(file)],
        **quiet,
    )
    worker = None
    try:
        wait_until(lambda: file.exists() and file.stat().st_size > 0, 60, "the scheduler")
        address = json.loads(file.read_text())["address"]
        worker = subprocess.Popen(
            [*dask, "worker", address, "--no-nanny", "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"],
            **quiet,
        )
        yield scheduler, worker, address
    finally:
        for proc in (scheduler, worker):
            if proc is not None:
                kill_group(proc)


PAYLOADS = [{"id": f"c{i}", "value": i, "sleep": 0.0 if i == 0 else 60.0} for i in range(4)]


def test_losing_the_dask_scheduler_loses_the_cases_in_flight(tmp_path):
    """A real scheduler killed mid-study: the cases in flight are lost (rerun on resume), not failed."""
    from crash_helper import sleep_then_return

    from vsopt.study.executors import DaskCluster

    outcomes = {}
    with dask_processes(tmp_path) as (scheduler, _, address), DaskCluster(address, timeout=3.0) as cluster:
        cluster.client.wait_for_workers(1, timeout=60)
        for p, o in cluster.run(sleep_then_return, PAYLOADS):
            outcomes[p["id"]] = o
            if p["id"] == "c0":
                os.kill(scheduler.pid, signal.SIGKILL)
    assert outcomes["c0"]["status"] == "ok"
    assert {outcomes[f"c{i}"]["status"] for i in (1, 2, 3)} == {"lost"}, outcomes
    assert all("scheduler" in outcomes[f"c{i}"]["error"] for i in (1, 2, 3))


LOSE_THE_WORKERS = """
import json, sys
from crash_helper import sleep_then_return
from vsopt.study.executors import DaskCluster
with DaskCluster(sys.argv[1], timeout=3.0, no_workers_s=2.0) as cluster:
    cluster.client.wait_for_workers(1, timeout=60)
    for p, o in cluster.run(sleep_then_return, json.loads(sys.argv[2])):
        print(json.dumps([p["id"], o["status"], o["error"]]), flush=True)
"""


def test_a_cluster_without_workers_loses_its_cases_instead_of_waiting(tmp_path):
    """The only worker killed mid-study: Dask would wait for a worker forever; the cases are lost instead."""
    with dask_processes(tmp_path) as (_, worker, address):
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
        child = subprocess.Popen(
            [sys.executable, "-c", LOSE_THE_WORKERS, address, json.dumps(PAYLOADS)],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            start_new_session=True,
        )
        try:
            first = json.loads(child.stdout.readline() or "null")
            os.kill(worker.pid, signal.SIGKILL)
            rest, _ = child.communicate(timeout=60)  # waiting for a worker that never comes fails here
        finally:
            kill_group(child)
    assert first == ["c0", "ok", None]
    outcomes = [json.loads(line) for line in rest.splitlines()]
    assert sorted(i for i, *_ in outcomes) == ["c1", "c2", "c3"]
    assert all(st == "lost" and "no Dask worker connected to the scheduler for 2 s" in err for _, st, err in outcomes)


def test_a_failed_case_is_reported_with_the_retry_hint(tmp_path, capsys):
    path = study_file(tmp_path, "hint", cases=[{"parameters.M": "-5 kg"}])  # invalid: recorded without a worker
    out = tmp_path / "out"
    for _ in range(2):  # the first run and a plain rerun, which skips the failed case
        assert main(["study", str(path), "--out", str(out), "--quiet"]) == 1
        err = capsys.readouterr().err
        assert "1 of 1 cases failed" in err and "a rerun skips them unless --retry-failed" in err


def _valid_store(path: Path, cases: int = 1) -> None:
    with Store(path) as s:
        for i in range(cases):
            s.record(f"id{i}", "damaged", "analysis", {"k": i}, {"status": "ok", "result": {"blob": "x" * 2000}}, "s")


def _garbage(path: Path) -> None:
    path.write_bytes(random.Random(1).randbytes(8192))


def _truncated(path: Path) -> None:
    _valid_store(path, cases=200)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _execute(path: Path, *statements: str) -> None:
    con = sqlite3.connect(path)
    try:
        with con:
            for sql in statements:
                con.execute(sql)
    finally:
        con.close()  # the last connection: its WAL is folded into the file, which then stands alone


def _other_app(path: Path) -> None:
    _execute(
        path, "CREATE TABLE photos (id INTEGER PRIMARY KEY, name TEXT)", "INSERT INTO photos (name) VALUES ('a.jpg')"
    )


def _wrong_schema(path: Path) -> None:
    _execute(path, "CREATE TABLE cases (id TEXT PRIMARY KEY, value REAL)", "INSERT INTO cases VALUES ('a', 1.0)")


def _missing_table(path: Path) -> None:
    _valid_store(path)
    _execute(path, "DROP TABLE cases")


def _directory(path: Path) -> None:
    path.mkdir()
    (path / "keep.txt").write_text("mine")


def _zero_length(path: Path) -> None:
    path.write_bytes(b"")


def _read_only(path: Path) -> None:
    _valid_store(path)
    path.chmod(0o444)


def _snapshot(folder: Path) -> dict:
    """Every entry but the marker (which each study run stamps anew) and its content."""
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else None
        for p in sorted(folder.rglob("*"))
        if p.name != MARKER
    }


def _study_folder(out: Path, path: Path) -> None:
    """Make ``out`` the output folder of the study ``path`` (its marker), as an earlier run of it would."""
    with study_folder(out, Owner.of_study(load_study(path))):
        pass


@pytest.mark.parametrize(
    "damage, code, expected",
    [
        (_garbage, 2, "is not an SQLite database"),
        (_truncated, 2, "is damaged"),
        (_other_app, 2, "has no 'cases' table (tables: photos), so it is not a vsopt study store"),
        (_wrong_schema, 2, "has a 'cases' table without the columns study, mode, overrides, status, result"),
        (_missing_table, 2, "has no 'cases' table (tables: none)"),
        (_directory, 2, "is a directory, not a study store"),
        (_zero_length, 2, "is empty (0 bytes), not a study store"),
        pytest.param(
            _read_only,
            1,
            "is read-only",
            marks=pytest.mark.skipif(
                hasattr(os, "geteuid") and os.geteuid() == 0, reason="root writes read-only files"
            ),
        ),
    ],
    ids=["garbage", "truncated", "other-app", "wrong-schema", "missing-table", "directory", "zero-length", "read-only"],
)
def test_a_damaged_store_is_named_and_kept(tmp_path, capsys, damage, code, expected):
    path = study_file(tmp_path, "damaged", cases=[{"parameters.M": "-5 kg"}])  # never reaches a worker
    out = tmp_path / "out"
    _study_folder(out, path)  # the study's own folder: what is refused is the store, not the folder
    db = out / "study.sqlite"
    damage(db)
    before = _snapshot(out)
    assert main(["study", str(path), "--out", str(out), "--quiet"]) == code
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"vsopt: error: the study store {db} ") and expected in err, err
    assert "left untouched" in err or "make it writable" in err
    assert _snapshot(out) == before  # the damaged file is kept as it was, and nothing is written beside it


def test_a_locked_store_is_named_and_kept(tmp_path, capsys, monkeypatch):
    path = study_file(tmp_path, "locked", cases=[{"parameters.M": "-5 kg"}])
    out = tmp_path / "out"
    _study_folder(out, path)
    _valid_store(out / "study.sqlite")
    monkeypatch.setattr(store_module, "LOCK_TIMEOUT_S", 0.3)
    holder = sqlite3.connect(out / "study.sqlite")
    holder.execute("BEGIN EXCLUSIVE")  # another process (here: a connection) is writing
    try:
        assert main(["study", str(path), "--out", str(out), "--quiet"]) == 1
    finally:
        holder.rollback()
        holder.close()
    err = capsys.readouterr().err
    assert "is locked by another process (waited 0.3 s)" in err and err.count("\n") == 1, err
    assert query(out / "study.sqlite", "SELECT id FROM cases") == [("id0",)]


def test_a_new_store_is_built_whole(tmp_path):
    """The store's final name only ever holds a finished database: no temporaries are left beside it."""
    db = tmp_path / "new" / "study.sqlite"
    with Store(db) as s:
        assert s.statuses() == {}
    assert db.stat().st_size > 0
    assert sorted(p.name for p in db.parent.iterdir()) == ["study.sqlite"]


def test_a_new_store_is_built_where_there_are_no_hard_links(tmp_path, monkeypatch):
    def no_links(src, dst):
        raise PermissionError(1, "Operation not permitted")  # what FAT or some network filesystems answer

    monkeypatch.setattr(os, "link", no_links)
    db = tmp_path / "study.sqlite"
    with Store(db) as s:
        s.record("a", "s", "analysis", {}, {"status": "ok", "result": {"x": 1}}, "s1")
    with Store(db) as s:
        assert s.statuses() == {"a": "ok"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.sqlite"]


def test_a_resumed_run_still_opens_its_own_store(tmp_path):
    """The checks accept what vsopt wrote (guards them against refusing a good store)."""
    ls = load_study(study_file(tmp_path, "own", overrides=FAST, cases=[{"parameters.M": "-5 kg"}]))
    for _ in range(2):
        run = run_study(ls, _Lossy(), tmp_path / "out")
        assert len(run.rows) == 1 and run.rows[0]["status"] == "failed"


@pytest.fixture
def silent_listener():
    """A TCP server on 127.0.0.1 that accepts connections and never sends a byte."""
    server = socket.create_server(("127.0.0.1", 0))
    held: list[socket.socket] = []

    def accept():
        while True:
            try:
                held.append(server.accept()[0])
            except OSError:
                return

    threading.Thread(target=accept, daemon=True).start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()
    for conn in held:
        conn.close()


def test_a_silent_scheduler_gives_one_line_within_its_timeout(tmp_path, silent_listener):
    path = study_file(tmp_path, "silent", grid={"parameters.beta": ["0 deg"]})
    t0 = time.time()
    try:
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "vsopt",
                "study",
                str(path),
                "--out",
                str(tmp_path / "out"),
                "--scheduler",
                silent_listener,
                "--quiet",
            ],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=60,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"vsopt study --scheduler {silent_listener} hung past 60 s (its timeout is 10 s)")
    assert done.returncode == 1, done.stderr
    assert done.stderr == (
        f"vsopt: error: cannot reach the Dask scheduler {silent_listener}: it accepted the "
        "connection but gave no answer within 11 s (not a Dask scheduler, or a hung one)\n"
    )
    assert time.time() - t0 < 45
    assert not (tmp_path / "out").exists()
