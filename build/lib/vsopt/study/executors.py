"""Where a study's cases run: one interface, a local process pool or a Dask cluster.

``Executor.run(fn, payloads)`` yields ``(payload, outcome)`` as cases finish, in any
order. ``fn`` never raises for a failing case (it returns a failed outcome); a worker
that dies (segfault, out of memory, killed) is turned into a failed outcome for the
case that killed it, and the other cases go on. Processes, not threads: a raw CasADi
integrator called from two threads at once can crash.
"""

from __future__ import annotations

import multiprocessing
import os
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Iterator


def crashed(payload: dict, reason: str) -> dict:
    return {"id": payload["id"], "status": "failed", "error": f"worker crashed: {reason}", "result": None,
            "seconds": None, "build_seconds": None}


THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _one_thread_per_worker() -> None:
    """Pool initializer: one BLAS/OpenMP thread per worker (workers = cores), as Dask's nanny does."""
    for var in THREAD_VARIABLES:
        os.environ.setdefault(var, "1")


class Executor:
    name = "base"
    workers = 1

    def run(self, fn: Callable[[dict], dict], payloads: list[dict]) -> Iterator[tuple[dict, dict]]:  # pragma: no cover
        raise NotImplementedError

    def close(self) -> None:
        """Release the executor's resources."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class ProcessPool(Executor):
    """A local pool of ``workers`` spawned processes (default: the machine's cores)."""

    name = "process pool"

    def __init__(self, workers: int | None = None):
        self.workers = workers or os.cpu_count() or 1
        self._context = multiprocessing.get_context("spawn")  # no fork of a process holding CasADi/OpenMP threads

    def _pool(self, n: int) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=n, mp_context=self._context, initializer=_one_thread_per_worker)

    def run(self, fn, payloads):
        pending = deque(payloads)
        while pending:
            suspects: list[dict] = []
            pool = self._pool(self.workers)
            in_flight: dict = {}
            try:
                while pending or in_flight:
                    while pending and len(in_flight) < 2 * self.workers:
                        p = pending.popleft()
                        in_flight[pool.submit(fn, p)] = p
                    done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
                    for fut in done:
                        p = in_flight.pop(fut)
                        try:
                            out = fut.result()
                        except BrokenProcessPool:
                            suspects.append(p)
                            continue
                        yield p, out
                    if suspects:  # the pool is broken: every case in flight is a suspect
                        suspects += list(in_flight.values())
                        in_flight.clear()
                        break
            finally:
                pool.shutdown(wait=True, cancel_futures=True)
            for p in suspects:  # rerun each suspect alone: only the one that kills its worker fails
                yield p, self._alone(fn, p)

    def _alone(self, fn, payload: dict) -> dict:
        pool = self._pool(1)
        try:
            return pool.submit(fn, payload).result()
        except BrokenProcessPool:
            return crashed(payload, "the worker process died while running this case")
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


class DaskCluster(Executor):
    """Cases as tasks on a Dask distributed cluster: a scheduler ADDRESS, or a given Client."""

    name = "dask"

    def __init__(self, address: str | None = None, client=None):
        from distributed import Client

        self._own = client is None
        self.client = client if client is not None else Client(address, timeout="10s")
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def run(self, fn, payloads):
        from distributed import as_completed

        futures = {self.client.submit(fn, p, pure=False, key=f"vsopt-case-{p['id']}-{os.urandom(4).hex()}"): p for p in payloads}
        for fut in as_completed(futures):
            p = futures[fut]
            try:
                out = fut.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker, CommClosedError, ...: that case fails
                out = crashed(p, f"{type(exc).__name__}: {exc}")
            yield p, out

    def close(self) -> None:
        if self._own:
            self.client.close()
