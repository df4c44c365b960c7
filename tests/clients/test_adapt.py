"""qgdm-bench adapt: a tiny real training run writes a valid table and resumes, with the same
table whatever the executor's workers; the acceptance rule needs a margin and both halves; the
campaign file is checked (no evaluation seeds); the candidates are circuits of the paper's
family."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest

from qgdm_bench.adapt import Ascent, read_campaign, run, table_file
from qgdm_bench.adapt_play import candidate_circuits
from qgdm_bench.tune_space import StudyError
from qgdm_service.engine.sources import circuit_spec
from qgdm_service.frontend.executor import LocalExecutor
from qgdm_service.world.adaptive import load_table, parse_table

CAMPAIGN = """
output = "{out}"
table = "{table}"
baselines = ["cg-ms"]
margin = 0.0
families = ["roundabout-2p"]
workers = 1
[edges]
go_vs_go = [0.2, 0.4, 0.6]
go_worst = [0.3]
[training]
seed = {seed}
episodes = {episodes}
"""


def campaign_file(tmp_path: Path, seed: int = 100000, episodes: int = 3, **extra) -> Path:
    path = tmp_path / "adapt.toml"
    text = CAMPAIGN.format(out=tmp_path / "out", table=tmp_path / "table.json", seed=seed,
                           episodes=episodes)  # fmt: skip
    path.write_text(text + "".join(f"{k} = {json.dumps(v)}\n" for k, v in extra.items()))
    return path


MERGE_CONTEXT = "merge:2x2x2:go_vs_go0,go_worst0"


def test_a_tiny_training_run_writes_a_valid_table_and_resumes(tmp_path, capsys):
    campaign = read_campaign(campaign_file(tmp_path))
    merge = {"name": "yield-1", "quantum": candidate_circuits(3)["yield-1"]}
    merge_report = {"seeds": [1, 2]}
    campaign.table.write_text(json.dumps({  # a merge run's table: kept beside this one's
        "format": "qgdm-a", "version": 2, "edges": campaign.edges,
        "table": {MERGE_CONTEXT: merge}, "training": {"families": {"merge-3p": merge_report}},
    }))  # fmt: skip
    data = run(campaign, LocalExecutor())
    table = load_table(campaign.table)
    assert json.loads(campaign.table.read_text()) == data
    assert set(table.circuits) == set(data["table"]) and data["table"][MERGE_CONTEXT] == merge
    assert data["training"]["families"]["merge-3p"] == merge_report
    assert all(k == MERGE_CONTEXT or k.startswith("roundabout:2x2") for k in data["table"])
    report = data["training"]["families"]["roundabout-2p"]
    assert report["seeds"] == [100000, 100002] and set(report["baselines"]) == {"cg-ms"}
    assert report["visits"] and all(n >= 1 for n in report["visits"].values())
    assert len(report["fold_bounds_cr"]) == 2
    episodes = campaign.output / "roundabout-2p" / "episodes.jsonl"
    played = episodes.read_text().count("\n")
    assert played >= 3
    assert "roundabout-2p: table written" in capsys.readouterr().out
    assert run(campaign, LocalExecutor()) == data  # every episode kept: nothing new is played
    assert episodes.read_text().count("\n") == played


def test_the_table_does_not_depend_on_the_workers(tmp_path):
    """Two workers (a spawned pool, results in completion order) learn the one worker's table."""
    (tmp_path / "one").mkdir(), (tmp_path / "two").mkdir()
    alone = read_campaign(campaign_file(tmp_path / "one", episodes=4))
    pool = read_campaign(campaign_file(tmp_path / "two", episodes=4))
    one, two = run(alone, LocalExecutor(1)), run(pool, LocalExecutor(2))
    assert one["table"] == two["table"]
    assert one["training"]["families"] == two["training"]["families"]


def test_a_change_must_win_by_the_margin_and_lose_on_neither_half():
    ascent = Ascent({}, {}, ([0], [1]), (0.0, 0.0, 0.0), min_gain=0.01, candidates=("preset",))
    assert ascent.wins((0.52, 0.5, 0.54), (0.5, 0.5, 0.5))
    assert not ascent.wins((0.505, 0.5, 0.51), (0.5, 0.5, 0.5))  # below the margin
    assert not ascent.wins((0.6, 0.49, 0.71), (0.5, 0.5, 0.5))  # one half loses
    assert not ascent.wins((0.5, 0.5, 0.5), (0.5, 0.5, 0.5))


def test_the_table_file_writes_what_a_key_would_not_play_anyway(tmp_path):
    """A default equal to the preset, or an exception equal to its default, is left out; a preset
    exception to another default is written (as null) and the file validates."""
    campaign = read_campaign(campaign_file(tmp_path))
    table = {"roundabout:2x2": "yield-1", "roundabout:2x2:go_vs_go0,go_worst0": "yield-1",
             "roundabout:2x2:go_vs_go1,go_worst0": "preset", "merge:2x2x2": "preset"}  # fmt: skip
    data = table_file(campaign, table, {})
    assert set(data["table"]) == {"roundabout:2x2", "roundabout:2x2:go_vs_go1,go_worst0"}
    assert data["table"]["roundabout:2x2:go_vs_go1,go_worst0"] == {
        "name": "preset",
        "quantum": None,
    }
    parse_table(data)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"seed": 200000}, "nothing is tuned on them"),
        ({"seed": 199999, "episodes": 2}, "training seeds"),
        ({"episodes": 0}, "training seeds"),
    ],
)
def test_a_campaign_on_evaluation_seeds_is_refused(tmp_path, kwargs, words):
    with pytest.raises(StudyError, match=words):
        read_campaign(campaign_file(tmp_path, **kwargs))


