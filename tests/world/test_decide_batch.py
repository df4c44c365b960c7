"""A batch's games share the payoff passes: every payoff and every decision must come out bit
for bit as the state alone gets it, whatever the batch mixes (scenarios, methods, parameters
that sample time differently, lane changes with and without an entry acceleration)."""

from __future__ import annotations

import json
import random
from pathlib import Path

import msgspec
import numpy as np
import pytest

from qgdm_service.engine import Budget
from qgdm_service.world import prediction
from qgdm_service.world.decide import COST_LIMIT_MS, decide, decide_many
from qgdm_service.world.errors import WorldError
from qgdm_service.world.games.registry import build_game
from qgdm_service.world.methods import METHODS
from qgdm_service.world.params import parse_params
from qgdm_service.world.payoffs import payoff_array, payoff_arrays
from qgdm_service.world.schema import DecisionMsg, WorldState

DATA = json.loads((Path(__file__).parent / "data" / "decide_expected.json").read_text())
STATES = [msgspec.convert(case["state"], WorldState) for case in DATA["cases"]]
VARIANTS = [
    {},
    {"steps": 10},
    {"players": 3},
    {"safe_gap": 5.0, "ttc_ref": 2.0},
    {"lane_change_profile": [[0.0, 0.0], [1.0, 0.3], [2.5, 1.0]]},
    {"desired_speed": 30.0, "weights": {"safety": 0.5}},
    {"apriori_lane": 1, "waited": 3.0},
]
"""Parameters that change the passes a game joins, or the constants it carries through one
(the objective: a priori lanes, urgency)."""


def games() -> list[tuple[object, object]]:
    """Every recorded state's game (plain and COR-MP's), under every variant, shuffled."""
    items = []
    for state in STATES:
        for variant in VARIANTS:
            try:
                params = parse_params(variant)
                for keep in (False, True):
                    items.append((build_game(state, params, keep_speed=keep), params))
            except WorldError:
                continue
    random.Random(3).shuffle(items)
    return items


def test_payoffs_of_a_batch_are_those_of_each_game_alone_bit_for_bit():
    items = games()
    assert len(items) > 1000
    alone = [payoff_array(game, params) for game, params in items]
    for size in (2, 7, 50, len(items)):
        for start in range(0, len(items), size):
            together = payoff_arrays(items[start : start + size])
            for got, want in zip(together, alone[start : start + size], strict=True):
                assert got.shape == want.shape and got.tobytes() == want.tobytes()


def test_a_pass_is_split_where_it_would_outgrow_the_caches(monkeypatch):
    items = games()[:60]
    alone = [payoff_array(game, params) for game, params in items]
    passes = []
    real = prediction._predict_pass
    monkeypatch.setattr(prediction, "_predict_pass", lambda i, t: passes.append(i) or real(i, t))
    together = payoff_arrays(items)
    assert len(passes) > 1 and sum(map(len, passes)) == len(items)
    for got, want in zip(together, alone, strict=True):
        assert got.tobytes() == want.tobytes()


def comparable(outcome: DecisionMsg | Exception) -> object:
    """A decision without its timing, or an error's code and path."""
    if isinstance(outcome, WorldError):
        return (outcome.code, outcome.path)
    if isinstance(outcome, Exception):
        return repr(outcome)
    out = msgspec.to_builtins(outcome)
    out.pop("elapsed_us")
    return json.dumps(out)  # floats by their shortest repr: equal strings, equal bits


def unhurried() -> Budget:
    """The service's cost limit without its 0.2 s deadline: this batch of 141 searches takes
    about 15 ms, but a pause of the test process once stopped cg-ms's 56th search at the shared
    deadline in CI (a full garbage collection of a process that imported what the suite imports
    takes 110-120 ms here; the machine's other jobs add theirs)."""
    return Budget(60.0, COST_LIMIT_MS)


@pytest.mark.parametrize("method", [m for m in METHODS if m != "cg-qre"])
def test_decide_many_decides_each_state_as_decide_does(method):
    states = [msgspec.structs.replace(s, method=method) for s in STATES]
    alone = []
    for state in states:
        try:
            alone.append(comparable(decide(state, unhurried())))
        except Exception as exc:
            alone.append(comparable(exc))
    together = decide_many(states, unhurried())
    assert [comparable(o) for o in together] == alone
    assert all(o.elapsed_us > 0 for o in together if isinstance(o, DecisionMsg))


def test_a_bad_state_in_a_batch_spoils_none_of_the_others():
    good = msgspec.structs.replace(STATES[0], method="qgdm-g")
    bad = msgspec.structs.replace(STATES[1], method="qgdm-g", params={"horizon": -1.0})
    out = decide_many([good, bad, good])
    assert isinstance(out[1], WorldError) and out[1].path.startswith("$.params")
    assert comparable(out[0]) == comparable(out[2]) == comparable(decide(good))
    assert np.isfinite(out[0].elapsed_us)


def test_cor_mp_in_a_batch_shares_the_payoff_passes(monkeypatch):
    states = [msgspec.structs.replace(s, method="cor-mp", params={}) for s in STATES[:40]]
    alone = [comparable(decide(state)) for state in states]
    passes = []
    real = prediction._predict_pass
    monkeypatch.setattr(prediction, "_predict_pass", lambda i, t: passes.append(i) or real(i, t))
    together = decide_many(states)
    assert sum(map(len, passes)) == len(states) and len(passes) < len(states) / 4
    assert [comparable(o) for o in together] == alone
