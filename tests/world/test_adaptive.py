"""qgdm-a: the shipped table validates and is applied (a context plays its exception, else its
game shape's default, else the paper's preset), decisions are deterministic, params.quantum is
refused."""

from __future__ import annotations

import copy
import json

import msgspec
import numpy as np
import pytest
from builders import world

from qgdm_service.engine.sources import circuit_spec
from qgdm_service.world.adaptive import (
    BASE_METHOD,
    TABLE_FILE,
    TABLE_NAME,
    TableError,
    load_table,
    parse_table,
    shipped_table,
)
from qgdm_service.world.decide import decide
from qgdm_service.world.errors import WorldError
from qgdm_service.world.schema import Vehicle

YIELD_HALF = {
    "gamma": 0.0,
    "operators": [{"theta": 1.5707963267948966}, {"gate": "H"}],
    "psi0": [1.0, 0.0, 0.0, 0.0],
    "encoding": "binary",
}
RAW = {
    "format": "qgdm-a",
    "version": 2,
    "edges": {"go_vs_go": [0.2, 0.4, 0.6], "go_worst": [0.3]},
    "table": {"roundabout:2x2:go_vs_go0,go_worst0": {"name": "yield-0.5", "quantum": YIELD_HALF}},
}


def roundabout_states() -> list:
    """Roundabout entries with a ring vehicle from far to close: contexts from safe to conflict."""
    return [
        world(
            "roundabout",
            [
                Vehicle("ego", -1, 0.0, speed, conflict_distance=ego_gap),
                Vehicle("ring", 0, 0.0, 8.0, conflict_distance=ring_gap),
            ],
            speed_limit=13.9,
            method="qgdm-a",
        )
        for speed in (4.0, 7.0, 10.0)
        for ego_gap in (6.0, 12.0, 20.0)
        for ring_gap in (2.0, 6.0, 10.0, 16.0, 25.0)
    ]


def merge_states() -> list:
    """Merges with two IVs on the main lane at several gaps."""
    return [
        world(
            "merge",
            [
                Vehicle("ego", -1, 100.0, 15.0),
                Vehicle("a", 0, 100.0 + ahead, 16.0),
                Vehicle("b", 0, 100.0 - behind, 18.0),
            ],
            merge_end_distance=end,
            speed_limit=20.0,
            method="qgdm-a",
        )
        for ahead in (3.0, 10.0, 25.0)
        for behind in (4.0, 12.0, 30.0)
        for end in (20.0, 80.0)
    ]


def test_the_shipped_table_validates_and_holds_circuits_of_the_paper_family():
    table = load_table(TABLE_FILE)
    raw = json.loads(TABLE_FILE.read_text())
    assert (raw["format"], raw["version"]) == ("qgdm-a", 2) and TABLE_FILE.name == "qgdm-a.v2.json"
    assert TABLE_NAME == "qgdm-a.v2"
    assert set(table.circuits) == set(raw["table"]) and table.circuits
    for key, spec in table.circuits.items():
        scenario, shape = key.split(":")[:2]
        assert scenario in ("merge", "roundabout", "highway")
        shape = tuple(int(k) for k in shape.split("x"))
        if spec is None:  # the paper's preset, an exception to its shape's default
            assert raw["table"][key] == {"name": "preset", "quantum": None}
            assert key.count(":") == 2 and f"{scenario}:{key.split(':')[1]}" in table.circuits
            continue
        spec.check_shape(shape)
        assert 0.0 <= spec.gamma <= np.pi / 2
        assert spec == circuit_spec(BASE_METHOD, shape, raw["table"][key]["quantum"])


def test_a_context_picks_its_circuit_and_an_unseen_one_gets_none():
    table = parse_table(RAW)
    conflict = np.array([[[0.1, 0.1], [0.8, 0.8]], [[0.5, 0.5], [0.5, 0.5]]])
    assert table.context("roundabout", conflict) == "roundabout:2x2:go_vs_go0,go_worst0"
    assert table.circuit("roundabout", conflict) == circuit_spec("qgdm-g", (2, 2), YIELD_HALF)
    safe = conflict.copy()
    safe[0, 0] = 0.9
    assert table.context("roundabout", safe) == "roundabout:2x2:go_vs_go3,go_worst1"
    assert table.circuit("roundabout", safe) is None
    assert table.circuit("merge", conflict) is None  # another scenario, another context


def test_a_shape_default_plays_where_no_context_is_learned_and_preset_can_be_an_exception():
    yield_one = {**YIELD_HALF, "operators": [{"theta": np.pi}, {"gate": "H"}]}
    raw = copy.deepcopy(RAW)
    raw["table"]["roundabout:2x2"] = {"name": "yield-1", "quantum": yield_one}
    raw["table"]["roundabout:2x2:go_vs_go3,go_worst1"] = {"name": "preset", "quantum": None}
    table = parse_table(raw)
    conflict = np.array([[[0.1, 0.1], [0.8, 0.8]], [[0.5, 0.5], [0.5, 0.5]]])
    assert table.circuit("roundabout", conflict) == circuit_spec("qgdm-g", (2, 2), YIELD_HALF)
    middle = conflict.copy()
    middle[0, 0] = 0.5  # go_vs_go bucket 2: no exception, the shape's default
    assert table.circuit("roundabout", middle) == circuit_spec("qgdm-g", (2, 2), yield_one)
    safe = conflict.copy()
    safe[0, 0] = 0.9  # the preset, by exception
    assert table.context("roundabout", safe) in table.circuits
    assert table.circuit("roundabout", safe) is None
    assert table.circuit("merge", conflict) is None  # another scenario: no default either


