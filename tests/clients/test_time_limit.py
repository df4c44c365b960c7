"""`--time-limit`: an episode's time limit as a run setting, on real highway-env episodes.

An episode is deterministic and the limit only ends it, so a run at a longer limit plays every
episode that ended before the shorter one into the same row: one run at 120 s gives the success
rates at 30, 60 and 120 s (docs/results.md, the time-limit check).
"""

import pytest

from qgdm_bench.cli import build_parser, campaign_plan, main
from qgdm_bench.highway.episode import RunSettings, make_player
from qgdm_bench.highway.scenarios import make_scenario
from qgdm_service.evaluation.rows import CLOCK_COLUMNS
from qgdm_service.evaluation.store import ResultsStore, to_row
from qgdm_service.frontend.campaign import load_campaign
from qgdm_service.frontend.executor import Task
from qgdm_service.frontend.service import ServiceOptions, open_client

SCENARIO, METHOD = "roundabout-3p", "cg-ms"
EPISODES = 9
"""Seeds 0-8 of roundabout-3p x cg-ms end in success, stuck, collision and two timeouts (0, 6)
at the scenario's 30 s."""


def _rows(time_limit: float | None) -> list[dict[str, str]]:
    settings = RunSettings((SCENARIO,), (METHOD,), EPISODES, time_limit=time_limit)
    with open_client(ServiceOptions(in_process=True)) as client:
        play = make_player(settings, client)
        rows = [to_row(play(task)[0]) for task in settings.tasks()]
    return [{k: v for k, v in row.items() if k not in CLOCK_COLUMNS} for row in rows]


def test_a_longer_limit_plays_every_episode_that_ended_before_the_shorter_one_identically():
    short, long = _rows(None), _rows(120.0)
    outcomes = {row["outcome"] for row in short}
    assert {"success", "timeout", "collision"} <= outcomes  # the draw covers the cases
    for at_30, at_120 in zip(short, long, strict=True):
        if at_30["outcome"] == "timeout":
            assert float(at_30["duration"]) == pytest.approx(30.0)
            assert float(at_120["duration"]) > 30.0  # it played on
            assert at_120["outcome"] != "timeout" or float(at_120["duration"]) == 120.0
        else:
            assert at_120 == at_30


def test_a_short_limit_ends_every_longer_episode_as_a_timeout_at_the_limit():
    env = make_scenario(
        SCENARIO, RunSettings((SCENARIO,), (METHOD,), 1, time_limit=10).env_config()
    )
    assert env.config["time_limit"] == 10.0
    for short, full in zip(_rows(10.0), _rows(None), strict=True):
        if float(full["duration"]) <= 10.0:
            assert short == full
        else:
            assert short["outcome"] == "timeout" and float(short["duration"]) == pytest.approx(10)


@pytest.mark.parametrize("value", ["0", "-5", "nan", "inf"])
def test_a_time_limit_that_is_not_a_positive_number_is_a_clear_error(value, tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "--scenario", SCENARIO, "--method", "idm", "--episodes", "1",
                 "--in-process", "--time-limit", value, "--out", str(out)])  # fmt: skip
    assert code != 0
    err = capsys.readouterr().err
    assert "qgdm-bench run: error: --time-limit must be a positive number of seconds" in err
    assert "Traceback" not in err and not (out / "episodes.csv").exists()


def test_the_time_limit_is_part_of_the_identity_and_the_default_identity_is_unchanged(
    tmp_path, capsys
):
    assert "time_limit" not in RunSettings((SCENARIO,), (METHOD,), 1).identity()
    out = tmp_path / "run"
    argv = ["run", "--scenario", SCENARIO, "--method", "idm", "--episodes", "1", "--in-process",
            "--quiet", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    capsys.readouterr()
    assert main([*argv, "--time-limit", "120", "--episodes", "2"]) != 0  # 30 s rows: refused
    err = capsys.readouterr().err
    assert "time_limit: stored None, this run 120.0" in err
    assert len(ResultsStore(out).records()) == 1
    other = tmp_path / "long"
    assert main([*argv[:-1], str(other), "--time-limit", "120"]) == 0
    assert ResultsStore(other).identity()["time_limit"] == 120.0
    assert main([*argv[:-1], str(other), "--time-limit", "120", "--episodes", "2"]) == 0  # resumes
    assert [r.episode for r in ResultsStore(other).records()] == [0, 1]


def test_the_campaign_key_time_limit_sets_the_runs_time_limit(tmp_path):
    path = tmp_path / "limits.toml"
    path.write_text(
        'front_end = "qgdm-bench"\noutput = "out"\n[defaults]\nmethod = ["idm"]\n'
        'time-limit = 120\n[[run]]\nscenario = ["merge-2p"]\nepisodes = 2\n'
    )
    (play,) = campaign_plan(load_campaign(path))
    assert play.settings.time_limit == 120.0
    assert play.settings.tasks() == [Task("merge-2p", "idm", 0), Task("merge-2p", "idm", 1)]
    assert build_parser().parse_args(["run", "--out", "x"]).time_limit is None
