"""Where jobs run: in this process, on a local process pool, or as Ray tasks; one interface for all.

Every executor (:class:`Executor`) calls ``fn(job, report, stop)`` once per
job, where ``report(episode, total)`` tells the driver how far the job is and
``stop()`` says whether the driver asked every job to end at its next chunk.
The driver gets ``on_progress(i, episode, total)`` and, exactly once per job
that started, ``on_done(i, result, error)`` (``error`` a string when the job
raised, or its worker died :data:`RETRIES` + 1 times; a job whose worker died
is run again first), and polls ``should_stop`` a few times a second. ``fn``
must be a module-level function, so that a process pool or Ray can ship it
by reference.

An executor is also a context manager: inside ``with``, its workers (a pool's
processes, a Ray session) are started on first use and kept for every
``run`` until the block ends; ``run`` outside a ``with`` starts and ends them
itself. :func:`make` is the one place ``--executor``, ``--workers`` and
``--address`` are turned into an executor.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import socket
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

from pathplan_cli.errors import PathplanError

Report = Callable[[int, int], None]
JobFn = Callable[[Any, Report, Callable[[], bool]], Any]
OnProgress = Callable[[int, int, int], None]
OnDone = Callable[[int, Any, "str | None"], None]
POLL = 0.25
"""Seconds between the driver's looks at progress and at its stop request."""
RETRIES = 2
"""Times a job whose worker process died is run again before it is reported as failed."""
CHOICES = ("local", "inprocess", "pool", "ray")
"""``--executor``'s values; ``local``: this machine, ``inprocess`` for one worker, else ``pool``."""


class Executor(Protocol):
    """What ``sweep``, ``tune`` and ``reproduce`` need of an executor."""

    name: str
    workers: int | None
    """Jobs at a time (``None``: as many as a Ray cluster has CPUs)."""

    def __enter__(self) -> Executor: ...

    def __exit__(self, *exc: object) -> None: ...

    def run(
        self, fn: JobFn, jobs: list, on_progress: OnProgress, on_done: OnDone, should_stop: Callable[[], bool] = ...
    ) -> None: ...


def _quiet_sigint() -> None:
    """Workers leave Ctrl-C to the driver, which stops them at their next chunk."""
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread (some Ray workers): nothing to do
        pass


def _never() -> bool:
    return False


def _error(exc: BaseException) -> str:
    """A job's error as ``on_done`` gets it: a PathplanError's message as it is, else with its type."""
    return str(exc) if isinstance(exc, PathplanError) else f"{type(exc).__name__}: {exc}"


def _check_workers(workers: int | None) -> None:
    if workers is not None and workers < 1:
        raise PathplanError(f"--workers: must be at least 1, got {workers}")


class _Session:
    """Re-entrant ``with``: :meth:`_close` runs when the outermost block ends."""

    _depth = 0

    def __enter__(self):
        self._depth += 1
        return self

    def __exit__(self, *exc: object) -> None:
        self._depth -= 1
        if self._depth == 0:
            self._close()

    def _close(self) -> None:
        pass


class InProcess(_Session):
    """One job after another in this process (``--workers 1``)."""

    name = "inprocess"
    workers = 1

    def run(self, fn: JobFn, jobs: list, on_progress: OnProgress, on_done: OnDone, should_stop=_never) -> None:
        for i, job in enumerate(jobs):
            if should_stop():
                return
            try:
                result = fn(job, lambda ep, total, i=i: on_progress(i, ep, total), should_stop)
            except Exception as exc:  # as a pool reports it: this job failed, the others go on
                on_done(i, None, _error(exc))
                continue
            on_done(i, result, None)


# ---------------------------------------------------------------- process pool
_channel: tuple[Any, Any] | None = None  # (progress queue, stop event) in a pool worker


ORPHAN_POLL = 0.5
"""Seconds between a pool worker's looks at whether its parent is still alive."""


def _watch_parent(parent: int) -> None:
    """End this process once ``parent`` is gone (a killed driver), instead of waiting on its pipe for ever."""
    while os.getppid() == parent:
        time.sleep(ORPHAN_POLL)
    os._exit(1)  # a run in progress resumes from its checkpoint, as after kill -9


def _init_worker(progress: Any, stop: Any, parent: int) -> None:
    global _channel
    _quiet_sigint()
    threading.Thread(target=_watch_parent, args=(parent,), name="pathplan-orphan-watch", daemon=True).start()
    _channel = (progress, stop)


def _pool_task(fn: JobFn, i: int, job: Any) -> Any:
    progress, stop = _channel  # type: ignore[misc]
    return fn(job, lambda ep, total: progress.put((i, ep, total)), stop.is_set)


