"""Where a study's cases run: one interface, a local process pool or a Dask cluster.

``Executor.run(fn, payloads)`` yields ``(payload, outcome)`` as cases finish, in any
order. ``fn`` never raises for a failing case (it returns a failed outcome). Two kinds
of failure come from the executor itself:

- a case that kills the worker running it (segfault, out of memory) is a failed outcome
  (:func:`crashed`): it failed by itself and reruns only with ``--retry-failed``;
- a case lost to the infrastructure (the Dask scheduler gone, the connection closed) is
  a ``lost`` outcome (:func:`lost`): it is not stored, so a plain rerun runs it again.

Workers never outlive the process that started them: a pool worker dies with its parent
(``PR_SET_PDEATHSIG`` on Linux, a watchdog thread elsewhere), ignores Ctrl-C (the main
process stores what finished, then terminates the workers) and the pool is torn down
without waiting for running cases when the run is abandoned (interrupt, an error while
storing, the consumer stopping early). Processes, not threads: a raw CasADi integrator
called from two threads at once can crash.
"""

from __future__ import annotations

import asyncio
import ctypes
import ctypes.util
import multiprocessing
import os
import re
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, ThreadPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager

from ..extras import require_extra

#: outcome status of a case lost to the infrastructure: never stored, rerun on resume
LOST = "lost"

#: seconds to connect to a Dask scheduler and hear its answer
SCHEDULER_TIMEOUT_S = 10.0

#: seconds without any Dask worker after which the outstanding cases are lost
NO_WORKERS_S = 60.0

#: how often the main process looks for finished Dask tasks, and for the cluster's workers
DASK_POLL_S = 0.05
WORKER_CHECK_S = 2.0

#: how often a worker's watchdog looks whether its parent is still alive
WATCHDOG_PERIOD_S = 1.0

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


def _outcome(payload: dict, status: str, error: str) -> dict:
    return {
        "id": payload["id"],
        "status": status,
        "error": error,
        "result": None,
        "seconds": None,
        "build_seconds": None,
    }


def crashed(payload: dict, reason: str) -> dict:
    """The outcome of a case that killed its worker: failed by itself."""
    return _outcome(payload, "failed", f"worker crashed: {reason}")


def lost(payload: dict, reason: str) -> dict:
    """The outcome of a case lost to the infrastructure: not the case's fault, run again on resume."""
    return _outcome(payload, LOST, reason)