def test_a_campaign_with_unknown_names_is_refused(tmp_path):
    path = campaign_file(tmp_path)
    path.write_text(path.read_text().replace('"roundabout-2p"', '"nowhere"'))
    with pytest.raises(StudyError, match="nowhere"):
        read_campaign(path)


def test_a_campaign_with_an_unknown_candidate_is_refused(tmp_path):
    path = campaign_file(tmp_path)
    path.write_text('candidates = ["preset", "yield-2"]\n' + path.read_text())
    with pytest.raises(StudyError, match="yield-2"):
        read_campaign(path)


def test_a_campaign_missing_a_key_is_refused(tmp_path):
    path = campaign_file(tmp_path)
    path.write_text(path.read_text().replace('baselines = ["cg-ms"]\n', ""))
    with pytest.raises(StudyError, match="baselines"):
        read_campaign(path)


@pytest.mark.parametrize("players", [2, 3])
def test_the_candidates_are_the_preset_and_circuits_of_the_paper_family(players):
    candidates = candidate_circuits(players)
    assert candidates["preset"] is None
    shape = (2,) * players
    for name, quantum in candidates.items():
        if quantum is None:
            continue
        spec = circuit_spec("qgdm-g", shape, quantum)
        spec.check_shape(shape)
        ego = spec.operators[0].theta
        if name.startswith("yield-"):  # U(theta) on |0>: the ego yields with sin^2(theta / 2)
            assert math.sin(ego / 2) ** 2 == pytest.approx(float(name.removeprefix("yield-")))


def test_the_shipped_table_is_what_a_roundabout_2p_run_writes_beside_the_carried_families(
    tmp_path,
):
    """v2 trained roundabout-2p only; merge-3p's and roundabout-3p's entries and reports are
    v1's, carried. A run of roundabout-2p alone (its learned default, its report) keeps them:
    it writes the shipped file, byte for byte."""
    from qgdm_bench.adapt import learned_elsewhere, write_table
    from qgdm_service.world.adaptive import TABLE_FILE

    shipped = TABLE_FILE.read_text()
    families = json.loads(shipped)["training"]["families"]
    assert {f: r.get("table") for f, r in families.items()} == {
        "merge-3p": "qgdm-a.v1", "roundabout-3p": "qgdm-a.v1", "roundabout-2p": None,
    }  # fmt: skip
    campaign = read_campaign(Path("campaigns/adaptive.toml"))
    copy = tmp_path / TABLE_FILE.name
    copy.write_text(shipped)
    campaign = dataclasses.replace(campaign, table=copy)
    table, frozen = learned_elsewhere(campaign, ("roundabout-2p",))
    assert "roundabout:2x2" not in frozen  # the run may still learn its own default
    write_table(campaign, {**table, "roundabout:2x2": "yield-0.5"},
                {"roundabout-2p": families["roundabout-2p"]})  # fmt: skip
    assert copy.read_text() == shipped


def carried_family_states(family: str, seeds: tuple[int, ...]) -> list:
    """Every state qgdm-a (the shipped table) decided in real held-out episodes of ``family``."""
    from qgdm_bench.highway.episode import run_episode
    from qgdm_bench.highway.scenarios import make_scenario
    from qgdm_service.world.decide import decide

    env, states = make_scenario(family), []

    def record(state):
        states.append(state)
        return decide(state)

    for seed in seeds:
        run_episode(env, record, family, "qgdm-a", seed - 200000, seed)
    return states


@pytest.mark.parametrize(
    ("family", "seeds"),
    [("merge-3p", (200007, 200011)), ("roundabout-3p", (200000, 200003))],
)
def test_qgdm_a_v2_decides_as_v1_in_the_families_it_carries(family, seeds):
    """In merge-3p and roundabout-3p every game state of real episodes gets v1's decision (v1's
    circuit inside qgdm-g), except the roundabout's 2-player games: v2 retrained those, and
    they play its 2x2 default (the uniform joint) in every roundabout family."""
    import msgspec
    import numpy as np

    from qgdm_service.world.adaptive import BASE_METHOD, TABLE_FILE, shipped_table
    from qgdm_service.world.decide import decide

    v1_file = TABLE_FILE.parent / "qgdm-a.v1.json"
    v1, v1_raw, v2 = load_table(v1_file), json.loads(v1_file.read_text()), shipped_table()
    states, learned, changed = carried_family_states(family, seeds), 0, 0
    for state in states:
        got = decide(state)
        u = np.array(got.game.payoffs) if got.game else None
        if u is not None and u.shape == (2, 2, 2) and state.scenario == "roundabout":
            assert v2.circuit(state.scenario, u) == v2.circuits["roundabout:2x2"]
            continue
        entry = v1_raw["table"].get(v1.context(state.scenario, u), {}) if u is not None else {}
        params = {**state.params, **({"quantum": entry["quantum"]} if entry else {})}
        learned += bool(entry) and got.step == "expected_utility"
        want = decide(msgspec.structs.replace(state, method=BASE_METHOD, params=params))
        for field in ("maneuver", "target_accel", "target_lane", "step", "expected_utility"):
            assert getattr(got, field) == getattr(want, field), (state.request_id, field)
        paper = decide(msgspec.structs.replace(state, method=BASE_METHOD))
        changed += got.maneuver != paper.maneuver
    assert len(states) >= 20 and learned >= 2, (len(states), learned)
    assert changed > 0, "v1's circuits never changed qgdm-g's maneuver: the test shows nothing"
