"""Episode outcomes and the resumable run, on real highway-env episodes."""

import json

import pytest

from clients.cli import main
from clients.highway.runner import STUCK_TIME, EpisodeError, RunSettings, run, run_episode
from clients.highway.scenarios import make_scenario
from qgdm_service.evaluation.store import ResultsStore
from qgdm_service.world.schema import DecisionMsg


def _fixed(maneuver, target_speed, target_lane):
    """A policy that always asks for the same maneuver (to force an outcome)."""

    def decide(state):
        return DecisionMsg(
            request_id=state.request_id, ego_id=state.ego_id, maneuver=maneuver,
            target_accel=-3.0 if maneuver == "decelerate" else 0.0, target_speed=target_speed,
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


def test_a_standing_ego_is_stuck():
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


def _run(out, episodes, workers=1):
    return main([
        "run", "--scenario", "merge-2p,roundabout-2p", "--method", "qgdm-g,idm",
        "--episodes", str(episodes), "--seed", "3", "--workers", str(workers),
        "--in-process", "--out", str(out),
    ])  # fmt: skip


def test_a_tiny_run_writes_the_store_resumes_and_reports(tmp_path, capsys):
    out = tmp_path / "run"
    assert _run(out, 2) == 0
    store = ResultsStore(out)
    first = store.path.read_text().splitlines()
    assert len(first) == 8
    assert {json.loads(line)["seed"] for line in first} == {3, 4}
    assert _run(out, 3) == 0
    lines = store.path.read_text().splitlines()
    assert lines[:8] == first and len(lines) == 12
    assert len(store.done()) == 12
    assert "0 episode(s) to play" in (_run(out, 3), capsys.readouterr().err)[1]
    assert main(["report", str(out)]) == 0
    table = capsys.readouterr().out
    assert "roundabout-2p" in table and "qgdm-g" in table and "SR [95% CI]" in table
    assert (out / "summary.json").exists() and (out / "cr_sr.png").stat().st_size > 0


def test_parallel_workers_match_a_serial_run(tmp_path):
    assert _run(tmp_path / "serial", 2) == 0
    assert _run(tmp_path / "parallel", 2, workers=2) == 0

    def outcomes(run):
        return {r.key(): (r.outcome, r.duration, r.decisions) for r in ResultsStore(run).records()}

    assert outcomes(tmp_path / "serial") == outcomes(tmp_path / "parallel")


@pytest.mark.parametrize(
    "args",
    [
        ["--scenario", "nowhere"],
        ["--method", "best"],
        ["--sim-hz", "10", "--policy-hz", "3"],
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
    with pytest.raises(EpisodeError, match=r"merge-2p / best / episode 0: unknown_method"):
        run(settings, ResultsStore(tmp_path))
    assert ResultsStore(tmp_path).records() == []


def test_scenarios_lists_every_scenario(capsys):
    assert main(["scenarios"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert names == ["merge-2p", "merge-3p", "roundabout-2p", "roundabout-3p", "highway"]