def _die_with_parent(parent_pid: int) -> None:
    """End this process when ``parent_pid`` (the process that started it) ends, whatever the way it ends.

    On Linux the kernel sends SIGKILL at the parent's death (prctl PR_SET_PDEATHSIG), even
    while this process is deep in CasADi's C code; the watchdog thread is the portable
    fallback (it runs whenever the GIL is free). Both compare with the parent's pid, not
    with 1: a subreaper may adopt the orphan.
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # no usable libc: the watchdog alone
            pass
    if os.getppid() != parent_pid:  # the parent died before the request above took effect
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(WATCHDOG_PERIOD_S)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="vsopt-parent-watchdog", daemon=True).start()


def _start_worker(parent_pid: int, pids) -> None:
    """Pool initializer: tie the worker to its parent, leave Ctrl-C to the parent, one BLAS/OpenMP thread.

    One thread per worker (workers = cores), as Dask's nanny does; ``pids`` tells the
    parent this worker's pid, so that it can terminate exactly its own workers.
    """
    _die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for var in THREAD_VARIABLES:
        os.environ.setdefault(var, "1")
    pids.put(os.getpid())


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

    @contextmanager
    def _pool(self, n: int) -> Iterator[ProcessPoolExecutor]:
        """A pool of ``n`` workers; left by an exception (Ctrl-C, GeneratorExit) it terminates them first.

        ``shutdown(wait=True)`` alone would wait for the running cases, whose results
        nobody would take any more.
        """
        pids = self._context.SimpleQueue()
        pool = ProcessPoolExecutor(
            max_workers=n, mp_context=self._context, initializer=_start_worker, initargs=(os.getpid(), pids)
        )
        try:
            yield pool
        except BaseException:
            self._terminate(pids)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
            pids.close()

    @staticmethod
    def _terminate(pids) -> None:
        mine = set()
        while not pids.empty():
            mine.add(pids.get())
        # Process.terminate signals only a child not yet reaped, so a recycled pid is never hit
        for proc in multiprocessing.active_children():
            if proc.pid in mine:
                proc.terminate()

    def run(self, fn, payloads):
        pending = deque(payloads)
        while pending:
            suspects: list[dict] = []
            with self._pool(self.workers) as pool:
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
                except KeyboardInterrupt:  # hand over what finished before the interrupt, then stop
                    finished = [
                        (in_flight[f], f.result())
                        for f in list(in_flight)
                        if f.done() and not f.cancelled() and f.exception() is None
                    ]
                    in_flight.clear()
                    yield from finished
                    raise
            for p in suspects:  # rerun each suspect alone: only the one that kills its worker fails
                yield p, self._alone(fn, p)

    def _alone(self, fn, payload: dict) -> dict:
        with self._pool(1) as pool:
            try:
                return pool.submit(fn, payload).result()
            except BrokenProcessPool:
                return crashed(payload, "the worker process died while running this case")


async def _identity(address: str, timeout: float) -> dict:
    from distributed.comm import connect

    comm = await connect(address, timeout=timeout)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def probe_scheduler(address: str, timeout: float = SCHEDULER_TIMEOUT_S) -> dict:
    """The scheduler's identity, or TimeoutError/OSError/ValueError within about ``timeout`` seconds.

    distributed's ``connect`` bounds the TCP connect (retrying until ``timeout``) but then
    waits for the handshake without a bound, so a listener that accepts and never answers
    hangs ``Client()`` forever. Here the whole exchange gets one more second than the
    connect, so a refused or unroutable address still reports connect's own reason. Run on
    a thread of its own so that it works where an event loop is already running.
    """

    async def bounded():
        return await asyncio.wait_for(_identity(address, timeout), timeout + 1.0)

    with ThreadPoolExecutor(1, thread_name_prefix="vsopt-probe") as ex:
        try:
            info = ex.submit(asyncio.run, bounded()).result()
        except TimeoutError:
            raise TimeoutError(
                f"it accepted the connection but gave no answer within {timeout + 1.0:g} s "
                "(not a Dask scheduler, or a hung one)"
            ) from None
        except OSError as exc:
            cause = re.sub(r"^in <[^>]*>: ", "", str(exc.__cause__ or ""))  # drop distributed's object repr
            raise OSError(f"{exc} ({cause})" if cause else str(exc)) from None
    if not isinstance(info, dict) or info.get("type") != "Scheduler":
        raise ValueError(f"the server answered, but not as a Dask scheduler ({str(info)[:80]})")
    return info


class DaskCluster(Executor):
    """Cases as tasks on a Dask distributed cluster: a scheduler ADDRESS, or a given Client.

    Dask reruns a task whose worker died on another worker; when no worker is left for
    ``no_workers_s`` seconds the cases still outstanding are lost (they would wait forever).
    """

    name = "dask"

    def __init__(
        self,
        address: str | None = None,
        client=None,
        timeout: float = SCHEDULER_TIMEOUT_S,
        no_workers_s: float = NO_WORKERS_S,
    ):
        require_extra("dask")
        from distributed import Client

        self._own = client is None
        if client is None:
            probe_scheduler(address, timeout)
            client = Client(address, timeout=timeout)
        self.client = client
        self.no_workers_s = no_workers_s
        self.workers = max(1, self._count_workers())

    def _count_workers(self) -> int:
        return len(self.client.scheduler_info().get("workers", {}))

    def run(self, fn, payloads):
        from distributed import as_completed
        from distributed.scheduler import KilledWorker

        futures = {
            self.client.submit(fn, p, pure=False, key=f"vsopt-case-{p['id']}-{os.urandom(4).hex()}"): p
            for p in payloads
        }
        ac = as_completed(futures)
        no_workers_since, checked = None, time.monotonic()
        try:
            while not ac.is_empty():
                if not ac.has_ready():
                    time.sleep(DASK_POLL_S)
                    now = time.monotonic()
                    if now - checked >= WORKER_CHECK_S:
                        checked = now
                        try:
                            none_left = self._count_workers() == 0
                        except Exception:  # noqa: BLE001 - scheduler unreachable: its loss cancels the futures
                            none_left = False
                        no_workers_since = (no_workers_since or now) if none_left else None
                        if no_workers_since is not None and now - no_workers_since >= self.no_workers_s:
                            break
                    continue
                for fut in ac.next_batch(block=False):
                    p = futures[fut]
                    try:
                        out = fut.result()
                    except KilledWorker as exc:  # the scheduler saw every worker that ran it die: the case's own doing
                        out = crashed(p, f"{type(exc).__name__}: {exc}")
                    except Exception as exc:  # noqa: BLE001 - fn never raises: scheduler lost, comm closed, cancelled
                        out = lost(p, f"{type(exc).__name__}: {exc}".rstrip(": "))
                    futures.pop(fut)
                    yield p, out
            for p in futures.values():  # left after the workers vanished
                yield p, lost(p, f"no Dask worker connected to the scheduler for {self.no_workers_s:g} s")
        finally:
            if futures:  # not collected (workers gone, interrupted, abandoned): the cluster need not run them
                try:
                    self.client.cancel(list(futures))
                except Exception:  # noqa: BLE001 - the scheduler may be gone already
                    pass

    def close(self) -> None:
        if self._own:
            self.client.close()
