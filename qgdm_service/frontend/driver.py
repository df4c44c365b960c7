"""The resumable run: play the tasks not stored yet, storing every row as its task finishes
(or, sharing settled episodes, copying the rows :mod:`~qgdm_service.frontend.sharing` allows).

A task's summary (if its player gives one) goes, after its rows, as one JSON line into a file
beside the rows; a run killed in between loses that line, never duplicates it.
"""

from __future__ import annotations

import json
import os
import sys
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol, TextIO

from qgdm_service.evaluation.metrics import EpisodeRecord
from qgdm_service.evaluation.store import ResultsStore
from qgdm_service.frontend.executor import Executor, Job, Task
from qgdm_service.frontend.progress import Progress
from qgdm_service.frontend.sharing import Sharing

if TYPE_CHECKING:
    from qgdm_service.frontend.service import ServiceOptions


class RunPlan(Protocol):
    """What :func:`play_run` needs of a front end's ``RunSettings``."""

    def identity(self) -> dict[str, object]:
        """The settings a row depends on besides its key (the run identity)."""
        ...

    def plan(self) -> dict[str, object]:
        """What the run plays (recorded in run.json, not part of the identity)."""
        ...

    def tasks(self) -> list[Task]:
        """Every task of the run, stored or not."""
        ...


Key = tuple[str, str, int]


def pending(
    tasks: Iterable[Task], done: set[Key], keys: Callable[[Task], Iterable[Key]] | None = None
) -> list[Task]:
    """The tasks, in order, with a row key (``keys(task)``; default the task) not in ``done``."""
    keys_of = keys or (lambda task: (tuple(task),))
    return [task for task in tasks if not set(keys_of(task)) <= done]


def run_tasks(
    store: ResultsStore,
    job: Job,
    tasks: Sequence[Task],
    executor: Executor,
    stream: TextIO | None = None,
    keys: Callable[[Task], Iterable[Key]] | None = None,
    unit: str = "episodes",
    summaries: str | None = None,
    share_settled: bool = False,
) -> int:
    """Play the tasks of ``tasks`` not yet in ``store`` with ``executor``; how many were played
    or copied.

    ``keys(task)``: the row keys a task stores (default: the task's own key); a task counts as
    done when all of them are stored. ``stream`` (stderr in a CLI) gets a count line and the
    progress lines, one per (scenario, method); None: silent. ``summaries``: the file in the
    run folder that gets each task's summary, ``{"task": episode, **summary}`` a line.
    ``share_settled``: the tasks of game methods that share steps 1 and 2 with the run's
    reference method (:mod:`~qgdm_service.frontend.sharing`) are played after the others, and
    the ones whose reference episode never reached step 3 are copies of its row instead.
    """
    sharing = Sharing.of(tasks) if share_settled else None
    if sharing is not None and (keys is not None or summaries is not None):
        raise ValueError("sharing settled episodes needs one row per task and no summaries")
    records = store.records()
    done = {record.key() for record in records}
    todo = pending(tasks, done, keys)
    if stream is not None:
        print(f"{len(todo)} {unit} to play, {len(tasks) - len(todo)} already stored", file=stream)
    if not todo:
        return 0
    if sharing is None:
        _play(store, job, todo, executor, stream, unit, summaries)
        return len(todo)
    references = {
        (record.scenario, record.episode): record
        for record in records
        if record.method == sharing.reference
    }
    for row in _play(store, job, sharing.first(todo), executor, stream, unit, summaries):
        if row.method == sharing.reference:
            references[(row.scenario, row.episode)] = row
    copies, later = sharing.settle(todo, references)
    for copy in copies:
        store.append(copy)
    if stream is not None:
        print(
            f"{len(copies)} {unit} copied from {sharing.reference}'s rows (it never reached"
            f" step 3 in them: the same episode), {len(later)} to play",
            file=stream,
        )
    _play(store, job, later, executor, stream, unit, summaries)
    return len(todo)


