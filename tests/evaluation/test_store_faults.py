"""The results store under faults: damaged lines, a second writer, another run's settings,
a full disk while run.json is written, bytes that are not UTF-8."""

import subprocess
import sys
import textwrap

import pytest

from qgdm_service.evaluation.metrics import EpisodeRecord
from qgdm_service.evaluation.rows import columns
from qgdm_service.evaluation.store import (
    DAMAGED_FILE,
    RUN_FILE,
    DamagedStore,
    ResultsStore,
    RowProblem,
    RunMismatch,
    StoreError,
    StoreLocked,
)

IDENTITY = {"seed": 3, "simulation_frequency": 10, "policy_frequency": 2}
WIDTH = len(columns())
"""Cells in a row of the file the tests fill."""


def _record(episode, outcome="success", **overrides):
    fields = dict(
        scenario="merge-2p", method="qgdm-g", episode=episode, seed=3 + episode, outcome=outcome,
        duration=12.5, decisions=5, mean_speed=10.0 / 3, mean_accel=-0.1, mean_headway=None,
        steps={"dominant": 3, "expected_utility": 2}, maneuvers={"lane_left": 1, "idle": 4},
    )  # fmt: skip
    return EpisodeRecord(**(fields | overrides))


def _filled(run_dir, episodes=80):
    store = ResultsStore(run_dir)
    with store.writing(IDENTITY):
        for episode in range(episodes):
            store.append(_record(episode, "collision" if episode % 7 == 0 else "success"))
    return store


def _damage(store, line, edit):
    """Replace line ``line`` (1-based, the header is line 1) of episodes.csv by edit(bytes)."""
    lines = store.path.read_bytes().split(b"\n")
    lines[line - 1] = edit(lines[line - 1])
    store.path.write_bytes(b"\n".join(lines))


def test_a_stray_quote_loses_its_line_only_which_is_reported_and_replayed(tmp_path):
    store = _filled(tmp_path)
    _damage(store, 21, lambda raw: raw.replace(b",", b',"', 1))  # row 20: episode 19
    contents = store.read()
    assert len(contents.records) == 79 and 19 not in {r.episode for r in contents.records}
    assert [p.line for p in contents.problems] == [21]
    assert str(contents.problems[0]).startswith("episodes.csv line 21: ")
    assert contents.problems[0].reason.endswith("(a stray quote?)")
    with store.writing(IDENTITY):
        assert store.set_aside == contents.problems  # moved aside before anything is written
        assert store.done() == {("merge-2p", "qgdm-g", e) for e in range(80) if e != 19}
        store.append(_record(19))
    again = ResultsStore(tmp_path).read()
    assert len(again.records) == 80 and again.problems == []
    assert (tmp_path / DAMAGED_FILE).read_bytes().count(b"\n") == 1
    assert ResultsStore(tmp_path).set_aside_count() == 1


@pytest.mark.parametrize(
    ("edit", "reason"),
    [
        (lambda raw: raw.replace(b"qgdm-g", b'qgdm"-g'), "stray or missing quote"),
        (lambda raw: raw.replace(b",12.5,", b",12.5x,"), "duration='12.5x' is not a number"),
        (lambda raw: raw.replace(b",12.5,", b",12.5,,"), "cells, the header has"),
        (lambda raw: raw.replace(b",success,0,1,", b",success,1,1,"), "collision='1' contradicts"),
        (lambda raw: raw.replace(b",success,", b",sucess,"), "outcome='sucess' is not one of"),
        (lambda raw: raw.replace(b"merge-2p,", b""), f"{WIDTH - 1} cells, the header has {WIDTH}"),
        (lambda raw: raw.replace(b"merge-2p", b""), "scenario is empty"),
        (lambda raw: raw.replace(b",12.5,", b",1\xff.5,"), "not UTF-8 (byte 0xff at column"),
        (lambda raw: b"", "empty line"),
    ],
)
def test_each_kind_of_damage_is_caught_on_its_own_line(tmp_path, edit, reason):
    store = _filled(tmp_path, episodes=3)
    _damage(store, 3, edit)  # episode 1
    contents = store.read()
    assert [r.episode for r in contents.records] == [0, 2]
    ((line, why),) = contents.problems
    assert line == 3 and reason in why


def test_a_torn_last_line_is_a_problem_set_aside_by_the_next_writer(tmp_path):
    store = _filled(tmp_path, episodes=3)
    store.path.write_bytes(store.path.read_bytes()[:-9])
    assert store.problems() == [RowProblem(4, "cut short (a writer stopped mid-row)")]
    store.append(_record(2, "stuck"))  # a lone append sets the torn line aside too
    assert [(r.episode, r.outcome) for r in store.records()] == [(0, "collision"), (1, "success"),
                                                                (2, "stuck")]  # fmt: skip
    assert store.problems() == [] and store.path.read_bytes().endswith(b"\n")


def test_a_damaged_header_is_a_readable_error(tmp_path):
    store = _filled(tmp_path, episodes=2)
    _damage(store, 1, lambda raw: b"\xfe" + raw)
    with pytest.raises(DamagedStore, match=r"line 1 \(the header\) is damaged"):
        store.records()
    with pytest.raises(DamagedStore), store.writing(IDENTITY):
        pass
    _damage(store, 1, lambda raw: raw[1:].replace(b",success,", b",sucess,"))
    with pytest.raises(DamagedStore, match="missing: success or a repeated column"):
        store.done()


