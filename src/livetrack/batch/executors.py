"""Where the tasks of an archive run execute: worker processes here, or a Ray cluster.

One job: run :func:`livetrack.batch.task.run_task` on every task and hand the
outputs back as they finish, retrying tasks whose worker died.  The driver
(:mod:`livetrack.batch.archive`) decides the work; only this part differs.

- :class:`LocalExecutor`: ``N`` worker processes of this machine
  (:class:`concurrent.futures.ProcessPoolExecutor`; a ``forkserver`` that has
  imported the pipeline once forks them, so a worker starts in milliseconds).  A killed
  worker breaks the pool; it is rebuilt and the unfinished tasks are submitted
  again (each at most ``retries`` more times).
- :class:`RayExecutor`: Ray tasks (Moritz et al., "Ray: A Distributed
  Framework for Emerging AI Applications", OSDI 2018) on a running cluster,
  one CPU each, retried by Ray itself when their worker process or node dies
  (``max_retries``).

Progress comes back through a queue (a :class:`multiprocessing.Queue` handed to
each worker when it starts, here; a :class:`ray.util.queue.Queue` actor on a
cluster).  This module implements no
other paper.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import queue as queue_module
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from livetrack.batch.plan import BatchSettings, Task, cpu_count
from livetrack.batch.task import TaskOutput, run_task, set_progress_queue
from livetrack.errors import ConfigError

#: extra tries of a task whose worker died
DEFAULT_RETRIES = 3
_POLL_S = 0.25

Progress = Callable[[str, int], None]


def _failed(task: Task, message: str, attempts: int) -> TaskOutput:
    return TaskOutput(task.key, task.input.name, task.segment.index, error=message,
                      attempts=attempts)


class LocalExecutor:
    """``workers`` processes on this machine.

    Parameters
    ----------
    workers : int, optional
        Processes (default: the cores this process may use).
    retries : int
        Extra tries of a task whose worker died.
    """

    name = "local"

    def __init__(self, workers: int | None = None, retries: int = DEFAULT_RETRIES) -> None:
        if workers is not None and workers < 1:
            raise ConfigError(f"--workers {workers}: must be >= 1")
        self.workers = workers or cpu_count()
        self.retries = retries
        self.restarts = 0
        self._broken = False

    def describe(self) -> str:
        """One line for the log."""
        return f"{self.workers} local worker process{'es' if self.workers > 1 else ''}"

    def run(self, tasks: Sequence[Task], settings: BatchSettings,
            progress: Progress | None = None) -> Iterator[TaskOutput]:
        """Run ``tasks``; yield each output as it finishes (any order)."""
        # workers ended at once on Ctrl-C / SIGTERM leave the pool's semaphores registered
        # with multiprocessing's resource tracker, which would warn about them at exit (a
        # process started after this sees the setting; the user's own setting wins)
        os.environ.setdefault("PYTHONWARNINGS", "ignore:resource_tracker:UserWarning")
        ctx = mp.get_context("forkserver")
        # the fork server imports the pipeline once; every worker is a fork of it
        ctx.set_forkserver_preload(["livetrack.batch.task", "livetrack.apps.run"])
        q = ctx.Queue()
        try:
            attempts = {t.key: 0 for t in tasks}
            todo = list(tasks)
            while todo:
                with cf.ProcessPoolExecutor(self.workers, mp_context=ctx,
                                            initializer=set_progress_queue,
                                            initargs=(q,)) as pool:
                    futures = {}
                    for t in todo:
                        attempts[t.key] += 1
                        futures[pool.submit(run_task, t, settings)] = t
                    todo = []
                    pending = set(futures)
                    try:
                        yield from self._collect(futures, pending, attempts, todo, q, progress)
                    except BaseException:  # Ctrl-C, SIGTERM: stop the workers now
                        _terminate(pool)
                        raise
                    if self._broken:
                        self.restarts += 1
                _drain(q, progress)
            _drain(q, progress)
        finally:
            q.close()
            q.cancel_join_thread()  # a worker killed mid-put must not hang the driver

    def _collect(self, futures: dict, pending: set, attempts: dict[str, int], todo: list,
                 q: Any, progress: Progress | None) -> Iterator[TaskOutput]:
        """Yield the outputs of ``futures``; tasks of a broken pool go back to ``todo``."""
        self._broken = False
        while pending:
            done, pending = cf.wait(pending, _POLL_S, cf.FIRST_COMPLETED)
            _drain(q, progress)
            for fut in done:
                task = futures[fut]
                try:
                    out = fut.result()
                except cf.process.BrokenProcessPool:
                    self._broken = True
                    if attempts[task.key] <= self.retries:
                        todo.append(task)
                    else:
                        yield _failed(task, f"{task.input.source}: its worker died "
                                      f"{attempts[task.key]} times", attempts[task.key])
                    continue
                except Exception as exc:  # noqa: BLE001 - a bug in one file's task
                    out = _failed(task, f"{task.input.source}: {type(exc).__name__}: "
                                  f"{exc}", attempts[task.key])
                out.attempts = attempts[task.key]
                yield out

    def close(self) -> None:
        """Nothing to release (the pool ends with each run)."""


def _terminate(pool: cf.ProcessPoolExecutor) -> None:
    """End the workers at once (no waiting for their tasks) and cancel what has not started."""
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        proc.kill()
    pool.shutdown(wait=False, cancel_futures=True)


def _drain(q: Any, progress: Progress | None) -> None:
    while True:
        try:
            key, n = q.get_nowait()
        except (queue_module.Empty, EOFError, OSError):
            return
        except Exception as exc:  # noqa: BLE001 - ray.util.queue.Empty is not queue.Empty
            if type(exc).__name__ == "Empty":
                return
            raise
        if progress is not None:
            progress(key, n)


class RayExecutor:
    """Ray tasks on the cluster at ``address``.

    Parameters
    ----------
    address : str
        ``HOST:PORT`` of the cluster's head, as ``ray start --head`` prints it,
        or ``"auto"`` (the ``RAY_ADDRESS`` environment variable or a cluster on
        this machine).
    workers : int, optional
        Tasks in flight at once (default: the cluster's CPUs).
    retries : int
        Tries Ray makes again when a task's worker process or node dies.

    Raises
    ------
    ConfigError
        When Ray is not installed or no cluster answers at ``address``.
    """

    name = "ray"

    def __init__(self, address: str, workers: int | None = None,
                 retries: int = DEFAULT_RETRIES) -> None:
        if workers is not None and workers < 1:
            raise ConfigError(f"--workers {workers}: must be >= 1")
        from livetrack.cluster import connect

        ray = connect(address)
        self.ray = ray
        self.address = address
        self.retries = retries
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.workers = workers or max(1, cpus)
        self.nodes = [n for n in ray.nodes() if n.get("Alive")]

    def describe(self) -> str:
        """One line for the log."""
        return (f"Ray cluster {self.address}: {len(self.nodes)} node(s), "
                f"{self.workers} task(s) at once")

    def run(self, tasks: Sequence[Task], settings: BatchSettings,
            progress: Progress | None = None) -> Iterator[TaskOutput]:
        """Run ``tasks`` as Ray tasks; yield each output as it finishes (any order)."""
        ray = self.ray
        from ray.util.queue import Queue

        remote = ray.remote(num_cpus=1, max_retries=self.retries, retry_exceptions=False)(run_task)
        q = Queue(maxsize=10_000)
        settings_ref = ray.put(settings)
        todo = list(tasks)
        in_flight: dict[Any, Task] = {}
        try:
            while todo or in_flight:
                while todo and len(in_flight) < self.workers:
                    t = todo.pop(0)
                    in_flight[remote.remote(t, settings_ref, q)] = t
                done, _ = ray.wait(list(in_flight), num_returns=1, timeout=_POLL_S)
                _drain(q, progress)
                for ref in done:
                    task = in_flight.pop(ref)
                    try:
                        out = ray.get(ref)
                    except Exception as exc:  # noqa: BLE001 - retries spent, or a bug
                        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                        out = _failed(task, f"{task.input.source}: {type(exc).__name__}: "
                                      f"{reason}", self.retries + 1)
                    yield out
            _drain(q, progress)
        finally:
            for ref in in_flight:
                ray.cancel(ref, force=True)
            q.shutdown()

    def close(self) -> None:
        """Disconnect from the cluster (the cluster keeps running)."""
        self.ray.shutdown()


def make_executor(ray_address: str | None, workers: int | None) -> LocalExecutor | RayExecutor:
    """:class:`RayExecutor` when an address is given, else :class:`LocalExecutor`."""
    if ray_address:
        return RayExecutor(ray_address, workers)
    return LocalExecutor(workers)