def _drain(q: Any, on_progress: OnProgress) -> None:
    while not q.empty():
        on_progress(*q.get())


class LocalPool(_Session):
    """A pool of ``workers`` processes on this machine (fresh interpreters: spawn), kept for a ``with`` block.

    A worker that dies (killed, out of memory) breaks the whole pool: every job
    it held is then run again on a fresh pool, up to :data:`RETRIES` times."""

    name = "pool"

    def __init__(self, workers: int | None = None) -> None:
        _check_workers(workers)
        self.workers = workers or os.cpu_count() or 1
        self._pool: ProcessPoolExecutor | None = None

    def _open(self, n: int) -> tuple[ProcessPoolExecutor, Any, Any]:
        if self._pool is None:
            ctx = mp.get_context("spawn")
            # a SimpleQueue's put is written before the job returns: a job's progress is read before its result
            self._progress, self._stop = ctx.SimpleQueue(), ctx.Event()
            init = (self._progress, self._stop, os.getpid())
            self._pool = ProcessPoolExecutor(n, mp_context=ctx, initializer=_init_worker, initargs=init)
        self._stop.clear()  # a kept pool: the last run's stop request is over
        return self._pool, self._progress, self._stop

    def _close(self) -> None:
        if self._pool is not None:
            self._stop.set()
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def run(self, fn: JobFn, jobs: list, on_progress: OnProgress, on_done: OnDone, should_stop=_never) -> None:
        tries = [0] * len(jobs)
        left = list(range(len(jobs)))
        with self:
            while left:
                left = self._round(fn, jobs, left, tries, on_progress, on_done, should_stop)

    def _round(self, fn, jobs, left, tries, on_progress, on_done, should_stop) -> list[int]:
        """Run the jobs ``left``; returns those to run again because their pool broke."""
        pool, progress, stop = self._open(self.workers if self._depth > 1 else min(self.workers, len(left)))
        pending = {pool.submit(_pool_task, fn, i, jobs[i]): i for i in left}
        again: list[int] = []
        broken = False
        try:
            while pending:
                done, _ = wait(pending, timeout=POLL, return_when=FIRST_COMPLETED)
                _drain(progress, on_progress)
                for f in done:
                    i = pending.pop(f)
                    if f.cancelled():
                        continue
                    exc = f.exception()
                    broken = broken or isinstance(exc, BrokenProcessPool)
                    if isinstance(exc, BrokenProcessPool) and tries[i] < RETRIES and not stop.is_set():
                        tries[i] += 1
                        again.append(i)
                    elif exc is not None:
                        died = f"its worker process died ({tries[i] + 1} attempts); " if tries[i] else ""
                        on_done(i, None, died + _error(exc))
                    else:
                        on_done(i, f.result(), None)
                if should_stop() and not stop.is_set():
                    stop.set()
                    for f in list(pending):
                        if f.cancel():  # not started: nothing to keep
                            pending.pop(f)
        finally:
            stop.set()  # a second Ctrl-C or an error here: the workers still stop at their next chunk
            _drain(progress, on_progress)
        if broken:
            self._close()  # the next round, or the next run, starts a fresh pool
        return sorted(again)


# ------------------------------------------------------------------------ Ray
def ray_available() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


class _Board:
    """A Ray actor between the driver and the tasks: progress in, the stop request out."""

    def __init__(self) -> None:
        self.updates: list[tuple[int, int, int]] = []
        self.stopped = False

    def report(self, i: int, episode: int, total: int) -> bool:
        self.updates.append((i, episode, total))
        return self.stopped

    def stop(self) -> None:
        self.stopped = True

    def is_stopped(self) -> bool:
        return self.stopped

    def drain(self) -> list[tuple[int, int, int]]:
        out, self.updates = self.updates, []
        return out


def _ray_task(fn: JobFn, i: int, job: Any, board: Any) -> Any:
    import ray

    _quiet_sigint()
    stopped = [ray.get(board.is_stopped.remote())]  # a task started after Ctrl-C runs no chunk

    def report(ep: int, total: int) -> None:  # one round trip per chunk: progress in, stop flag out
        stopped[0] = ray.get(board.report.remote(i, ep, total))

    return fn(job, report, lambda: stopped[0])


CONNECT_SECONDS = 3.0
"""How long ``--address`` may take to accept a TCP connection."""
START_CLUSTER = (
    "start a cluster with `ray start --head` on its head node (it prints the address to give), "
    "or leave out --address to run on a local Ray"
)


