"""The method and scenario registries: one name list, each name with its rule; ``params.eu``."""

from __future__ import annotations

from pathlib import Path
from typing import get_args

import msgspec
import pytest

from qgdm_service.engine import GAME_METHODS as ENGINE_GAME_METHODS
from qgdm_service.engine.sources import SOURCES
from qgdm_service.world.baselines import BASELINES
from qgdm_service.world.decide import decide
from qgdm_service.world.errors import WorldError
from qgdm_service.world.games.registry import SCENARIOS as SCENARIO_GAMES
from qgdm_service.world.methods import (
    ADAPTIVE_METHODS,
    BASELINE_METHODS,
    GAME_METHODS,
    METHODS,
    REGISTRY,
    lookup,
)
from qgdm_service.world.schema import METHODS as WIRE_METHODS
from qgdm_service.world.schema import SCENARIOS, Scenario, WorldState


def test_every_method_has_one_entry_and_baselines_have_a_rule():
    assert (*ENGINE_GAME_METHODS, *ADAPTIVE_METHODS) == GAME_METHODS
    assert WIRE_METHODS is METHODS and tuple(REGISTRY) == METHODS
    assert set(BASELINES) == set(BASELINE_METHODS)
    assert {m.name for m in REGISTRY.values() if m.quantum} == {"qgdm-u", "qgdm-g"}
    assert [m.name for m in REGISTRY.values() if m.keep_speed] == ["cor-mp"]


def test_every_wire_scenario_has_a_game_builder():
    assert tuple(SCENARIO_GAMES) == SCENARIOS == get_args(Scenario)


def test_lookup_rejects_an_unknown_method_without_echoing_it_whole():
    with pytest.raises(WorldError) as info:
        lookup("z" * 10_000, "rid")
    error = info.value
    assert (error.code, error.path, error.request_id) == ("unknown_method", "$.method", "rid")
    assert len(error.message) < 300 and error.message.count("z") == 64


EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "world"


def example(name: str, method: str, **params) -> WorldState:
    """The example world state ``name`` asked of ``method`` with ``params``."""
    state = msgspec.json.decode((EXAMPLES / f"{name}.json").read_bytes(), type=WorldState)
    return msgspec.structs.replace(state, method=method, params={**state.params, **params})


def test_every_engine_source_is_a_game_method_declared_once():
    assert tuple(SOURCES) == GAME_METHODS[: len(SOURCES)]
    assert {"go", "cg-qre"} <= set(METHODS) and set(GAME_METHODS).isdisjoint(BASELINE_METHODS)
    assert all(REGISTRY[name].quantum == source.circuit for name, source in SOURCES.items())


@pytest.mark.parametrize("method", ["go", "cg-qre"])
def test_new_game_methods_decide_an_example_dilemma(method):
    decision = decide(example("merge-2p", method))
    assert (decision.method, decision.step) == (method, "expected_utility")
    assert sum(map(sum, decision.joint_probabilities)) == pytest.approx(1.0)


def test_eu_conditional_changes_the_weights_not_the_joint():
    joint = decide(example("roundabout-3p", "qgdm-g"))
    cond = decide(example("roundabout-3p", "qgdm-g", eu="conditional"))
    assert joint.step == cond.step == "expected_utility"
    assert cond.joint_probabilities == joint.joint_probabilities
    assert cond.expected_utility != joint.expected_utility
    explicit = decide(example("roundabout-3p", "qgdm-g", eu="joint"))
    assert explicit.expected_utility == joint.expected_utility


@pytest.mark.parametrize("method", BASELINE_METHODS)
def test_eu_conditional_is_refused_for_baselines(method):
    assert decide(example("merge-2p", method, eu="joint")).step == "baseline"
    with pytest.raises(WorldError) as info:
        decide(example("merge-2p", method, eu="conditional"))
    assert (info.value.code, info.value.path) == ("invalid_value", "$.params.eu")


def test_eu_must_be_a_known_mode():
    with pytest.raises(WorldError) as info:
        decide(example("merge-2p", "cg-ms", eu="marginal"))
    assert (info.value.code, info.value.path) == ("invalid_value", "$.params.eu")
