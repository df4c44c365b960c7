"""Episode outcomes and the resumable run, on real highway-env episodes."""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from qgdm_bench.cli import main
from qgdm_bench.highway.episode import (
    STUCK_TIME,
    RunSettings,
    make_player,
    run_episode,
    run_side_by_side,
)
from qgdm_bench.highway.scenarios import make_scenario
from qgdm_bench.highway.vehicles import RandomIV
from qgdm_service.evaluation.rows import CLOCK_COLUMNS
from qgdm_service.evaluation.store import ResultsStore
from qgdm_service.frontend.driver import run_tasks
from qgdm_service.frontend.executor import Job, LocalExecutor, TaskError
from qgdm_service.frontend.service import ServiceOptions
from qgdm_service.service.client import InProcessClient
from qgdm_service.world.schema import DecisionMsg

ROOT = Path(__file__).resolve().parents[2]


def _fixed(maneuver, target_speed, target_lane, target_accel=None):
    """A policy that always asks for the same maneuver (to force an outcome)."""
    if target_accel is None:
        target_accel = -3.0 if maneuver == "decelerate" else 0.0

    def decide(state):
        return DecisionMsg(
            request_id=state.request_id, ego_id=state.ego_id, maneuver=maneuver,
            target_accel=target_accel, target_speed=target_speed,
            target_lane=target_lane, method=state.method, step="fixed", players=[state.ego_id],
            elapsed_us=0.0,
        )  # fmt: skip

    return decide


def test_driving_into_the_end_of_the_acceleration_lane_is_a_collision():
    env = make_scenario("merge-2p")
    record = run_episode(env, _fixed("idle", 15.0, -1), "merge-2p", "fixed", 0, seed=0)
    assert record.outcome == "collision" and env.ego.crashed
    assert env.ego.position[0] > 300.0  # it reached the obstacle at the lane's end
    assert record.decisions == record.steps["fixed"] > 0


@pytest.mark.parametrize(
    ("scenario", "full_throttle", "seeds"),
    [
        ("roundabout-2p", _fixed("accelerate", 12.0, -1, 3.0), range(3)),
        ("merge-2p", _fixed("merge", 20.0, 0, 3.0), range(7, 10)),
    ],
)
def test_an_ego_that_always_accelerates_into_the_iv_collides_with_it(scenario, full_throttle,
                                                                     seeds):  # fmt: skip
    env = make_scenario(scenario)
    crashes = 0
    for seed in seeds:
        record = run_episode(env, full_throttle, scenario, "fixed", seed, seed)
        iv_hit = any(v.crashed for v in env.road.vehicles if isinstance(v, RandomIV))
        assert (record.outcome == "collision") == env.ego.crashed == iv_hit
        crashes += record.collision
    assert crashes >= 1  # the IV is aimed at the conflict point: full throttle meets it


def test_an_ego_that_stops_and_never_merges_is_stuck():
    env = make_scenario("merge-2p")
    record = run_episode(env, _fixed("decelerate", 0.0, -1), "merge-2p", "fixed", 0, seed=0)
    assert record.outcome == "stuck" and not env.ego.crashed
    assert record.duration >= STUCK_TIME


def test_a_merging_ego_switches_to_idm_and_can_succeed():
    env = make_scenario("merge-2p")
    outcomes = set()
    for seed in range(4):
        record = run_episode(env, _fixed("merge", 16.0, 0), "merge-2p", "fixed", seed, seed)
        outcomes.add(record.outcome)
        if record.outcome == "success":
            assert env.merged() and env.ego.longitudinal == "idm"
            assert env.ego.position[0] >= 370.0
    assert "success" in outcomes


def _run(out, episodes, workers=1, seed=3, service=("--in-process",), lockstep=1):
    return main([
        "run", "--scenario", "merge-2p,roundabout-2p", "--method", "qgdm-g,idm",
        "--episodes", str(episodes), "--seed", str(seed), "--workers", str(workers),
        *service, "--lockstep", str(lockstep), "--out", str(out),
    ])  # fmt: skip


