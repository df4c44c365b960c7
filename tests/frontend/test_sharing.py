"""Sharing settled episodes (`qgdm-bench run --share-settled`): the rule, and on real merge-3p
episodes a shared run storing the rows an unshared one plays, whatever the worker count."""

from __future__ import annotations

import csv
import io

import pytest

from qgdm_bench.highway.episode import RunSettings, make_player
from qgdm_service.evaluation.frame import load_results
from qgdm_service.evaluation.metrics import EpisodeRecord
from qgdm_service.evaluation.report import report
from qgdm_service.evaluation.store import ResultsStore
from qgdm_service.frontend.driver import run_tasks
from qgdm_service.frontend.executor import Job, LocalExecutor, Task
from qgdm_service.frontend.service import ServiceOptions
from qgdm_service.frontend.sharing import (
    Sharing,
    reached_step_3,
    reference_method,
    shares_first_steps,
)

TIMING = ("decision_ms", "decision_p50_ms", "decision_p99_ms", "wall_s")
METHODS = ("qgdm-u", "cg-ms", "qgdm-g")  # qgdm-g is the reference wherever it is listed
SEED, EPISODES = 100000, 8  # merge-3p from seed 100000: episodes 1, 2, 4, 5 reach step 3


def _record(method: str = "qgdm-g", **fields) -> EpisodeRecord:
    base = dict(scenario="merge-3p", method=method, episode=0, seed=0, outcome="success",
                duration=1.0, decisions=3, mean_speed=1.0, mean_accel=0.0, mean_headway=None,
                steps={"dominant": 2, "unique_pure_ne": 1})  # fmt: skip
    return EpisodeRecord(**{**base, **fields})


def test_only_step_1_and_2_decisions_settle_an_episode():
    assert not reached_step_3(_record())
    assert not reached_step_3({"steps": {"dominant": 5}, "fallbacks": 0})  # a study's JSON row
    for steps in ({"expected_utility": 1}, {"baseline": 1}, {"fallback": 1}, {"other": 1}):
        assert reached_step_3(_record(steps={"dominant": 2, **steps})), steps
    assert reached_step_3(_record(fallbacks=1))
    assert reached_step_3({"steps": {"dominant": 4}, "fallbacks": 1})


def test_game_methods_on_their_own_game_share_and_qgdm_g_is_the_reference():
    assert all(shares_first_steps(m) for m in ("qgdm-g", "qgdm-u", "cg-ms", "go", "qgdm-a"))
    assert not any(shares_first_steps(m) for m in ("cor-mp", "idm", "mobil", "idm-mobil", "?"))
    assert reference_method(METHODS) == "qgdm-g"
    assert reference_method(["idm", "cg-ms", "qgdm-u"]) == "cg-ms"  # no qgdm-g: the first
    assert reference_method(["qgdm-u", "cor-mp", "idm"]) is None  # nothing to share with
    tasks = [Task("merge-3p", m, 0) for m in ("qgdm-u", "idm", "cg-ms", "qgdm-g", "cor-mp")]
    sharing = Sharing.of(tasks)
    assert sharing == Sharing("qgdm-g", frozenset({"qgdm-u", "cg-ms"}))
    assert [t.method for t in sharing.first(tasks)] == ["idm", "qgdm-g", "cor-mp"]


def test_a_copy_names_the_row_that_was_played():
    reference = _record()
    stored = {("merge-3p", 0): reference, ("merge-3p", 1): _record(episode=1, fallbacks=1)}
    tasks = [Task("merge-3p", "qgdm-u", 0), Task("merge-3p", "qgdm-u", 1)]
    copies, play = Sharing("qgdm-g", frozenset({"qgdm-u"})).settle(tasks, stored)
    assert play == [tasks[1]] and copies[0].shared == "qgdm-g" and copies[0].method == "qgdm-u"
    assert Sharing("qgdm-u", frozenset({"cg-ms"})).settle(tasks[:1], {("merge-3p", 0): copies[0]})
    again, _ = Sharing("qgdm-u", frozenset({"cg-ms"})).settle(
        [Task("merge-3p", "cg-ms", 0)], {("merge-3p", 0): copies[0]}
    )
    assert again[0].shared == "qgdm-g"  # a copy of a copy: the method that played it


def _run(folder, workers: int, share: bool, episodes: int = EPISODES) -> tuple[ResultsStore, str]:
    settings = RunSettings(scenarios=("merge-3p",), methods=METHODS, episodes=episodes, seed=SEED)
    job = Job(settings, ServiceOptions(in_process=True), make_player)
    store, stream = ResultsStore(folder), io.StringIO()
    with store.writing() as writing:
        run_tasks(writing, job, settings.tasks(), LocalExecutor(workers), stream,
                  share_settled=share)  # fmt: skip
    return store, stream.getvalue()


