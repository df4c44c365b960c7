"""run.json: the run's identity, what it plays, the package version and, from a clone, the
commit; a store holding another run's rows is refused."""

import json
import subprocess

import pytest

import qgdm_service
from qgdm_bench.highway.episode import RunSettings, make_player
from qgdm_service.evaluation.store import ResultsStore, RunMismatch
from qgdm_service.frontend.driver import run_tasks
from qgdm_service.frontend.executor import Job, LocalExecutor
from qgdm_service.frontend.runinfo import SOURCE_ROOT, git_commit, recording
from qgdm_service.frontend.service import ServiceOptions


def test_run_json_carries_the_identity_plan_version_and_commit(tmp_path):
    with recording(ResultsStore(tmp_path), "qgdm-x", {"seed": 4}, {"episodes": 2}) as store:
        pass
    run = store.read_run()
    assert store.identity() == {"front_end": "qgdm-x", "seed": 4}
    assert run["episodes"] == 2 and run["version"] == qgdm_service.__version__
    if (SOURCE_ROOT / ".git").exists():
        command = ["git", "-C", str(SOURCE_ROOT), "rev-parse", "HEAD"]
        head = subprocess.run(command, capture_output=True, text=True, check=True).stdout.strip()
        assert run["git_commit"] == head


def test_rows_of_another_identity_are_refused(tmp_path):
    settings = RunSettings(scenarios=("roundabout-2p",), methods=("idm",), episodes=1, seed=2)
    job = Job(settings, ServiceOptions(in_process=True), make_player)
    with recording(ResultsStore(tmp_path), "qgdm-x", settings.identity()) as store:
        run_tasks(store, job, settings.tasks(), LocalExecutor())
    other, store = {**settings.identity(), "seed": 3}, ResultsStore(tmp_path)
    with pytest.raises(RunMismatch, match="seed"), recording(store, "qgdm-x", other):
        pass


def test_outside_a_clone_there_is_no_commit(tmp_path):
    assert git_commit(tmp_path) is None


def test_a_run_playing_qgdm_a_records_its_table_and_refuses_another_tables_rows(tmp_path):
    """Rows of two qgdm-a tables never share a folder; a run without qgdm-a adds nothing."""
    from qgdm_service.frontend.runinfo import method_identity
    from qgdm_service.world.adaptive import TABLE_NAME

    assert method_identity({"methods": ["qgdm-g", "idm"]}) == {}
    assert method_identity({"method": "qgdm-a"}) == {"qgdm_a_table": TABLE_NAME}
    plan = {"methods": ["qgdm-g", "qgdm-a"]}
    settings = RunSettings(scenarios=("roundabout-2p",), methods=("idm",), episodes=1, seed=2)
    job = Job(settings, ServiceOptions(in_process=True), make_player)
    with recording(ResultsStore(tmp_path), "qgdm-x", {"seed": 2}, plan) as store:
        run_tasks(store, job, settings.tasks(), LocalExecutor())
    assert store.identity() == {"front_end": "qgdm-x", "seed": 2, "qgdm_a_table": TABLE_NAME}
    run = store.read_run()
    run["identity"]["qgdm_a_table"] = "qgdm-a.v1"  # rows an older table decided
    (store.run_dir / "run.json").write_text(json.dumps(run))
    again = ResultsStore(tmp_path)
    with (
        pytest.raises(RunMismatch, match="qgdm_a_table"),
        recording(again, "qgdm-x", {"seed": 2}, plan),
    ):
        pass