def _csv_rows(run, drop=CLOCK_COLUMNS):
    """The stored rows (without the wall-clock columns), keyed by episode."""
    with ResultsStore(run).path.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    key = ("scenario", "method", "episode")
    return {tuple(r[k] for k in key): {k: r[k] for k in r if k not in drop} for r in rows}


def test_a_tiny_run_writes_the_store_resumes_and_reports(tmp_path, capsys):
    out = tmp_path / "run"
    assert _run(out, 2) == 0
    store = ResultsStore(out)
    first = store.path.read_text().splitlines()
    assert len(first) == 1 + 8  # the header, one row per episode
    assert {r.seed for r in store.records()} == {3, 4}
    assert _run(out, 3) == 0
    lines = store.path.read_text().splitlines()
    assert lines[:9] == first and len(lines) == 13
    assert len(store.done()) == 12
    err = capsys.readouterr().err
    assert "merge-2p / idm  1/1" in err and "done in" in err  # a progress line per group
    assert "0 episodes to play" in (_run(out, 3), capsys.readouterr().err)[1]
    assert main(["report", str(out)]) == 0
    table = capsys.readouterr().out
    assert "roundabout-2p" in table and "qgdm-g" in table and "SR % [95% CI]" in table
    assert "McNemar" in table
    for name in ("summary.md", "summary.csv", "cr_sr.png"):
        assert (out / name).stat().st_size > 0


def test_the_same_seed_gives_identical_rows_with_any_number_of_workers(tmp_path):
    assert _run(tmp_path / "serial", 2) == 0
    assert _run(tmp_path / "parallel", 2, workers=2) == 0
    assert _run(tmp_path / "other", 2, seed=4) == 0
    serial = _csv_rows(tmp_path / "serial")
    assert len(serial) == 8 and serial == _csv_rows(tmp_path / "parallel")
    shifted = {
        k: {**v, "seed": str(int(v["seed"]) - 1)} for k, v in _csv_rows(tmp_path / "other").items()
    }
    assert serial != shifted


def test_episodes_side_by_side_give_the_rows_of_one_at_a_time_in_process_and_over_zenoh(tmp_path):
    assert _run(tmp_path / "serial", 5) == 0
    assert _run(tmp_path / "side", 5, lockstep=3) == 0
    assert _run(tmp_path / "zenoh", 5, workers=2, service=("--serve",), lockstep=2) == 0
    serial = _csv_rows(tmp_path / "serial")
    assert len(serial) == 20
    assert _csv_rows(tmp_path / "side") == serial and _csv_rows(tmp_path / "zenoh") == serial
    side = {r.key(): r for r in ResultsStore(tmp_path / "side").records()}
    assert all(r.decisions == 0 or r.decision_ms > 0 for r in side.values())


class WatchedClient:
    """The in-process client, watching the batches in flight: which episodes, how many (as a
    client that overlaps: what the service's client does)."""

    overlaps = True

    def __init__(self) -> None:
        self.local = InProcessClient()
        self.in_flight: list[set[str]] = []
        self.most_in_flight = 0
        self.batches = 0

    def submit_many(self, states):
        episodes = {state.request_id.rsplit(":", 1)[0] for state in states}
        assert len(episodes) == len(states)  # one state per episode in a batch
        assert all(not episodes & other for other in self.in_flight)  # and in one batch only
        self.in_flight.append(episodes)
        self.most_in_flight = max(self.most_in_flight, len(self.in_flight))
        self.batches += 1
        pending = self.local.submit_many(states)
        watched = self

        class Watched:
            def result(self):
                watched.in_flight.remove(episodes)
                return pending.result()

        return Watched()