def _content(store: ResultsStore) -> dict[tuple, dict]:
    """Every stored row by key, without the timing columns and the marker."""
    rows = csv.DictReader(store.path.read_text().splitlines())
    drop = {*TIMING, "shared"}
    return {
        (r["scenario"], r["method"], r["episode"]): {k: v for k, v in r.items() if k not in drop}
        for r in rows
    }


@pytest.fixture(scope="module")
def played(tmp_path_factory) -> ResultsStore:
    """Every episode played, none shared (one worker)."""
    return _run(tmp_path_factory.mktemp("played"), workers=1, share=False)[0]


@pytest.mark.parametrize("workers", [1, 2])
def test_a_shared_run_stores_the_rows_an_unshared_one_plays(played, tmp_path, workers):
    store, out = _run(tmp_path, workers, share=True)
    assert _content(store) == _content(played)
    records = store.records()
    by_key = {r.key(): r for r in records}
    copies = [r for r in records if r.shared]
    assert copies and {r.method for r in copies} == {"qgdm-u", "cg-ms"}
    assert {r.shared for r in copies} == {"qgdm-g"}
    for copy in copies:  # copied exactly where qgdm-g never reached step 3, played elsewhere
        assert not reached_step_3(by_key[("merge-3p", "qgdm-g", copy.episode)])
    reached = [r.episode for r in records if r.method == "qgdm-g" and reached_step_3(r)]
    assert reached  # the scenario has dilemmas: some episodes are played by every method
    assert all(not by_key[("merge-3p", m, e)].shared for m in ("qgdm-u", "cg-ms") for e in reached)
    assert f"{len(copies)} episodes copied from qgdm-g's rows" in out
    assert not any(r.shared for r in played.records())


def _without_marker(store: ResultsStore) -> list[str]:
    """Rewrite ``store``'s file as a writer from before the ``shared`` column did; its lines."""
    rows = list(csv.reader(store.path.read_text().splitlines()))
    keep = [i for i, name in enumerate(rows[0]) if name != "shared"]
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows([[r[i] for i in keep] for r in rows])
    store.path.write_text(buffer.getvalue())
    return buffer.getvalue().splitlines()


def test_a_shared_run_resumes_into_a_file_without_the_marker_column(played, tmp_path):
    old = ResultsStore(tmp_path)
    header, *rows = played.path.read_text().splitlines()
    kept = [row for row in rows if int(row.split(",")[2]) < 6]  # episodes 0-5 played
    old.path.write_text("\n".join([header, *kept]) + "\n")
    lines = _without_marker(old)
    assert "shared" not in lines[0] and len(load_results(tmp_path)) == len(lines) - 1
    _, out = _run(tmp_path, workers=1, share=True, episodes=7)
    assert "3 episodes to play" in out and "2 episodes copied from qgdm-g's rows" in out
    text = old.path.read_text().splitlines()
    assert text[0] == lines[0] + ",shared"  # a copy needed the column: added
    assert [line + "," for line in lines[1:]] == text[1 : len(lines)]  # every old row kept
    assert len(text) == len(lines) + 3 and len(old.records()) == len(text) - 1  # none doubled
    assert _content(old) == {k: v for k, v in _content(played).items() if int(k[2]) < 7}


def test_a_played_row_goes_into_a_file_without_the_column_as_it_is(tmp_path):
    store = ResultsStore(tmp_path)
    store.append(_record())
    lines = _without_marker(store)
    store.append(_record(episode=1))
    assert store.path.read_text().splitlines()[:-1] == lines  # nothing to add: untouched
    before = store.path.read_text().splitlines()
    store.append(_record("qgdm-u", episode=1, shared="qgdm-g"))  # needs the column: added
    after = store.path.read_text().splitlines()
    assert after[0] == before[0] + ",shared" and after[1:3] == [f"{b}," for b in before[1:]]
    assert [r.shared for r in store.records()] == ["", "", "qgdm-g"]


def test_the_report_times_played_rows_only_and_counts_the_shared(tmp_path):
    store = ResultsStore(tmp_path)
    store.append(_record(decision_ms=1.0))
    store.append(_record("qgdm-u", decision_ms=1.0, shared="qgdm-g"))  # the copy's timing
    store.append(_record("qgdm-u", episode=1, decision_ms=3.0))
    text, summaries = report(tmp_path, plots=False)
    u = next(s for s in summaries if s.method == "qgdm-u")
    assert (u.episodes, u.shared, u.decision_ms) == (2, 1, 3.0)
    assert "ms/dec counts the played episodes only" in text
    assert "shared" in (tmp_path / "summary.csv").read_text().splitlines()[0].split(",")
