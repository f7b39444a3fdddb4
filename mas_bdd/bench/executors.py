"""Where the tasks run: one after another, on a local process pool, or on Dask.

Every executor runs each task through :func:`mas_bdd.bench.isolate.run_isolated` (a
fresh child process per run, limits enforced there), so the records agree apart from
the measured fields; they come back in the tasks' :attr:`~mas_bdd.bench.grid.Task.order`.

A run whose Dask worker is lost (Dask gives up after its ``allowed-failures``) is
submitted again, up to :data:`RETRIES` times, then recorded as an error naming the loss.

``with open_executor(kind, workers, scheduler) as run:`` sets the executor up (a pool, a
Dask client: failures are :class:`ExecutorError`) before anything runs; ``run(tasks,
limits, on_done)`` then gives the records, calling ``on_done(record)`` as each run ends
(for a progress display).
"""

from __future__ import annotations

import logging
import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import ExitStack, contextmanager
from typing import Any

from mas_bdd.bench.grid import EXECUTORS, Task
from mas_bdd.bench.isolate import Limits, base_record, run_isolated
from mas_bdd.bench.orphans import exit_with_parent

DASK_HINT = "install the dask extra: pip install 'mas_bdd[dask]'"
CONNECT_TIMEOUT = 10  # seconds to reach a Dask scheduler
RETRIES = 2  # resubmissions of a run whose Dask worker was lost (beyond Dask's own)

Record = dict[str, Any]
Done = Callable[[Record], None]
Run = Callable[[Sequence[Task], Limits, Done | None], list[Record]]


class ExecutorError(RuntimeError):
    """An executor that cannot start (Dask missing, scheduler unreachable)."""


def default_workers() -> int:
    return os.cpu_count() or 1


def _collect(tasks: Sequence[Task], finished: Iterator[tuple[Task, Record]],
             on_done: Done | None) -> list[Record]:
    """The records of ``finished`` (in any order) in the tasks' order."""
    from mas_bdd.bench.records import complete  # (loads the pipeline's step names)

    out = {}
    for task, record in finished:
        out[task.index] = record
        if on_done is not None:
            on_done(record)
    return [complete(out[t.index]) for t in sorted(tasks, key=lambda t: t.order)]


CAPPED = ("timeout", "out-of-memory")


def _sequential() -> Run:
    def run(tasks: Sequence[Task], limits: Limits, on_done: Done | None = None):
        return _collect(tasks, _one_by_one(tasks, limits), on_done)
    return run


def _one_by_one(tasks: Sequence[Task], limits: Limits) -> Iterator[tuple[Task, Record]]:
    """The tasks run in order; with ``limits.stop_at_cap`` a point (source, method,
    condition, η, γ) of a round that reached a cap is skipped with more agents."""
    capped: dict[tuple, int] = {}
    for t in tasks:
        key = (t.run, t.source, t.method, t.condition, t.eta, t.gamma)
        if limits.stop_at_cap and key in capped and t.agents > capped[key]:
            yield t, {**base_record(t), "status": "skipped", "step": None,
                      "message": f"not run: a cap stopped this point at {capped[key]} agents"}
            continue
        record = run_isolated(t, limits)
        if record["status"] in CAPPED:
            capped[key] = min(capped.get(key, t.agents), t.agents)
        yield t, record


def _pool(stack: ExitStack, workers: int) -> Run:
    # spawn: the parent may hold threads (a progress bar), which fork does not copy well
    pool = stack.enter_context(ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
        initializer=exit_with_parent, initargs=(os.getpid(),)))

    def finished(tasks: Sequence[Task], limits: Limits) -> Iterator[tuple[Task, Record]]:
        futures = {pool.submit(run_isolated, t, limits): t for t in tasks}
        try:
            for f in as_completed(futures):
                yield futures[f], f.result()
        finally:
            for f in futures:
                f.cancel()

    def run(tasks: Sequence[Task], limits: Limits, on_done: Done | None = None):
        return _collect(tasks, finished(tasks, limits), on_done)
    return run


def _dask(stack: ExitStack, workers: int, scheduler: str | None) -> Run:
    try:
        from dask.distributed import Client, LocalCluster
        from dask.distributed import as_completed as dask_completed
    except ImportError as e:
        raise ExecutorError(f"the dask executor needs dask.distributed ({e}); "
                            f"{DASK_HINT}") from None
    if scheduler:
        try:
            client = stack.enter_context(Client(scheduler, timeout=CONNECT_TIMEOUT))
        except (OSError, TimeoutError, ValueError) as e:
            raise ExecutorError(f"cannot connect to the Dask scheduler at {scheduler}: "
                                f"{e}") from None
    else:
        cluster = stack.enter_context(LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
            silence_logs=logging.ERROR))
        client = stack.enter_context(Client(cluster))

    def finished(tasks: Sequence[Task], limits: Limits) -> Iterator[tuple[Task, Record]]:
        futures = {client.submit(run_isolated, t, limits, pure=False): t for t in tasks}
        lost = dict.fromkeys((t.index for t in tasks), 0)
        queue = dask_completed(list(futures))
        try:
            for f in queue:
                task = futures.pop(f)
                try:
                    record = f.result()
                except Exception as e:  # run_isolated never fails: the worker was lost
                    lost[task.index] += 1
                    if lost[task.index] <= RETRIES:
                        again = client.submit(run_isolated, task, limits, pure=False)
                        futures[again] = task
                        queue.add(again)
                        continue
                    record = {**base_record(task), "status": "error", "step": None,
                              "message": f"the Dask worker running it was lost "
                              f"{lost[task.index]} times ({type(e).__name__}: {e})"[:500]}
                yield task, record
        finally:
            client.cancel([f for f in futures if not f.done()])

    def run(tasks: Sequence[Task], limits: Limits, on_done: Done | None = None):
        return _collect(tasks, finished(tasks, limits), on_done)
    return run


@contextmanager
def open_executor(kind: str = "process", workers: int | None = None,
                  scheduler: str | None = None) -> Iterator[Run]:
    """The executor ``kind`` ready to run tasks.  ``workers``: pool processes or
    LocalCluster workers (default: the CPU count); ``scheduler``: the address of a
    running Dask scheduler, whose workers then run the tasks."""
    if kind not in EXECUTORS:
        raise ExecutorError(f"unknown executor {kind!r}; known: {', '.join(EXECUTORS)}")
    if scheduler and kind != "dask":
        raise ExecutorError("--scheduler needs --executor dask")
    workers = workers or default_workers()
    with ExitStack() as stack:
        if kind == "sequential":
            yield _sequential()
        elif kind == "process":
            yield _pool(stack, workers)
        else:
            yield _dask(stack, workers, scheduler)


def run_tasks(tasks: Sequence[Task], limits: Limits, executor: str = "process",
              workers: int | None = None, scheduler: str | None = None,
              on_done: Done | None = None) -> list[Record]:
    """Run every task on a fresh ``executor``; the complete records in the tasks' order."""
    with open_executor(executor, workers, scheduler) as run:
        return run(tasks, limits, on_done)
