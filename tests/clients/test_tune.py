"""`qgdm-bench tune`: the study file, the search space as circuits, the objective, a real run."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import msgspec
import numpy as np
import optuna
import pytest

from qgdm_bench.highway.scenarios import SCENARIOS
from qgdm_bench.tune import Rows, add_parser, play, read_study, score, share
from qgdm_bench.tune_report import against, best_table, training_front
from qgdm_bench.tune_space import (
    Family,
    StudyError,
    eu_decider,
    quantum_override,
    suggest,
    tuned_decider,
)
from qgdm_service.engine import Game, circuit_spec, solve
from qgdm_service.frontend.sharing import reached_step_3
from qgdm_service.world.schema import WorldState

ROOT = Path(__file__).resolve().parents[2]
STUDY = ROOT / "campaigns" / "study.toml"
MERGE_3P = Family("merge-3p", (2, 2, 2), 1)
HIGHWAY = Family("highway", (3, 3), 1)


def test_the_shipped_study_keeps_training_and_evaluation_seeds_apart():
    study = read_study(STUDY)
    assert set(study.training).isdisjoint(study.evaluation)
    assert set(study.training).isdisjoint(range(1000)) and set(study.evaluation).isdisjoint(
        range(1000)
    )  # nor the campaign's seeds
    assert {f.scenario for f in study.families} <= set(SCENARIOS)
    assert study.base_method == "qgdm-g" and "qgdm-g" in study.compare


def test_overlapping_seeds_are_refused(tmp_path):
    text = STUDY.read_text().replace("seed = 200000", "seed = 100010")
    (tmp_path / "s.toml").write_text(text)
    with pytest.raises(StudyError, match="overlap evaluation seeds"):
        read_study(tmp_path / "s.toml")


def test_an_unknown_method_or_eu_mode_is_refused(tmp_path):
    for bad in ('"qgdm-x"', '"qgdm-g/marginal"'):
        text = STUDY.read_text().replace('"cor-mp"]', f"{bad}]")
        (tmp_path / "s.toml").write_text(text)
        with pytest.raises(StudyError, match="unknown"):
            read_study(tmp_path / "s.toml")


def test_a_family_may_play_the_first_episodes_only(tmp_path):
    study = read_study(STUDY)
    highway = next(f for f in study.families if f.scenario == "highway")
    assert study.training_of(highway) == study.training[: highway.training_episodes]
    assert len(study.evaluation_of(highway)) == highway.evaluation_episodes < 1000
    merge = next(f for f in study.families if f.scenario == "merge-3p")
    assert study.evaluation_of(merge) == study.evaluation
    assert study.compare_of(merge) == study.compare
    roundabout = next(f for f in study.families if f.scenario == "roundabout-2p")
    assert set(study.compare_of(roundabout)) < set(study.compare)
    text = STUDY.read_text().replace("evaluation_episodes = 200", "evaluation_episodes = 5000")
    (tmp_path / "s.toml").write_text(text)
    with pytest.raises(StudyError, match="highway may play 1 to 1000"):
        read_study(tmp_path / "s.toml")


def test_a_missing_key_is_named(tmp_path):
    (tmp_path / "s.toml").write_text('output = "x"\n')
    with pytest.raises(StudyError, match="missing or bad key"):
        read_study(tmp_path / "s.toml")


def test_a_basis_state_keeps_the_first_players_bits_in_a_smaller_game():
    config = {"gamma": 0.5, "op0": "H", "op1": "U", "theta1": 1.0, "op2": "Z", "psi0": "4",
              "encoding": "binary"}  # fmt: skip
    full = quantum_override(config, MERGE_3P, (2, 2, 2))
    assert full["operators"] == [{"gate": "H"}, {"theta": 1.0}, {"gate": "Z"}]
    assert full["psi0"] == [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]  # |100>: the ego's bit set
    two = quantum_override(config, MERGE_3P, (2, 2))
    assert two["operators"] == full["operators"][:2] and two["psi0"] == [0.0, 0.0, 1.0, 0.0]
    with pytest.raises(StudyError):
        quantum_override(config, MERGE_3P, (2, 2, 2, 2))


def test_every_suggested_circuit_is_one_the_engine_accepts():
    sampler = optuna.samplers.RandomSampler(seed=3)
    for family in (MERGE_3P, HIGHWAY):
        study = optuna.create_study(sampler=sampler)
        for _ in range(40):
            trial = study.ask()
            suggest(trial, family)
            for n in range(1, len(family.shape) + 1):
                shape = family.shape[:n]
                spec = circuit_spec("qgdm-g", shape, quantum_override(trial.params, family, shape))
                spec.check_shape(shape)
            study.tell(trial, 0.0)
    assert 0.0 <= trial.params["gamma"] <= math.pi / 2


def test_the_objective_ranks_every_safe_circuit_above_every_unsafe_one():
    assert score(0.02, 0.60, bound=0.02) == 0.60
    assert score(0.04, 0.99, bound=0.02) == pytest.approx(-0.02)
    assert score(0.03, 0.99, 0.02) > score(0.06, 0.99, 0.02)
    assert score(0.0, 0.0, 0.0) > score(0.01, 1.0, 0.0)


def test_kept_rows_of_another_circuit_are_played_again(tmp_path):
    rows = Rows(tmp_path / "episodes.jsonl")
    rows.add("tuned", [{"seed": 1, "outcome": "success"}], {"config": {"gamma": 0.5}})
    rows.add("cg-ms", [{"seed": 1, "outcome": "success"}])
    again = Rows(tmp_path / "episodes.jsonl")  # read back from the file
    assert again.missing("tuned", range(1, 3), {"gamma": 0.5}) == [2]
    assert again.missing("tuned", range(1, 3), {"gamma": 0.25}) == [1, 2]
    assert again.missing("cg-ms", range(1, 3)) == [2]


def test_the_tuned_decider_plays_its_circuit_at_step_3_only():
    state = msgspec.json.decode(
        (ROOT / "examples" / "world" / "roundabout-3p.json").read_bytes(), type=WorldState
    )
    config = {"gamma": 0.0, "op0": "I", "op1": "I", "op2": "I", "psi0": "7", "encoding": "binary"}
    decision = tuned_decider(config, MERGE_3P)(state)
    assert decision.step == "expected_utility"
    assert np.array(decision.joint_probabilities)[1, 1, 1] == 1.0  # |111>: everyone's action 1
    assert decision.maneuver == "decelerate"
    # The same circuit through the engine directly: identical ego action.
    u = np.array(decision.game.payoffs)
    direct = solve(Game.create(u), "qgdm-g", quantum_override(config, MERGE_3P, (2, 2, 2)))
    assert direct.action == 1


def test_a_real_study_runs_and_resumes(tmp_path, capsys):
    text = f"""
