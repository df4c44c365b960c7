"""Running a front end's tasks: the :class:`Executor` interface and the local process pool.

A task is one (scenario, method, episode); what it plays is the front end's business: a
:class:`Job` carries the front end's settings, the resolved service options and a module-level
``make_player(settings, client)`` that each worker calls once, with the decision client it
opened, to get the function that plays one task into its rows. Everything in a job and a task
pickles, and a task's rows depend on (task, settings) only, so any executor (this process, a
pool, a cluster) gives the same rows.

A job's ``lockstep`` lets a worker play several tasks of one (scenario, method) side by side
(:func:`lockstep_groups`): their decision steps go to the service in batch messages, so one
round trip serves many. The player then has a ``side_by_side(tasks)`` method; the rows are the
same as one task at a time.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

from qgdm_service.evaluation.metrics import EpisodeRecord
from qgdm_service.frontend.service import DecisionClient, ServiceOptions, open_client


class Task(NamedTuple):
    """One unit of work; its rows carry these keys (a multi-row task: its own numbering)."""

    scenario: str
    method: str
    episode: int


Rows = Sequence[EpisodeRecord]


class TaskResult(NamedTuple):
    """What one task gives back: its rows, and a summary of the task as a whole if it has one
    (a co-simulation run's network figures)."""

    rows: Rows
    summary: Mapping[str, object] | None = None


Player = Callable[[Task], Rows | TaskResult]
"""Plays one task in a worker process: its rows, or a :class:`TaskResult`. A player that can
play tasks side by side (a job's ``lockstep``) also has ``side_by_side(tasks)``, which gives
each task's rows or result, in order."""


@dataclass(frozen=True)
class Job:
    """What every worker needs: settings, where decisions come from, how to play a task."""

    settings: Any
    """The front end's ``RunSettings`` (picklable)."""
    service: ServiceOptions
    """Resolved options (see :func:`qgdm_service.frontend.service.decision_service`)."""
    make_player: Callable[[Any, DecisionClient], Player]
    """A module-level function (pickled by name), called once per worker."""
    lockstep: int = 1
    """Tasks of one (scenario, method) a worker plays side by side (1: one at a time)."""

    def __post_init__(self) -> None:
        if self.lockstep < 1:
            raise ValueError(f"--lockstep must be >= 1, got {self.lockstep}")


Group = tuple[Task, ...]
"""Tasks a worker plays side by side: consecutive, of one (scenario, method)."""


def lockstep_groups(tasks: Sequence[Task], size: int) -> list[Group]:
    """``tasks`` in order, cut into groups of at most ``size`` consecutive tasks that share
    their (scenario, method)."""
    groups: list[list[Task]] = []
    for task in tasks:
        last = groups[-1] if groups else None
        if last and len(last) < size and last[0][:2] == task[:2]:
            last.append(task)
        else:
            groups.append([task])
    return [tuple(group) for group in groups]


def describe(group: Group) -> str:
    """``scenario / method / episode N`` (or ``episodes N-M``) of a group, for errors."""
    first, last = group[0], group[-1]
    episodes = (
        f"episode {first.episode}"
        if len(group) == 1
        else f"episodes {first.episode}-{last.episode}"
    )
    return f"{first.scenario} / {first.method} / {episodes}"


class TaskError(RuntimeError):
    """A task could not be played: ``scenario / method / episode N: cause``."""


class Executor(Protocol):
    """Plays tasks and hands back each one's result as it finishes (completion order)."""

    workers: int
    """How many tasks it plays at once (recorded in run.json)."""

    def run(self, job: Job, tasks: Sequence[Task]) -> Iterator[tuple[Task, TaskResult]]:
        """The result of every task of ``tasks``; TaskError when one fails."""
        ...


class Worker:
    """One worker: its decision client and player; ``worker(group)`` -> each task, its result."""

    def __init__(self, job: Job) -> None:
        try:
            self.client = open_client(job.service)
            self.play = job.make_player(job.settings, self.client)
        except Exception as exc:  # no client, or the player cannot be made: no task can run
            raise TaskError(f"cannot start a worker: {exc}") from None

    def __call__(self, group: Group) -> list[tuple[Task, TaskResult]]:
        try:
            if len(group) == 1:
                played = [self.play(group[0])]
            else:
                played = list(self.play.side_by_side(group))  # type: ignore[attr-defined]
            return [
                (task, result if isinstance(result, TaskResult) else TaskResult(list(result)))
                for task, result in zip(group, played, strict=True)
            ]
        except Exception as exc:
            raise TaskError(f"{describe(group)}: {exc}") from None

    def close(self) -> None:
        self.client.close()


_pool_worker: Worker | TaskError | None = None
"""The worker of this pool process, or why it could not start (see :func:`init_pool_worker`)."""


def init_pool_worker(job: Job) -> None:
    """Pool initializer: open this process's worker (its client, once).

    A failure is kept and raised by every task: a pool whose initializer raises starts new
    workers for ever instead of failing.
    """
    global _pool_worker
    try:
        _pool_worker = Worker(job)
    except TaskError as exc:
        _pool_worker = exc


def play_in_pool(group: Group) -> list[tuple[Task, TaskResult]]:
    """Play ``group`` with the worker of :func:`init_pool_worker`."""
    if isinstance(_pool_worker, TaskError):
        raise _pool_worker
    assert _pool_worker is not None, "init_pool_worker has not run in this process"
    return _pool_worker(group)


class LocalExecutor:
    """This machine: one worker in this process, or ``workers`` spawned processes."""

    def __init__(self, workers: int = 1) -> None:
        if workers < 1:
            raise ValueError(f"--workers must be >= 1, got {workers}")
        self.workers = workers

    def run(self, job: Job, tasks: Sequence[Task]) -> Iterator[tuple[Task, TaskResult]]:
        """Each task's result as it finishes (a group's together); the pool is stopped when the
        iteration ends."""
        groups = lockstep_groups(tasks, job.lockstep)
        workers = min(self.workers, len(groups))
        if workers <= 1:
            worker = Worker(job)
            try:
                for group in groups:
                    yield from worker(group)
            finally:
                worker.close()
            return
        context = multiprocessing.get_context("spawn")
        with context.Pool(workers, initializer=init_pool_worker, initargs=(job,)) as pool:
            for played in pool.imap_unordered(play_in_pool, groups, chunksize=1):
                yield from played