def test_side_by_side_play_keeps_two_batches_in_flight_and_the_rows_of_one_at_a_time():
    envs = [make_scenario("merge-2p") for _ in range(5)]
    episodes = [(e, 10 + e) for e in range(5)]
    watched = WatchedClient()
    side = run_side_by_side(envs, watched, "merge-2p", "qgdm-g", episodes)
    alone = [run_episode(envs[0], InProcessClient().decide, "merge-2p", "qgdm-g", e, s)
             for e, s in episodes]  # fmt: skip
    assert [_comparable(r) for r in side] == [_comparable(r) for r in alone]
    assert watched.most_in_flight == 2 and not watched.in_flight
    assert watched.batches < sum(r.decisions for r in alone)  # batches of several episodes


def _comparable(record) -> tuple:
    return tuple(getattr(record, f) for f in record.__struct_fields__ if f not in CLOCK_COLUMNS)


def test_a_killed_run_resumes_and_stores_every_episode_exactly_once(tmp_path):
    out = tmp_path / "run"
    args = ["run", "--scenario", "merge-2p", "--method", "qgdm-g,idm", "--episodes", "10",
            "--seed", "0", "--in-process", "--out", str(out)]  # fmt: skip
    path = ResultsStore(out).path
    runner = subprocess.Popen([sys.executable, "-m", "qgdm_bench.cli", *args], cwd=ROOT,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and runner.poll() is None:
            if path.exists() and path.read_text().count("\n") >= 1 + 4:
                break
            time.sleep(0.02)
        assert runner.poll() is None, "the run ended before it could be killed"
        os.kill(runner.pid, signal.SIGKILL)
    finally:
        runner.kill()
        runner.wait()
    stored = len(ResultsStore(out).records())
    assert 4 <= stored < 20
    with path.open("ab") as handle:  # what a kill inside a write leaves: half a line
        handle.write(path.read_bytes().splitlines(keepends=True)[-1][:25])
    assert main(args) == 0
    with path.open(newline="") as handle:
        keys = [(r["method"], int(r["episode"])) for r in csv.DictReader(handle)]
    expected = {(m, e) for m in ("qgdm-g", "idm") for e in range(10)}
    assert len(keys) == 20 and set(keys) == expected


@pytest.mark.parametrize(
    "args",
    [
        ["--scenario", "nowhere"],
        ["--method", "best"],
        ["--sim-hz", "10", "--policy-hz", "3"],
        ["--lockstep", "0"],
    ],
)
def test_bad_arguments_are_one_readable_line(tmp_path, capsys, args):
    code = main(["run", "--in-process", "--out", str(tmp_path), "--episodes", "1", *args])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("qgdm-bench run: error:") and err.count("\n") == 1


def test_no_service_is_a_readable_error(tmp_path, capsys):
    code = main(["run", "--connect", "tcp/127.0.0.1:9", "--timeout", "0.2", "--episodes", "1",
                 "--out", str(tmp_path)])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "no qgdm serve replica reachable" in err


def test_report_of_an_empty_run_is_a_readable_error(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "no episodes stored" in capsys.readouterr().err


def test_a_rejected_world_state_stops_the_run_with_a_readable_error(tmp_path):
    settings = RunSettings(scenarios=("merge-2p",), methods=("best",), episodes=1)
    job = Job(settings, ServiceOptions(in_process=True), make_player)
    with pytest.raises(TaskError, match=r"merge-2p / best / episode 0: unknown_method"):
        run_tasks(ResultsStore(tmp_path), job, settings.tasks(), LocalExecutor())
    assert ResultsStore(tmp_path).records() == []


def test_scenarios_lists_every_scenario(capsys):
    assert main(["scenarios"]) == 0
    lines = [line.split() for line in capsys.readouterr().out.splitlines()]
    names = ["merge-2p", "merge-3p", "roundabout-2p", "roundabout-3p", "highway", "highway-paper"]
    assert [line[0] for line in lines] == names
    assert [line[-1] for line in lines] == [f"qgdm/{name}-v0" for name in names]  # Gymnasium ids