output = "{tmp_path / "out"}"
baselines = ["cor-mp"]
compare = ["qgdm-g/conditional"]
workers = 1
trials = 1
[training]
seed = 100000
episodes = 1
[evaluation]
seed = 200000
episodes = 1
[[family]]
scenario = "merge-2p"
shape = [2, 2]
"""
    (tmp_path / "s.toml").write_text(text)
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers())
    args = parser.parse_args(["tune", str(tmp_path / "s.toml")])
    assert args.func(args) == 0
    folder = tmp_path / "out" / "merge-2p"
    rows = (folder / "episodes.jsonl").read_text().splitlines()
    labels = sorted(json.loads(line)["label"] for line in rows)
    assert labels == ["qgdm-g", "qgdm-g/conditional", "train:cor-mp", "train:qgdm-g", "tuned"]
    trials = json.loads((folder / "trials.json").read_text())["trials"]
    assert len(trials) == 1 and set(trials[0]) == {"score", "cr", "sr", "config"}
    assert "| tuned | 1 |" in (folder / "summary.md").read_text()
    assert {"search.png", "search.svg", "cr_vs_sr.png", "cr_vs_sr.svg"} <= {
        p.name for p in folder.iterdir()
    }
    assert args.func(args) == 0  # everything done: nothing is played again
    assert (folder / "episodes.jsonl").read_text().splitlines() == rows
    assert "| qgdm-g/conditional | 1 |" in capsys.readouterr().out
    kept = [line for line in rows if json.loads(line)["label"] != "qgdm-g/conditional"]
    (folder / "episodes.jsonl").write_text("\n".join(kept) + "\n")
    report = parser.parse_args(["tune", str(tmp_path / "s.toml"), "--report"])
    assert report.func(report) == 0  # plays nothing: the unplayed method is named, left out
    assert (folder / "episodes.jsonl").read_text().splitlines() == kept
    summary = (folder / "summary.md").read_text()
    assert "| tuned | 1 |" in summary and "| qgdm-g/conditional |" not in summary
    assert "(left out): qgdm-g/conditional" in summary
    trained = [line for line in kept if json.loads(line)["label"].startswith("train:")]
    (folder / "episodes.jsonl").write_text("\n".join(trained) + "\n")
    assert report.func(report) == 0  # the search without its evaluation: reported alone
    assert "Not evaluated yet." in (folder / "summary.md").read_text()


TIMING = ("decision_ms", "decision_p50_ms", "decision_p99_ms", "wall_s", "method")


def test_an_episode_without_step_3_is_the_same_for_every_game_method():
    """What lets the study share such episodes instead of playing them again."""
    seeds = range(100000, 100004)  # 100000 and 100003 never reach step 3 in merge-3p
    base = {r["seed"]: r for r in play("merge-3p", "qgdm-g", seeds, None)}
    free = [s for s, r in base.items() if not reached_step_3(r)]
    assert free and len(free) < len(seeds)
    circuit = {"gamma": 1.2, "op0": "X", "op1": "H", "op2": "U", "theta2": 2.0, "psi0": "5",
               "encoding": "binary"}  # fmt: skip
    players = {
        **{m: None for m in ("go", "qgdm-u", "cg-qre", "cg-ms", "cg-epd", "cg-ne", "qgdm-a")},
        "qgdm-g/conditional": eu_decider("conditional"),
        "tuned": tuned_decider(circuit, MERGE_3P),
    }
    for name, decider in players.items():
        method = "qgdm-g" if name in ("tuned", "qgdm-g/conditional") else name
        for row in play("merge-3p", method, free, decider):
            strip = lambda r: {k: v for k, v in r.items() if k not in TIMING}  # noqa: E731
            assert strip(row) == strip(base[row["seed"]]), name


def test_sharing_copies_only_step_3_free_episodes_of_game_methods(tmp_path):
    rows = Rows(tmp_path / "episodes.jsonl")
    free = {"seed": 1, "outcome": "success", "steps": {"dominant": 5}, "fallbacks": 0}
    third = {"seed": 2, "outcome": "collision", "steps": {"expected_utility": 1}, "fallbacks": 0}
    fell_back = {"seed": 3, "outcome": "success", "steps": {"dominant": 4}, "fallbacks": 1}
    rows.add("qgdm-g", [{**r, "method": "qgdm-g"} for r in (free, third, fell_back)])
    share(rows, "tuned", "qgdm-g", range(1, 4), {"gamma": 0.5}, reference="qgdm-g")
    share(rows, "qgdm-g/conditional", "qgdm-g/conditional", range(1, 4), None, "qgdm-g")
    share(rows, "cor-mp", "cor-mp", range(1, 4), None, reference="qgdm-g")
    again = Rows(tmp_path / "episodes.jsonl")
    assert again.missing("tuned", range(1, 4), {"gamma": 0.5}) == [2, 3]
    assert again.rows[("tuned", 1)]["shared"] == "qgdm-g"
    assert again.rows[("qgdm-g/conditional", 1)]["method"] == "qgdm-g"
    assert again.missing("cor-mp", range(1, 4)) == [1, 2, 3]  # its own game: never shared


def test_the_best_table_lists_the_best_and_the_training_front():
    trials = [
        {"score": 0.7, "cr": 0.0, "sr": 0.7, "config": {"gamma": 0.1, "op0": "H", "op1": "U",
         "theta1": 0.5, "op2": "Z", "psi0": "6", "encoding": "binary"}},
        {"score": -0.02, "cr": 0.02, "sr": 0.9, "config": {"gamma": 1.0, "op0": "I",
         "op1": "X", "op2": "Y", "psi0": "epd", "encoding": "binary"}},
        {"score": 0.6, "cr": 0.0, "sr": 0.6, "config": {"gamma": 1.0, "op0": "I",
         "op1": "X", "op2": "Y", "psi0": "epd", "encoding": "binary"}},
    ]  # fmt: skip
    assert training_front(trials) == [0, 1]
    table = best_table(trials, MERGE_3P, 50)
    assert len(table) == 2 + 3
    assert (
        "| 1 | 0.700 | 0.0 [0.0, 7.1] | 70.0 [56.2, 80.9] | yes | 0.100 | H, U(0.500), Z |"
        in (table[2])
    )
    assert "\\|110⟩" in table[2] and "equal superposition" in table[3]


def test_the_adaptive_table_pairs_every_method_against_it():
    outcomes = {"tuned": ["success", "collision", "success"], "qgdm-a": ["success"] * 3,
                "cg-ms": ["timeout", "success", "success"]}  # fmt: skip
    evaluation = {m: [{"outcome": o} for o in group] for m, group in outcomes.items()}
    lines = against("qgdm-a", evaluation)
    assert lines[0].startswith("qgdm-a against each") and lines[4].startswith("| qgdm-a | 3 |")
    assert "| tuned | 3 | 1 |" in lines[5] and "0 / 1, p = 1 | 1 / 0, p = 1 |" in lines[5]
    assert "| cg-ms | 3 | 0 |" in lines[6] and "0 / 0, p = 1 | 1 / 0, p = 1 |" in lines[6]