def test_a_second_writer_is_refused_while_the_first_holds_the_folder(tmp_path):
    store = ResultsStore(tmp_path)
    with store.writing(IDENTITY):
        store.append(_record(0))
        locked = pytest.raises(StoreLocked, match=r"being written by another run \(pid \d+ on")
        with locked, ResultsStore(tmp_path).writing(IDENTITY):
            pytest.fail("two writers at once")
        with pytest.raises(StoreLocked):
            ResultsStore(tmp_path).append(_record(0))  # a writer without a session: no duplicate
        other = subprocess.run(
            [sys.executable, "-c", textwrap.dedent(f"""
                from qgdm_service.evaluation.store import ResultsStore, StoreLocked
                try:
                    with ResultsStore({str(tmp_path)!r}).writing({IDENTITY!r}):
                        print("got the lock")
                except StoreLocked as exc:
                    print("refused:", exc)
            """)],
            capture_output=True, text=True, timeout=60, check=True,
        )  # fmt: skip
        assert other.stdout.startswith("refused:")
        assert ResultsStore(tmp_path).records() == [_record(0)]  # readers need no lock
    with ResultsStore(tmp_path).writing(IDENTITY) as again:  # released when the block ends
        again.append(_record(1))
    assert len(again.records()) == 2


def test_another_identity_is_refused_naming_the_difference_and_run_json_is_kept(tmp_path):
    _filled(tmp_path, episodes=2)
    before = (tmp_path / RUN_FILE).read_text()
    other_seed = ResultsStore(tmp_path).writing({**IDENTITY, "seed": 4})
    with pytest.raises(RunMismatch, match=r"seed: stored 3, this run 4") as caught, other_seed:
        pytest.fail("a run with another seed must not write here")
    assert caught.value.differences == {"seed": (3, 4)}
    assert isinstance(caught.value, StoreError)
    assert (tmp_path / RUN_FILE).read_text() == before
    with ResultsStore(tmp_path).writing(dict(IDENTITY), settings={"workers": 4}) as same:
        same.append(_record(2))  # what does not define the rows may change
    assert same.read_run() == {"identity": IDENTITY, "workers": 4}
    fewer = ResultsStore(tmp_path).writing({"seed": 3, "simulation_frequency": 10})
    with pytest.raises(RunMismatch, match=r"policy_frequency: stored 2, this run None"), fewer:
        pass


def test_an_empty_folder_takes_a_new_identity_and_old_run_json_is_compared_by_its_keys(tmp_path):
    fresh = ResultsStore(tmp_path / "fresh")
    with fresh.writing(IDENTITY):
        pass  # no rows yet: another identity may replace this one
    with fresh.writing({**IDENTITY, "seed": 9}):
        pass
    assert fresh.identity() == {**IDENTITY, "seed": 9}
    legacy = ResultsStore(tmp_path / "legacy")
    legacy.append(_record(0))
    legacy.write_run({"seed": 3, "episodes": 10})  # a run.json from before identities
    other_seed = legacy.writing({**IDENTITY, "seed": 5})
    with pytest.raises(RunMismatch, match="seed: stored 3, this run 5"), other_seed:
        pass
    with legacy.writing(IDENTITY):
        pass
    assert legacy.read_run() == {"seed": 3, "episodes": 10, "identity": IDENTITY}
    with pytest.raises(ValueError, match="writing"):
        legacy.write_run({"identity": {}})


def test_a_full_disk_while_writing_run_json_leaves_the_old_one_whole(tmp_path):
    store = ResultsStore(tmp_path)
    store.write_run({"seed": 3})
    before = (tmp_path / RUN_FILE).read_text()
    script = textwrap.dedent(f"""
        import resource
        from qgdm_service.evaluation.store import ResultsStore
        resource.setrlimit(resource.RLIMIT_FSIZE, (64, 64))  # files may not grow past 64 bytes
        try:
            ResultsStore({str(tmp_path)!r}).write_run({{"note": "x" * 200}})
        except OSError as exc:
            print("failed:", exc.errno)
    """)
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=60, check=True
    )
    assert done.stdout.startswith("failed:"), done.stdout + done.stderr
    assert (tmp_path / RUN_FILE).read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.json", "run.lock"]  # no temp left


def test_a_damaged_run_json_is_a_readable_error(tmp_path):
    (tmp_path / RUN_FILE).write_text("")
    with pytest.raises(DamagedStore, match=r"run\.json is damaged"):
        ResultsStore(tmp_path).read_run()
    (tmp_path / RUN_FILE).write_bytes(b'{"seed": "\xff"}')
    damaged = pytest.raises(DamagedStore, match="restore it or delete it")
    with damaged, ResultsStore(tmp_path).writing(IDENTITY):
        pass
    (tmp_path / RUN_FILE).write_text("[1, 2]")
    with pytest.raises(DamagedStore, match="does not hold a settings object"):
        ResultsStore(tmp_path).read_run()


def test_a_cell_with_a_line_break_is_refused_when_written(tmp_path):
    store = ResultsStore(tmp_path)
    with pytest.raises(ValueError, match="line break"):
        store.append(_record(0, method="qgdm\ng"))
    assert store.records() == []
