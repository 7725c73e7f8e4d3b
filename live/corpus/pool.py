"""Where a batch's tasks run: here (``--jobs 1``), in a pool of processes on
this machine (``--jobs N``), or on a Dask cluster (``--dask ADDRESS``). Each
runner calls ``emit(record)`` in this process as each task finishes, in the
order they finish.

A task is handed out only when a worker is near free (a window of a few per
worker), so a corpus of any size costs a few tasks of memory. The largest
inputs go first (``largest_first``): a long file handed out last would leave
the other workers idle while it runs. The workers are forked once for the
batch from a parent that has read the batch's config and rig and frozen its
heap (live.corpus.heap); each writes its own outputs and sends back only the
file's manifest record, so the parent does nothing but the manifest and the
progress bar (about 1 ms of CPU a file). A worker that
dies (killed, out of memory) breaks the pool: the tasks it held run again one
by one, and the one that kills its worker alone is failed.
On a cluster, Dask itself runs a dead worker's tasks elsewhere.

On an interrupt the tasks not started are dropped and the running ones finish
(each a second or so) and are emitted; a second interrupt stops them at once
(their temporary files are removed as they stop).
"""
from __future__ import annotations

import collections
import contextlib
import multiprocessing
import os
import signal
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from itertools import islice
from typing import Any, NoReturn

from live.corpus.atomic import abandon
from live.corpus.heap import frozen
from live.corpus.job import Task, prepare, record, render_file
from live.corpus.manifest import FAILED, Record
from live.errors import LiveMotionError, UsageError

Emit = Callable[[Record], None]
Runner = Callable[[Sequence[Task], Emit], None]
PER_WORKER = 2           # tasks in flight per worker
CLUSTER_EXTRA = "pip install 'live-motion[cluster]'"


class ClusterError(LiveMotionError, OSError):
    """The Dask scheduler cannot be reached."""


def _end_now(signum: int, frame: object) -> NoReturn:
    abandon()
    os._exit(128 + signum)     # not SystemExit: the pool's worker loop would catch it and go on


def _worker_start() -> None:
    """In each pool worker: the terminal's Ctrl-C is the batch's to handle, and
    a SIGTERM ends the worker at once, its temporary file removed."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _end_now)


def largest_first(tasks: Sequence[Task]) -> list[Task]:
    """``tasks`` by their input's size, the largest first (a file's render time
    grows with its length; a missing file counts as empty)."""
    def size(task: Task) -> int:
        try:
            return os.stat(task.input).st_size
        except OSError:
            return 0
    return sorted(tasks, key=size, reverse=True)


def _prepare(tasks: Sequence[Task]) -> None:
    for settings in {task.settings for task in tasks}:
        prepare(settings)


def run_here(tasks: Sequence[Task], emit: Emit) -> None:
    _prepare(tasks)
    with frozen():
        for task in tasks:
            emit(render_file(task))


def run_pool(tasks: Sequence[Task], emit: Emit, jobs: int) -> None:
    """``tasks`` over ``jobs`` worker processes, forked from this one once it is
    prepared. When a worker dies, the tasks the pool held are suspects: each
    runs again alone, and one that kills its worker alone is failed; the others
    go on as usual."""
    _prepare(tasks)
    with frozen():
        _run_pool(collections.deque(largest_first(tasks)), emit, jobs)


def _run_pool(queue: collections.deque[Task], emit: Emit, jobs: int) -> None:
    while queue:
        suspects = _in_pool(jobs, queue, emit)
        for task in suspects:
            if _in_pool(1, collections.deque([task]), emit):
                emit(record(task, FAILED, time.perf_counter(),
                            "the worker process died while rendering it (out of memory?)"))


def _in_pool(jobs: int, queue: collections.deque[Task], emit: Emit) -> list[Task]:
    """Run the queue through a new pool of ``jobs``; the tasks it held when it
    broke, if it did (the queue then holds those it had not taken)."""
    others = set(multiprocessing.active_children())      # the caller's, not the pool's
    with ProcessPoolExecutor(jobs, initializer=_worker_start) as pool:
        running: dict[Future[Record], Task] = {}
        try:
            return _drain(pool, queue, running, emit, jobs * PER_WORKER)
        except KeyboardInterrupt:
            _finish_running(running, emit, others)
            raise


def _drain(pool: ProcessPoolExecutor, queue: collections.deque[Task],
           running: dict[Future[Record], Task], emit: Emit, window: int) -> list[Task]:
    """Run the queue through ``pool``; the tasks it held when it broke, if it did."""
    while queue or running:
        while queue and len(running) < window:
            task = queue.popleft()
            try:
                running[pool.submit(render_file, task)] = task
            except BrokenProcessPool:      # it broke since the last wait
                return [task, *running.values()]
        done, _ = wait(running, return_when=FIRST_COMPLETED)
        lost = []
        for future in done:
            task = running.pop(future)
            try:
                emit(future.result())
            except BrokenProcessPool:
                lost.append(task)
        if lost:
            return lost + list(running.values())
    return []


def _finish_running(running: dict[Future[Record], Task], emit: Emit,
                    others: set[multiprocessing.process.BaseProcess]) -> None:
    """After an interrupt: drop the tasks not started, emit those that finish;
    at a second interrupt, stop the pool's workers (the children not in ``others``)."""
    for future in running:
        future.cancel()
    try:
        for future in running:
            if not future.cancelled():
                with contextlib.suppress(BrokenProcessPool):
                    emit(future.result())
    except KeyboardInterrupt:
        for child in set(multiprocessing.active_children()) - others:
            child.terminate()


# --- Dask -------------------------------------------------------------------

def require_dask() -> None:
    """A one-line UsageError if dask.distributed is not installed."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise UsageError(f"--dask needs dask.distributed, in the extra [cluster]: {CLUSTER_EXTRA}") \
            from None


def connect(address: str) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address``."""
    require_dask()
    from distributed import Client
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as err:
        cause = " ".join(str(err).split()) or type(err).__name__
        raise ClusterError(f"--dask {address}: cannot reach the scheduler ({cause})") from None


def run_dask(tasks: Sequence[Task], emit: Emit, client: Any) -> None:
    """``tasks`` on the cluster of ``client``, a few per worker thread in flight."""
    from distributed import as_completed
    batch = uuid.uuid4().hex[:8]
    threads = max(1, sum(client.nthreads().values()))
    pending: Iterator[tuple[int, Task]] = enumerate(largest_first(tasks))
    futures: dict[Any, Task] = {}
    finished = as_completed()

    def submit(index: int, task: Task) -> None:
        future = client.submit(render_file, task, key=f"live-motion-{batch}-{index}", pure=False)
        futures[future] = task
        finished.add(future)

    for index, task in islice(pending, threads * PER_WORKER):
        submit(index, task)
    try:
        for future in finished:
            task = futures.pop(future)
            try:
                emit(future.result())
            except Exception as err:   # the cluster gave up on it (a task that kills its workers)
                emit(record(task, FAILED, time.perf_counter(),
                            f"the cluster lost it: {type(err).__name__}: {err}"))
            future.release()
            following = next(pending, None)
            if following is not None:
                submit(*following)
    except KeyboardInterrupt:
        client.cancel(list(futures))
        raise


def runner_for(jobs: int, client: Any = None) -> Runner:
    """The runner of a batch: on the cluster of ``client``, else over ``jobs`` processes."""
    if client is not None:
        return lambda tasks, emit: run_dask(tasks, emit, client)
    if jobs <= 1:
        return run_here
    return lambda tasks, emit: run_pool(tasks, emit, jobs)

