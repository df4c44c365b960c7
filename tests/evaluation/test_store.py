"""The resumable JSONL results store."""

from qgdm_service.evaluation.metrics import EpisodeRecord
from qgdm_service.evaluation.store import ResultsStore


def _record(episode, outcome="success"):
    return EpisodeRecord(
        scenario="merge-2p", method="qgdm-g", episode=episode, seed=episode, outcome=outcome,
        duration=1.0, decisions=2, mean_speed=10.0, mean_accel=0.0, mean_headway=None,
    )  # fmt: skip


def test_append_read_back_and_done_keys(tmp_path):
    store = ResultsStore(tmp_path / "run")
    assert store.records() == [] and store.done() == set()
    store.append(_record(0))
    store.append(_record(1, "collision"))
    again = ResultsStore(tmp_path / "run")
    assert [r.outcome for r in again.records()] == ["success", "collision"]
    assert again.done() == {("merge-2p", "qgdm-g", 0), ("merge-2p", "qgdm-g", 1)}


def test_a_torn_last_line_is_ignored_and_a_later_duplicate_wins(tmp_path):
    store = ResultsStore(tmp_path)
    store.append(_record(0))
    store.append(_record(0, "stuck"))
    with store.path.open("ab") as handle:
        handle.write(b'{"scenario": "merge-2p", "meth')
    records = store.records()
    assert len(records) == 1 and records[0].outcome == "stuck"


def test_run_settings_merge(tmp_path):
    store = ResultsStore(tmp_path)
    store.write_run({"seed": 1, "episodes": 2})
    store.write_run({"episodes": 5})
    assert store.read_run() == {"seed": 1, "episodes": 5}
