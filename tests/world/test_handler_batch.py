"""handle(batch): many world states in one message, one result per state, in order; a broken
state gets the error it would get alone and spoils none of the others."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from builders import RID, base, drop, edited, put

from qgdm_service.world.codec import (
    decode_batch_reply,
    decode_decision,
    decode_error,
    decode_result,
    encode_batch,
    is_batch,
)
from qgdm_service.world.decide import TIME_BUDGET_S
from qgdm_service.world.handler import handle, respond
from qgdm_service.world.schema import (
    BATCH_REPLY_SCHEMA,
    BATCH_SCHEMA,
    MAX_BATCH_STATES,
    MAX_PAYLOAD_BYTES,
    DecisionMsg,
    ErrorMsg,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "world"
GOOD = edited(lambda m: None)
BROKEN = {
    "method": edited(put("method", "telepathy")),
    "missing": edited(drop("road")),
    "nan": edited(put("time", float("nan"))).replace(b"NaN", b"1e999"),
    "not an object": b"[1, 2]",
}


def _without_timing(result: DecisionMsg | ErrorMsg) -> object:
    if isinstance(result, DecisionMsg):
        result.elapsed_us = 0.0
    return result


def _alone(payload: bytes) -> DecisionMsg | ErrorMsg:
    reply, ok = handle(payload)
    return decode_decision(reply) if ok else decode_error(reply)


def test_each_state_gets_what_it_would_get_alone_in_order():
    states = [GOOD, *BROKEN.values(), edited(put("request_id", "second")), GOOD]
    reply, ok = handle(encode_batch(states, "step-7"))
    assert ok
    batch = decode_batch_reply(reply)
    assert (batch.schema, batch.request_id) == (BATCH_REPLY_SCHEMA, "step-7")
    got = [_without_timing(decode_result(raw)) for raw in batch.results]
    assert got == [_without_timing(_alone(state)) for state in states]
    kinds = [type(result).__name__ for result in got]
    assert kinds == ["DecisionMsg"] + ["ErrorMsg"] * len(BROKEN) + ["DecisionMsg"] * 2
    assert got[-2].request_id == "second" and got[0].request_id == RID


def test_a_batch_inside_a_batch_is_not_a_world_state():
    reply, ok = handle(encode_batch([encode_batch([GOOD], "inner"), GOOD], "outer"))
    inner, good = map(decode_result, decode_batch_reply(reply).results)
    assert ok and isinstance(good, DecisionMsg)
    assert (inner.code, inner.path, inner.request_id) == ("unsupported_schema", "$.schema", "inner")


def test_the_server_counts_states_and_rejections():
    handled = respond(encode_batch([GOOD, BROKEN["method"], GOOD], "b"))
    assert (handled.ok, handled.states, len(handled.rejected)) == (True, 3, 1)
    assert decode_error(handled.rejected[0]).code == "unknown_method"
    alone = respond(GOOD)
    assert (alone.ok, alone.states, alone.rejected) == (True, 1, [])


def _batch(**fields: object) -> bytes:
    return json.dumps({"schema": BATCH_SCHEMA, "request_id": "b1"} | fields).encode()


@pytest.mark.parametrize(
    ("payload", "code", "path"),
    [
        (_batch(states=[]), "invalid_value", "$.states"),
        (_batch(states={"a": base()}), "invalid_type", "$.states"),
        (_batch(), "missing_field", "$.states"),
        (_batch(states=[base()] * (MAX_BATCH_STATES + 1)), "invalid_value", "$.states"),
        (_batch(states=[base()], request_id=7), "invalid_type", "$.request_id"),
        (_batch(states=[base()])[:-2], "malformed_json", "$"),
    ],
    ids=["empty", "not-an-array", "no-states", "too-many", "bad-request-id", "truncated"],
)
def test_a_broken_envelope_is_refused_as_a_whole(payload, code, path):
    reply, ok = handle(payload)
    error = decode_error(reply)
    assert not ok and (error.code, error.path) == (code, path)
    assert error.request_id == (
        None if code in ("malformed_json",) or "request_id" in path else "b1"
    )


def test_an_oversized_batch_is_refused_before_parsing():
    payload = encode_batch([GOOD], "big")[:-2] + b',"pad":"' + b"x" * MAX_PAYLOAD_BYTES + b'"}'
    assert not is_batch(payload)
    error = decode_error(handle(payload)[0])
    assert (error.code, error.request_id) == ("payload_too_large", None)


def test_a_world_state_is_not_a_batch_and_still_decides_alone():
    assert not is_batch(GOOD) and is_batch(encode_batch([GOOD], "one"))
    reply, ok = handle(GOOD)
    assert ok and decode_decision(reply).request_id == RID


def test_a_batch_whose_schema_is_spelled_with_escapes_is_still_a_batch():
    """is_batch skips the decode when the bytes cannot name the batch schema; JSON escapes
    can spell it without its literal bytes."""
    escaped = encode_batch([GOOD, GOOD], "esc").replace(
        BATCH_SCHEMA.encode(), BATCH_SCHEMA.replace(".", "\\u002e").encode()
    )
    assert BATCH_SCHEMA.encode() not in escaped and is_batch(escaped)
    reply, ok = handle(escaped)
    assert ok and len(decode_batch_reply(reply).results) == 2


def test_the_states_of_a_batch_share_one_time_budget():
    """These states each search for about 40 ms on a quiet machine (an 8-state batch would hold
    the replica for 0.3 s with a budget per state); the batch's one 200 ms budget refuses the
    rest once spent (how many fit before it is spent depends on the machine's speed)."""
    tree = json.loads((EXAMPLES / "highway.json").read_bytes())
    tree |= {"method": "cg-qre", "params": {"players": 3, "horizon": 10}}
    # v07 10 m further back, so that it does not block the ego's lane change left (it would
    # come beside the ego braking behind v08): a 3x3x3x3 game.
    for vehicle in tree["vehicles"]:
        if vehicle["id"] == "v07":
            vehicle["s"] -= 10.0
    started = time.monotonic()
    reply, ok = handle(encode_batch([json.dumps(tree).encode()] * 8, "long"))
    elapsed = time.monotonic() - started
    codes = [getattr(decode_result(r), "code", None) for r in decode_batch_reply(reply).results]
    decided = codes.index("too_expensive") if "too_expensive" in codes else len(codes)
    assert ok and 1 <= decided <= 6 and codes[decided:] == ["too_expensive"] * (8 - decided)
    assert codes[:decided] == [None] * decided
    assert elapsed < 2 * TIME_BUDGET_S
