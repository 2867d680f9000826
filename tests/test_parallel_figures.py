"""Figures drawn in parallel (vsopt.report.parallel): the same files as one after the other, failures reported."""

from __future__ import annotations

import os
import sys
import time

import numpy as np
import pytest

from vsopt.report.parallel import render, worker_count

forks = pytest.mark.skipif(worker_count(2) < 2, reason="parallel drawing needs Linux (fork) and two cores")


def _job(folder, name, text, parent, in_child=None):
    """Write ``text`` to ``name``; ``in_child`` (if given) runs instead when in a forked child."""

    def run():
        if in_child is not None and os.getpid() != parent:
            return in_child()
        if in_child is not None:
            time.sleep(1.0)  # the parent holds its job while the child takes the other
        (folder / name).write_text(text)
        return name

    return run


@forks
def test_parallel_jobs_return_in_order_and_write_every_file(tmp_path):
    parent = os.getpid()
    jobs = {f"f{i}": _job(tmp_path, f"f{i}.txt", str(i), parent) for i in range(7)}
    assert list(render(jobs, workers=3)) == list(jobs)
    assert render(jobs, workers=3) == render(jobs, workers=1) == {f"f{i}": f"f{i}.txt" for i in range(7)}
    assert sorted(p.read_text() for p in tmp_path.iterdir()) == [str(i) for i in range(7)]


@forks
def test_a_failing_drawing_in_a_child_is_raised_naming_it(tmp_path):
    parent = os.getpid()

    def fail():
        raise ValueError("no such axis")

    jobs = {"a": _job(tmp_path, "a", "", parent, fail), "b": _job(tmp_path, "b", "", parent, fail)}
    with pytest.raises(RuntimeError, match=r"drawing [ab] failed in a drawing process:(.|\n)*no such axis"):
        render(jobs, workers=2)


@forks
def test_a_full_disk_in_a_child_is_an_oserror(tmp_path):
    parent = os.getpid()

    def full():
        raise OSError(28, "No space left on device", str(tmp_path / "x.png"))

    jobs = {"a": _job(tmp_path, "a", "", parent, full), "b": _job(tmp_path, "b", "", parent, full)}
    with pytest.raises(OSError) as info:
        render(jobs, workers=2)
    assert info.value.errno == 28 and info.value.filename == str(tmp_path / "x.png")


@forks
def test_a_killed_child_is_reported_with_the_figure_it_did_not_draw(tmp_path):
    parent = os.getpid()
    jobs = {
        "a": _job(tmp_path, "a", "", parent, lambda: os._exit(3)),
        "b": _job(tmp_path, "b", "", parent, lambda: os._exit(3)),
    }
    with pytest.raises(RuntimeError, match=r"drawing [ab]: a drawing process ended without it \(exit codes 3\)"):
        render(jobs, workers=2)


def test_one_worker_runs_here_in_order(tmp_path):
    seen = []
    jobs = {k: (lambda k=k: seen.append(k) or k) for k in "cab"}
    assert render(jobs, workers=1) == {"c": "c", "a": "a", "b": "b"} and seen == ["c", "a", "b"]


@forks
def test_analysis_figures_drawn_in_parallel_are_the_same_pixels(baseline_result, tmp_path):
    """Figures of the baseline run drawn by forked children and here, against one after the other (three of
    them, of each kind: log axes and legends, equal-aspect paths, six panels of 10,001-sample lines)."""
    from PIL import Image

    from vsopt.report.figures import analysis_figure_jobs

    one, many = tmp_path / "one", tmp_path / "many"
    one.mkdir()
    many.mkdir()
    kinds = ("frequency_response", "sieve_trajectories", "forced_time")
    a = render({k: v for k, v in analysis_figure_jobs(baseline_result, one).items() if k in kinds}, workers=1)
    b = render({k: v for k, v in analysis_figure_jobs(baseline_result, many).items() if k in kinds}, workers=2)
    assert a == b and list(a) == [k for k in analysis_figure_jobs(baseline_result, one) if k in kinds] and len(a) == 3
    for name in a.values():
        x, y = (np.asarray(Image.open(d / name)) for d in (one, many))
        assert x.shape == y.shape and x.shape[0] > 300
        assert np.array_equal(x, y), name
        assert len(np.unique(x.reshape(-1, x.shape[-1]), axis=0)) > 10, "a drawing, not a blank"


def test_worker_count_is_one_without_fork(monkeypatch):
    monkeypatch.setattr(sys, "platform", "darwin")
    assert worker_count(8) == 1


def test_worker_count_is_one_in_a_daemon_process():
    """A multiprocessing.Pool worker (daemonic) may not start processes: it draws one figure after another."""
    import multiprocessing

    ctx = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    with ctx.Pool(1) as pool:
        assert pool.apply(worker_count, (8,)) == 1