def _play(
    store: ResultsStore,
    job: Job,
    todo: Sequence[Task],
    executor: Executor,
    stream: TextIO | None,
    unit: str,
    summaries: str | None,
) -> list[EpisodeRecord]:
    """Play ``todo``, storing each task's rows (and summary) as it finishes; the rows."""
    if not todo:
        return []
    groups = Counter((task.scenario, task.method) for task in todo)
    progress = Progress(groups, stream, unit=unit) if stream is not None else None
    played: set[Task] = set()
    rows: list[EpisodeRecord] = []
    try:
        for task, result in executor.run(job, todo):
            if task in played:  # an executor that retried a task gave it twice: store it once
                continue
            played.add(task)
            for row in result.rows:
                store.append(row)
            rows += result.rows
            if summaries is not None and result.summary is not None:
                _append_summary(store, summaries, task, result.summary)
            if progress is not None:
                outcomes = [row.outcome for row in result.rows]
                progress.finished((task.scenario, task.method), outcomes)
    finally:
        if progress is not None:
            progress.close()
    return rows


def _append_summary(
    store: ResultsStore, name: str, task: Task, summary: Mapping[str, object]
) -> None:
    """One JSON line (one write, synced) for ``task`` in ``<run>/<name>``; after a torn last line
    (a run killed mid-write) on a line of its own."""
    line = json.dumps({"task": task.episode, **summary}, sort_keys=True) + "\n"
    with (store.run_dir / name).open("ab+") as handle:
        if handle.seek(0, os.SEEK_END) > 0:
            handle.seek(-1, os.SEEK_END)
            if handle.read(1) != b"\n":
                line = "\n" + line
        handle.write(line.encode())
        handle.flush()
        os.fsync(handle.fileno())


def play_run(
    prog: str,
    store: ResultsStore,
    settings: RunPlan,
    options: ServiceOptions,
    make_player: Callable[[Any, Any], Any],
    executor: Executor,
    stream: TextIO | None,
    *,
    keys: Callable[[Task], Iterable[Key]] | None = None,
    unit: str = "episodes",
    summaries: str | None = None,
    share_settled: bool = False,
    lockstep: int = 1,
) -> int:
    """A front end's ``run`` command: record the run in ``store`` (lock, identity, run.json),
    open its decision service, and play the tasks of ``settings`` not stored yet
    (``share_settled``: see :func:`run_tasks`; ``lockstep``: tasks a worker plays side by side,
    see :class:`~qgdm_service.frontend.executor.Job`).

    Returns the exit code: 0, 130 when interrupted, or 2 after one readable error line (a
    service or store problem, a failed task); the rows already stored are kept either way.
    """
    from qgdm_service.evaluation.store import StoreError
    from qgdm_service.frontend.errors import fail
    from qgdm_service.frontend.executor import TaskError
    from qgdm_service.frontend.runinfo import recording
    from qgdm_service.frontend.service import ServiceError, decision_service

    def say(line: str) -> None:
        print(f"{prog} run: {line}", file=sys.stderr, flush=True)

    plan = {**settings.plan(), "workers": executor.workers}
    if lockstep > 1:
        plan["lockstep"] = lockstep
    kept = f"finished {unit} are kept in {store.path}"
    try:
        with (
            recording(store, prog, settings.identity(), plan, warn=say) as writing,
            decision_service(options, say) as service,
        ):
            job = Job(settings, service, make_player, lockstep)
            run_tasks(writing, job, settings.tasks(), executor, stream, keys, unit=unit,
                      summaries=summaries, share_settled=share_settled)  # fmt: skip
    except KeyboardInterrupt:
        say(f"interrupted; {kept}")
        return 130
    except (ServiceError, StoreError) as exc:
        return fail(prog, "run", exc)
    except TaskError as exc:
        return fail(prog, "run", f"{exc}; {kept}")
    except (OSError, ValueError) as exc:
        return fail(prog, "run", f"cannot write {store.path}: {exc}")
    return 0
