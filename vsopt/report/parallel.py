"""Draw the figures of a results folder in parallel: forked processes that share the jobs.

A results folder's figures are independent drawings (each saves its own file) and drawing is most of a
command's time (matplotlib is single-threaded). On Linux the jobs are shared between this process and
forked children, each taking the next undrawn job; a child inherits the results and matplotlib already
imported, so nothing is pickled but the file names it sends back. Elsewhere, or with one core, the jobs
run here one after the other. Either way the files are the same.
"""

from __future__ import annotations

import os
import queue
import sys
import traceback
from collections.abc import Callable

__all__ = ["Job", "render", "worker_count"]

#: A drawing: saves its file and returns its name (the key in report.md's list of figures).
Job = Callable[[], str]

#: Most processes drawing at once (matplotlib's memory per process is some 100 MB).
MAX_WORKERS = 4


def worker_count(jobs: int) -> int:
    """Processes to draw ``jobs`` figures: the cores this process may use, at most one a job (one where
    it cannot fork children)."""
    if not sys.platform.startswith("linux"):  # fork is the only start that inherits the results; Linux only
        return 1
    import multiprocessing

    if multiprocessing.current_process().daemon:  # e.g. a multiprocessing.Pool worker: it may have no children
        return 1
    cores = len(os.sched_getaffinity(0))
    return max(1, min(cores, MAX_WORKERS, jobs))


def render(jobs: dict[str, Job], workers: int | None = None) -> dict[str, str]:
    """Run every job; returns {key: file name} in the order of ``jobs``.

    Give the slowest jobs first: each process takes the next job as it finishes one. A job's exception is
    raised here (an OSError as itself, e.g. a full disk; anything else as a RuntimeError naming the job);
    a child that dies without an answer (killed) is a RuntimeError naming its figures.
    """
    keys = list(jobs)
    n = worker_count(len(keys)) if workers is None else max(1, min(workers, len(keys)))
    if n <= 1:
        return {k: jobs[k]() for k in keys}
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    counter = ctx.Value("i", 0)
    answers = ctx.Queue()
    for stream in (sys.stdout, sys.stderr):  # a buffered line would be written again by every child
        stream.flush()
    children = [ctx.Process(target=_child, args=(jobs, keys, counter, answers), daemon=True) for _ in range(n - 1)]
    done: dict[str, str] = {}
    try:
        for child in children:
            child.start()
        for i in _take(counter, len(keys)):  # this process draws too
            done[keys[i]] = jobs[keys[i]]()
        while len(done) < len(keys):
            try:
                i, ok, value = answers.get(timeout=0.1)
            except queue.Empty:
                if any(c.is_alive() for c in children) or not answers.empty():
                    continue
                break  # every child has ended and nothing more is coming
            if not ok:
                _raise(keys[i], value)
            done[keys[i]] = value
    finally:
        for child in children:
            if child.is_alive() and len(done) < len(keys):
                child.terminate()
            child.join()
    missing = [k for k in keys if k not in done]
    if missing:
        codes = ", ".join(str(c.exitcode) for c in children)
        raise RuntimeError(f"drawing {', '.join(missing)}: a drawing process ended without it (exit codes {codes})")
    return {k: done[k] for k in keys}


def _take(counter, n: int):
    """The indices of the jobs this process takes, one at a time, until none is left."""
    while True:
        with counter.get_lock():
            i = counter.value
            counter.value += 1
        if i >= n:
            return
        yield i


def _child(jobs, keys, counter, answers) -> None:
    try:
        for i in _take(counter, len(keys)):
            try:
                answers.put((i, True, jobs[keys[i]]()))
            except OSError as exc:
                answers.put((i, False, ("OSError", exc.errno, exc.strerror, exc.filename)))
            except Exception:  # noqa: BLE001 - any failure of a drawing goes back to the parent, named
                answers.put((i, False, ("Exception", traceback.format_exc())))
    except KeyboardInterrupt:  # Ctrl-C reaches the whole process group: the parent reports it, once
        os._exit(130)


def _raise(key: str, value: tuple) -> None:
    if value[0] == "OSError":
        raise OSError(value[1], value[2], value[3])
    raise RuntimeError(f"drawing {key} failed in a drawing process:\n{value[1]}")
