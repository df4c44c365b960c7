"""A request's budget in decide(): refused before computing when its game would cost too much,
stopped at the deadline whatever the estimate missed, and nothing else changes."""

from __future__ import annotations

import json
import time
from pathlib import Path

import msgspec
import pytest

from qgdm_service.engine import Budget
from qgdm_service.world import decide as decide_module
from qgdm_service.world.codec import decode_error, decode_world_state
from qgdm_service.world.decide import COST_LIMIT_MS, TIME_BUDGET_S, decide, request_budget
from qgdm_service.world.errors import ERROR_CODES, WorldError
from qgdm_service.world.handler import handle
from qgdm_service.world.schema import WorldState

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "world"


def request(example: str, method: str, **params: object) -> WorldState:
    tree = json.loads((EXAMPLES / f"{example}.json").read_bytes())
    tree["method"] = method
    tree["params"] = params
    return decode_world_state(json.dumps(tree).encode())


def refusal(state: WorldState) -> tuple[WorldError, float]:
    """The WorldError decide() raises for ``state`` and how long it took (s)."""
    started = time.perf_counter()
    with pytest.raises(WorldError) as refused:
        decide(state)
    return refused.value, time.perf_counter() - started


def test_too_expensive_is_a_documented_error_code():
    assert "too_expensive" in ERROR_CODES
    assert COST_LIMIT_MS == 50.0 and COST_LIMIT_MS / 1e3 < TIME_BUDGET_S <= 0.2


@pytest.mark.parametrize(("players", "size"), [(4, "2x3x3x3x3"), (3, "2x3x3x3"), (2, "2x3x3")])
def test_a_highway_game_cg_ms_cannot_solve_in_time_is_refused_before_computing(players, size):
    # players 4: minutes of equilibrium search before the budget; players 2: 1 to 5 s. The ego
    # has 2 actions: its lane change left would brake hard behind v08 with v07 closing behind.
    error, took = refusal(request("highway", "cg-ms", players=players, horizon=10))
    assert (error.code, error.path) == ("too_expensive", "$.params")
    assert f"on a {size} game is estimated at" in error.message
    assert f"over the limit of {COST_LIMIT_MS:g} ms" in error.message
    assert "params.players" in error.message  # what to change
    assert took < TIME_BUDGET_S


def test_the_wire_reply_of_a_refused_request_is_a_structured_error():
    state = request("highway", "cg-ms", players=4, horizon=10)
    reply, ok = handle(msgspec.json.encode(state))
    assert not ok
    error = decode_error(reply)
    assert (error.code, error.path, error.request_id) == (
        "too_expensive",
        "$.params",
        "highway-0001",
    )


@pytest.mark.parametrize(
    ("example", "params", "players"),
    [
        ("highway", {"players": 1, "horizon": 10}, 2),  # 3x3: support enumeration
        ("roundabout-3p", {"players": 2, "horizon": 10}, 3),  # 2x2x2: closed form
    ],
)
def test_a_game_just_inside_the_bounds_decides_under_the_budget(example, params, players):
    decision = decide(request(example, "cg-ms", **params))
    assert decision.step == "expected_utility"  # the equilibrium search ran
    assert len(decision.players) == players
    assert decision.elapsed_us < TIME_BUDGET_S * 1e6


@pytest.mark.parametrize("method", ["qgdm-g", "qgdm-u", "cg-epd", "cg-ne", "cor-mp", "idm"])
def test_the_other_methods_decide_the_request_cg_ms_cannot(method):
    state = request("highway", method, players=4, horizon=10)
    decide(state)  # a 5-player circuit is computed once (up to 0.2 s), then cached
    decision = decide(state)
    assert len(decision.players) == 5
    assert decision.elapsed_us < TIME_BUDGET_S * 1e6


def test_the_deadline_stops_what_the_estimate_lets_through(monkeypatch):
    from scipy.optimize import least_squares  # noqa: F401  (its first import is not timed)

    monkeypatch.setattr(decide_module, "COST_LIMIT_MS", float("inf"))  # the estimate misses
    monkeypatch.setattr(decide_module, "TIME_BUDGET_S", 0.02)
    error, took = refusal(request("highway", "cg-ms", players=4, horizon=10))
    assert (error.code, error.path) == ("too_expensive", "$.params")
    assert "stopped at the time budget of 20 ms" in error.message
    assert took < 0.02 + 0.05  # one residual evaluation past the deadline


def test_states_sharing_a_spent_budget_are_refused_their_searches_and_nothing_else():
    # A batch's states share one budget: once spent, what still needs a search is refused at
    # once, and the decisions that need none are still taken.
    spent = Budget(seconds=1e-6)
    time.sleep(0.001)
    started = time.perf_counter()
    with pytest.raises(WorldError) as refused:
        decide(request("highway", "cg-qre", players=4, horizon=10), spent)
    assert refused.value.code == "too_expensive"
    assert time.perf_counter() - started < TIME_BUDGET_S / 2
    assert decide(request("highway", "cg-epd", players=4, horizon=10), spent).step
    assert decide(
        request("roundabout-3p", "cg-ms", players=2, horizon=10), spent
    ).step  # closed form
    assert isinstance(request_budget(), Budget)