def _check_reachable(address: str) -> None:
    """PathplanError naming ``address`` unless something accepts a TCP connection there (Ray's GCS port):
    Ray itself retries an unreachable address for tens of seconds, logging all the while."""
    hostport = address.removeprefix("ray://")
    if hostport == "auto":
        return
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise PathplanError(f"--address {address}: expected HOST:PORT of a Ray cluster's head, e.g. 10.0.0.5:6379")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_SECONDS).close()
    except OSError as err:
        why = f"no answer within {CONNECT_SECONDS:g} s" if isinstance(err, TimeoutError) else err.strerror or str(err)
        raise PathplanError(f"--address {address}: no Ray cluster answers there ({why}); {START_CLUSTER}") from None


class RayExecutor(_Session):
    """Each job a Ray task: on a local Ray started here (``workers`` CPUs) or on the cluster at ``address``.

    The Ray session is this executor's: joined or started on first use, ended
    when its ``with`` block (or a ``run`` outside one) ends, unless Ray was
    running before. At most ``workers`` tasks are in flight (default: the cores
    here, or the cluster's CPUs): Ray lends a task's CPU to another while it
    waits in ``ray.get``, which each task does once per chunk, so the driver
    keeps the count. A task whose worker died is run again by Ray, up to
    :data:`RETRIES` times. The tasks write their run directories at the paths
    they are given, so on a cluster of several nodes ``--out`` must be storage
    every node mounts at the same path (docs/sweep.md); the driver checks that
    it sees each result.
    """

    name = "ray"

    def __init__(self, workers: int | None = None, address: str | None = None) -> None:
        if not ray_available():
            raise PathplanError("Ray is not installed: pip install 'pathplan[ray]'")
        _check_workers(workers)
        self.address = address
        self.workers = workers or (None if address else os.cpu_count() or 1)
        self._started = False
        if address is not None:
            _check_reachable(address)

    def _open(self) -> Any:
        import ray

        if not ray.is_initialized():
            # "local": a Ray of its own, even where RAY_ADDRESS or a `ray start` on this machine would be joined
            kw: dict[str, Any] = {"address": self.address or "local"}
            if not self.address:
                kw["num_cpus"] = self.workers
            try:
                ray.init(**kw, include_dashboard=False, log_to_driver=False, configure_logging=False)
            except (ConnectionError, RuntimeError, ValueError) as err:
                where = f"the Ray cluster at --address {self.address}" if self.address else "a local Ray"
                raise PathplanError(f"cannot start or join {where}: {err}; {START_CLUSTER}") from None
            self._started = True
        return ray

    def _close(self) -> None:
        if self._started:
            import ray

            ray.shutdown()
            self._started = False

    def run(self, fn: JobFn, jobs: list, on_progress: OnProgress, on_done: OnDone, should_stop=_never) -> None:
        if not jobs:
            return
        with self:
            ray = self._open()
            limit = self.workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
            board = ray.remote(_Board).remote()
            task = ray.remote(num_cpus=1, max_retries=RETRIES)(_ray_task)
            waiting, refs, stopping = list(enumerate(jobs)), {}, False
            try:
                while refs or (waiting and not stopping):
                    while waiting and not stopping and len(refs) < limit:
                        i, job = waiting.pop(0)
                        refs[task.remote(fn, i, job, board)] = i
                    done, _ = ray.wait(list(refs), num_returns=1, timeout=POLL)
                    for u in ray.get(board.drain.remote()):
                        on_progress(*u)
                    for ref in done:
                        i = refs.pop(ref)
                        try:
                            result = ray.get(ref)
                        except ray.exceptions.RayError as exc:
                            on_done(i, None, _error(exc))
                        else:
                            on_done(i, result, None)
                    if should_stop() and not stopping:
                        stopping = True  # the tasks in flight stop at their next chunk; no new ones start
                        ray.get(board.stop.remote())
            finally:
                if refs:
                    board.stop.remote()


def make(name: str = "local", workers: int | None = None, address: str | None = None) -> Executor:
    """The executor ``--executor name --workers workers --address address`` asks for; exit-2 errors name the flag."""
    if name not in CHOICES:
        raise PathplanError(f"--executor {name}: unknown executor; choose one of {', '.join(CHOICES)}")
    _check_workers(workers)
    if address is not None and name != "ray":
        raise PathplanError("--address needs --executor ray")
    if name == "ray":
        return RayExecutor(workers, address)
    if name == "inprocess" and workers not in (None, 1):
        raise PathplanError(f"--workers {workers}: --executor inprocess runs one job at a time; use pool")
    if name == "inprocess" or (name == "local" and workers == 1):
        return InProcess()
    return LocalPool(workers)
