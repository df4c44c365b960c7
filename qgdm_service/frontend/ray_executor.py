"""Running a front end's tasks on a Ray cluster: a pool of actors, one :class:`Worker` each.

Each actor is one worker process (libsumo holds one simulation per process, so one actor plays
one task at a time) that opens its decision client once: in-process, or through the Zenoh
service the resolved options name (``--connect`` to a router every node can reach). Tasks go
to idle actors; results come back to the driver as they finish, and the driver
(:func:`qgdm_service.frontend.driver.run_tasks`) is the only writer of the store. A worker
process that dies is restarted by Ray and its task played again (``max_restarts``,
``max_task_retries``); a task's rows depend on (task, settings) only, so the retried task gives
the rows the first attempt would have.

Ray is imported when an executor opens, never with this module's callers: without it the
error says how to install it.
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from types import TracebackType
from typing import Any

from qgdm_service.frontend.executor import (
    Group,
    Job,
    Task,
    TaskError,
    TaskResult,
    Worker,
    describe,
    lockstep_groups,
)
from qgdm_service.frontend.executor_options import RAY_HINT, ExecutorError

MAX_RESTARTS = 3
"""Times Ray restarts a worker process that died (a kill, a node lost) before the run fails."""
MAX_TASK_RETRIES = 3
"""Times Ray plays again a task whose worker process died while playing it."""
IN_FLIGHT = 2
"""Tasks queued on each actor: the next one starts while the driver stores the last one."""
DROP_TIMEOUT = 5.0
"""s: how long the tasks left queued by a failed run get to report their end."""
PROBE_TIMEOUT = 5.0
"""s: how long a HOST:PORT cluster address gets to accept a connection."""


class TaskActor:
    """What a Ray actor holds: one :class:`Worker` (its decision client, its player).

    A worker that cannot start is kept and raised by every task, as the local pool does: an
    actor whose creation fails would be reported as dead, not as the reason.
    """

    def __init__(self, job: Job) -> None:
        try:
            self.worker: Worker | TaskError = Worker(job)
        except TaskError as exc:
            self.worker = exc

    def play(self, group: Group) -> list[tuple[Task, TaskResult]]:
        """The result of each task of ``group`` (TaskError if it fails)."""
        if isinstance(self.worker, TaskError):
            raise self.worker
        return self.worker(group)

    def pid(self) -> int:
        """The actor's process id (tests kill it)."""
        return os.getpid()


class RayExecutor:
    """Executor on Ray: ``address`` None starts a local instance sized to this machine (shut
    down at exit); ``auto`` or HOST:PORT joins a running cluster (left running).

    ``workers``: actors (None: one per CPU of the cluster). Use it as a context manager.
    """

    def __init__(
        self,
        address: str | None = None,
        workers: int | None = None,
        notice: Callable[[str], None] | None = None,
    ) -> None:
        if workers is not None and workers < 1:
            raise ValueError(f"--workers must be >= 1, got {workers}")
        self.address = address
        self.workers = workers or 0
        self._notice = notice or (lambda _line: None)
        self._ray: Any = None

    def __enter__(self) -> RayExecutor:
        try:
            import ray
        except ModuleNotFoundError:
            raise ExecutorError(f"--executor ray needs Ray: {RAY_HINT}") from None
        quiet = {"include_dashboard": False, "log_to_driver": False}
        if self.address is None:
            try:
                context = ray.init(
                    address="local", num_cpus=os.cpu_count(), logging_level=logging.WARNING, **quiet
                )
            except Exception as exc:  # Ray raises bare Exception when its node fails to start
                raise ExecutorError(
                    f"cannot start a local Ray instance: {exc} (on a busy machine, try again, or"
                    " start one with `ray start --head` and pass --ray-address auto)"
                ) from None
        else:
            _probe(self.address)
            try:
                context = ray.init(address=self.address, logging_level=logging.WARNING, **quiet)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise ExecutorError(
                    f"cannot join the Ray cluster at {self.address}: {exc}"
                ) from None
        self._ray = ray
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.workers = self.workers or cpus
        where = "a local Ray instance" if self.address is None else "the Ray cluster"
        self._notice(
            f"running on {where} at {context.address_info['address']}"
            f" ({cpus} CPUs, {self.workers} workers)"
        )
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        if self._ray is not None:
            self._ray.shutdown()
            self._ray = None

    def run(self, job: Job, tasks: Sequence[Task]) -> Iterator[tuple[Task, TaskResult]]:
        """Each task's result as it finishes (a group's together); the actors are stopped when
        the iteration ends."""
        ray = self._ray
        if ray is None:
            raise RuntimeError("RayExecutor.run needs the executor open: use it in a with block")
        if not tasks:
            return
        actor_class = ray.remote(
            num_cpus=1, max_restarts=MAX_RESTARTS, max_task_retries=MAX_TASK_RETRIES
        )(TaskActor)
        groups = lockstep_groups(tasks, job.lockstep)
        actors = [actor_class.remote(job) for _ in range(min(self.workers, len(groups)))]
        todo = deque(groups)
        running: dict[Any, tuple[Any, Group]] = {}

        def submit(actor: Any) -> None:
            group = todo.popleft()
            running[actor.play.remote(group)] = (actor, group)

        try:
            for _ in range(IN_FLIGHT):
                for actor in actors:
                    if todo:
                        submit(actor)
            while running:
                (ready,), _ = ray.wait(list(running), num_returns=1)
                actor, group = running.pop(ready)
                played = _result(ray, ready, group)
                if todo:
                    submit(actor)
                yield from played
        finally:
            for ref in running:
                ray.cancel(ref)
            for actor in actors:
                ray.kill(actor, no_restart=True)
            _drop(ray, list(running))


def _drop(ray: Any, refs: list[Any]) -> None:
    """Collect the tasks left queued by a failed or abandoned run (cancelled, their actors
    killed), so that Ray does not report their errors as unhandled."""
    if not refs:
        return
    ready, _ = ray.wait(refs, num_returns=len(refs), timeout=DROP_TIMEOUT)
    for ref in ready:
        with contextlib.suppress(Exception):  # the run has failed already: its leftovers
            ray.get(ref)


def _result(ray: Any, ref: Any, group: Group) -> list[tuple[Task, TaskResult]]:
    """The finished results behind ``ref``, or the TaskError saying why there are none."""
    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError as exc:
        cause = exc.cause
        if isinstance(cause, TaskError):
            raise TaskError(str(cause)) from None
        raise TaskError(f"{describe(group)}: {cause}") from None
    except ray.exceptions.RayActorError as exc:
        raise TaskError(
            f"{describe(group)}: its Ray worker died {MAX_RESTARTS + 1} times"
            f" ({type(exc).__name__})"
        ) from None


def _probe(address: str) -> None:
    """ExecutorError unless a HOST:PORT address accepts a TCP connection (``auto`` passes)."""
    if address == "auto":
        return
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ExecutorError(f"--ray-address must be auto or HOST:PORT, got {address!r}")
    try:
        with socket.create_connection((host, int(port)), timeout=PROBE_TIMEOUT):
            pass
    except OSError as exc:
        raise ExecutorError(
            f"no Ray cluster answers at {address} ({exc}); start one with"
            f" 'ray start --head --port {port}', or leave out --ray-address for a local one"
        ) from None
