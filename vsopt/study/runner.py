"""Run a study: skip what the store already holds, run the rest, record each case as it finishes."""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable
from contextlib import closing
from dataclasses import dataclass
from pathlib import Path

from .cases import LoadedStudy
from .executors import LOST, Executor
from .store import Store
from .worker import run_case

#: progress(done, total, failed) after every finished case
Progress = Callable[[int, int, int], None]


@dataclass(frozen=True)
class StudyRun:
    """What one run of a study did, and the store's content for the study's cases."""

    study: LoadedStudy
    out_dir: Path
    session: str
    ran: int  # cases run in this session
    skipped: int  # finished earlier (ok, infeasible, or failed without --retry-failed)
    rows: list  # stored rows of the study's current cases, in case order
    stale: list  # stored ids that no longer belong to the study
    seconds: float
    executor: str
    workers: int
    lost: tuple = ()  # (id, reason) of cases lost to the infrastructure this run: not stored, rerun on resume

    @property
    def failed(self) -> list:
        return [r for r in self.rows if r["status"] == "failed"]

    @property
    def infeasible(self) -> list:
        """Cases whose limits no design meets (a result, confirmed by the case's starts; not a failure)."""
        return [r for r in self.rows if r["status"] == "infeasible"]

    @property
    def complete(self) -> bool:
        return len(self.rows) == len(self.study.cases)

    @property
    def success(self) -> bool:
        return self.complete and not self.failed


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C during a study: the cases finished so far are stored, the workers stopped; a rerun resumes."""

    def __init__(self, stored: int, remaining: int, store: Path):
        self.stored, self.remaining = stored, remaining
        super().__init__(
            f"{stored} of the {stored + remaining} cases of this run were stored in {store}; "
            f"a rerun resumes with the other {remaining}"
        )


def run_study(
    ls: LoadedStudy,
    executor: Executor,
    out_dir: str | Path,
    retry_failed: bool = False,
    progress: Progress | None = None,
) -> StudyRun:
    out_dir = Path(out_dir)
    session = uuid.uuid4().hex[:12]
    t0 = time.perf_counter()
    with Store(out_dir / "study.sqlite") as store:
        stored = store.statuses()
        todo, skipped = [], 0
        for case in ls.cases:
            st = stored.get(case.id)
            if st in ("ok", "infeasible") or (st == "failed" and not retry_failed):
                skipped += 1
            elif case.error is not None:  # invalid config: fails without a worker
                store.record(
                    case.id,
                    ls.name,
                    case.mode,
                    case.overrides,
                    {"status": "failed", "error": f"invalid case config: {case.error}"},
                    session,
                )
            else:
                todo.append(case)
        payloads = [{"id": c.id, "mode": c.mode, "text": c.text, "baseline": ls.study.baseline} for c in todo]
        by_id = {c.id: c for c in todo}
        done = failed = 0
        lost = []
        if progress:
            progress(0, len(payloads), 0)
        try:
            # closing(): however the loop ends (Ctrl-C, a store error), the executor stops its workers at once
            with closing(executor.run(run_case, payloads)) as outcomes:
                for payload, outcome in outcomes:
                    case = by_id[payload["id"]]
                    if outcome["status"] == LOST:
                        lost.append((case.id, outcome["error"]))
                        continue
                    store.record(case.id, ls.name, case.mode, case.overrides, outcome, session)
                    done += 1
                    failed += outcome["status"] == "failed"
                    if progress:
                        progress(done, len(payloads), failed)
        except KeyboardInterrupt:
            raise StudyInterrupted(done, len(payloads) - done, store.path) from None
        rows = {r["id"]: r for r in store.rows()}
    ids = [c.id for c in ls.cases]
    stale = sorted(set(rows) - set(ids))
    return StudyRun(
        study=ls,
        out_dir=out_dir,
        session=session,
        ran=len(payloads),
        skipped=skipped,
        rows=[rows[i] for i in ids if i in rows],
        stale=stale,
        seconds=time.perf_counter() - t0,
        executor=executor.name,
        workers=executor.workers,
        lost=tuple(lost),
    )