def test_every_qgdm_a_decision_is_qgdm_g_with_its_contexts_circuit():
    """The pipeline and the joint EU are qgdm-g's: only the circuit differs, by context."""
    table, learned, changed = shipped_table(), 0, 0
    for state in roundabout_states() + merge_states():
        got = decide(state)
        assert got.method == "qgdm-a"
        u = np.array(got.game.payoffs)
        spec = table.circuit(state.scenario, u)
        quantum = None
        if spec is not None:
            learned += got.step == "expected_utility"
            quantum = {
                "gamma": spec.gamma,
                "operators": [
                    {"gate": op.gate} if op.gate else {"theta": op.theta} for op in spec.operators
                ],
                "psi0": spec.psi0 if isinstance(spec.psi0, str) else list(spec.psi0),
                "encoding": spec.encoding,
            }
        params = {**state.params, **({"quantum": quantum} if quantum else {})}
        want = decide(msgspec.structs.replace(state, method=BASE_METHOD, params=params))
        for field in ("maneuver", "target_accel", "target_lane", "step", "expected_utility"):
            assert getattr(got, field) == getattr(want, field), field
        paper = decide(msgspec.structs.replace(state, method=BASE_METHOD))
        changed += got.maneuver != paper.maneuver
    assert learned > 0, "no example state reached a learned context at step 3"
    assert changed > 0, "the learned circuits never changed qgdm-g's maneuver"


def test_qgdm_a_decisions_are_deterministic():
    for state in roundabout_states()[:10] + merge_states()[:6]:
        a, b = decide(state), decide(state)
        a.elapsed_us = b.elapsed_us = 0.0
        assert msgspec.json.encode(a) == msgspec.json.encode(b)


def test_qgdm_a_refuses_quantum_parameters():
    state = roundabout_states()[0]
    state = msgspec.structs.replace(state, params={"quantum": {"gamma": 0.1}})
    with pytest.raises(WorldError) as info:
        decide(state)
    assert (info.value.code, info.value.path) == ("invalid_value", "$.params.quantum")
    assert "qgdm-a" in info.value.message


def broken(edit) -> dict:
    raw = copy.deepcopy(RAW)
    edit(raw)
    return raw


@pytest.mark.parametrize(
    ("edit", "words"),
    [
        (lambda r: r.update(version=3), "version one of (1, 2)"),
        (lambda r: r.update(format="other"), "format"),
        (lambda r: r["edges"].update(speed=[1.0]), "unknown feature"),
        (lambda r: r["edges"].update(go_vs_go=[0.5, 0.2]), "must increase"),
        (lambda r: r["edges"].update(go_vs_go="0.5"), "list of numbers"),
        (
            lambda r: r["table"].update(
                {"roundabout:2y2:x": RAW["table"][next(iter(RAW["table"]))]}
            ),
            "scenario:2x2:buckets",
        ),
        (
            lambda r: r["table"].update({"roundabout": {"name": "x", "quantum": None}}),
            "'scenario:2x2'",
        ),
        (lambda r: next(iter(r["table"].values())).pop("quantum"), "or null"),
        (lambda r: next(iter(r["table"].values()))["quantum"]["operators"].pop(), "operator"),
        (lambda r: next(iter(r["table"].values()))["quantum"].pop("gamma"), "gamma"),
        (lambda r: next(iter(r["table"].values()))["quantum"].update(psi0=[1.0]), "psi"),
        (lambda r: r.update(table=[]), "'table'"),
    ],
)
def test_an_invalid_table_is_refused_with_a_reason(edit, words):
    with pytest.raises(TableError) as info:
        parse_table(broken(edit))
    assert words in str(info.value)


def test_an_unreadable_table_file_is_a_table_error(tmp_path):
    path = tmp_path / "t.json"
    path.write_text("{not json")
    with pytest.raises(TableError, match=r"t\.json"):
        load_table(path)


def test_the_version_1_table_still_reads_as_contexts_only():
    """The first table (its rows' run identity says qgdm-a.v1) keeps its meaning."""
    v1 = TABLE_FILE.with_name("qgdm-a.v1.json")
    table = load_table(v1)
    assert json.loads(v1.read_text())["version"] == 1
    assert table.circuits and all(key.count(":") == 2 for key in table.circuits)


def test_where_the_table_plays_the_uniform_joint_qgdm_a_decides_as_cg_epd():
    """yield-0.5's distribution is uniform (to the last bits: |amplitude|^2 of 1/2-amplitudes),
    so step 3 is cg-epd's up to rounding far below the 1e-9 tie tolerance (steps 1 and 2 are
    every game method's): the shipped roundabout 2x2 default."""
    uniform = circuit_spec(BASE_METHOD, (2, 2), YIELD_HALF)
    table, compared = shipped_table(), 0
    for state in roundabout_states():
        got = decide(state)
        if table.circuit(state.scenario, np.array(got.game.payoffs)) != uniform:
            continue
        want = decide(msgspec.structs.replace(state, method="cg-epd"))
        for field in ("maneuver", "target_accel", "target_lane", "step"):
            assert getattr(got, field) == getattr(want, field), field
        if got.step == "expected_utility":
            compared += 1
            assert got.expected_utility == pytest.approx(want.expected_utility, abs=1e-14)
            assert np.allclose(got.joint_probabilities, want.joint_probabilities, atol=1e-15)
    assert compared > 0, "no example state reached step 3 under the uniform joint"
