"""The local executor on real highway-env episodes: same rows with any number of workers."""

import pickle

import pytest

from qgdm_bench.highway.episode import RunSettings, make_player
from qgdm_service.frontend.executor import Job, LocalExecutor, Task, TaskError, lockstep_groups
from qgdm_service.frontend.service import ServiceOptions

WALL = ("decision_ms", "decision_p50_ms", "decision_p99_ms", "wall_s")


def _job(methods=("qgdm-g", "idm"), episodes=2, lockstep=1) -> Job:
    settings = RunSettings(
        scenarios=("roundabout-2p",), methods=methods, episodes=episodes, seed=11
    )
    return Job(settings, ServiceOptions(in_process=True), make_player, lockstep)


def _rows(executor, job):
    out = {}
    for task, (rows, summary) in executor.run(job, job.settings.tasks()):
        (record,) = rows
        assert summary is None
        assert record.key() == tuple(task)
        out[task] = {k: v for k, v in msgspec_dict(record).items() if k not in WALL}
    return out


def msgspec_dict(record):
    return {name: getattr(record, name) for name in record.__struct_fields__}


def test_a_job_and_its_tasks_pickle_so_any_executor_can_ship_them():
    job = _job()
    assert pickle.loads(pickle.dumps(job)) == job
    assert pickle.loads(pickle.dumps(Task("merge-2p", "idm", 3))) == ("merge-2p", "idm", 3)


def test_one_worker_and_two_worker_processes_give_the_same_rows():
    job = _job()
    serial = _rows(LocalExecutor(1), job)
    assert sorted(serial) == sorted(job.settings.tasks()) and len(serial) == 4
    assert _rows(LocalExecutor(2), job) == serial
    assert {row["seed"] for row in serial.values()} == {11, 12}


def test_lockstep_groups_are_consecutive_tasks_of_one_scenario_and_method():
    tasks = [Task("a", "m", 0), Task("a", "m", 1), Task("a", "m", 2), Task("a", "n", 0),
             Task("b", "n", 0), Task("b", "n", 1)]  # fmt: skip
    assert lockstep_groups(tasks, 2) == [tuple(tasks[0:2]), (tasks[2],), (tasks[3],),
                                         tuple(tasks[4:6])]  # fmt: skip
    assert lockstep_groups(tasks, 1) == [(task,) for task in tasks]
    assert [len(group) for group in lockstep_groups(tasks, 9)] == [3, 1, 2]
    with pytest.raises(ValueError, match="--lockstep must be >= 1"):
        _job(lockstep=0)


@pytest.mark.parametrize("workers", [1, 2])
def test_tasks_played_side_by_side_give_the_rows_of_one_at_a_time(workers):
    serial = _rows(LocalExecutor(1), _job(episodes=5))
    assert len(serial) == 10
    assert _rows(LocalExecutor(workers), _job(episodes=5, lockstep=3)) == serial


def test_a_failing_group_is_a_task_error_naming_its_episodes():
    job = _job(("best",), episodes=2, lockstep=2)
    with pytest.raises(TaskError, match=r"roundabout-2p / best / episodes 0-1: unknown_method"):
        list(LocalExecutor(1).run(job, job.settings.tasks()))


def test_a_failing_task_is_a_task_error_naming_it():
    with pytest.raises(TaskError, match=r"roundabout-2p / best / episode 0: unknown_method"):
        list(LocalExecutor(1).run(_job(("best",)), [Task("roundabout-2p", "best", 0)]))


def test_workers_must_be_positive():
    with pytest.raises(ValueError, match="--workers must be >= 1"):
        LocalExecutor(0)


@pytest.mark.parametrize("workers", [1, 2])
def test_a_worker_that_cannot_open_its_client_fails_the_run_instead_of_hanging(workers):
    job = Job(_job().settings, ServiceOptions(zenoh_config="/nonexistent/zenoh.json5"), make_player)
    tasks = _job().settings.tasks()
    with pytest.raises(TaskError, match="cannot start a worker"):
        list(LocalExecutor(workers).run(job, tasks))
