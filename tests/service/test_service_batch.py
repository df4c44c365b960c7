"""Batch messages over Zenoh: decide_many sends one query per live replica carrying its share of
the states, decide() still sends a plain world state, a broken state gets its own error, and a
replica that speaks only world states (one from before batches) still gets every state."""

from __future__ import annotations

import json
import time

import msgspec
import pytest
import zenoh

from qgdm_service.service import DecisionError, InProcessClient, QGDMClient
from qgdm_service.service.batching import plan
from qgdm_service.service.embedded import free_loopback_port
from qgdm_service.service.transport import build_config, open_session
from qgdm_service.service.vetting import Expected
from qgdm_service.world.codec import (
    decode_batch_reply,
    decode_result,
    decode_world_state,
    encode_batch,
    encode_error,
    error_reply,
    is_batch,
)
from qgdm_service.world.errors import WorldError
from qgdm_service.world.handler import handle
from qgdm_service.world.schema import BATCH_SCHEMA, MAX_BATCH_STATES, MAX_PAYLOAD_BYTES

from .conftest import EXAMPLES, ROOT, endpoint

TIMEOUT_S = 5.0
MERGE = (ROOT / "examples" / "world" / "merge-2p.json").read_bytes()
UNKNOWN_METHOD = json.dumps(dict(json.loads(MERGE), method="telepathy")).encode()


def _comparable(decision) -> dict:
    out = msgspec.to_builtins(decision)
    out.pop("elapsed_us", None)
    return out


def _wait_for(client: QGDMClient, expected: list[str]) -> None:
    deadline = time.monotonic() + 10
    while client.replicas != expected and time.monotonic() < deadline:
        time.sleep(0.01)
    assert client.replicas == expected


def _counters(client: QGDMClient) -> dict[str, tuple[int, int]]:
    """(messages, requests) per replica."""
    return {s["replica"]: (s["messages"], s["requests"]) for s in client.status(timeout=2.0)}


def test_a_step_goes_as_one_batch_per_replica_and_decides_as_in_process(replicas):
    a = replicas.start("A")
    b = replicas.start("B", connect=[a])
    states = [path.read_bytes() for path in EXAMPLES] * 4
    with QGDMClient([a.endpoint, b.endpoint], timeout=TIMEOUT_S, namespace=replicas.namespace) as c:
        _wait_for(c, ["A", "B"])
        assert all(s["accepts"] == ["qgdm.world.v1", BATCH_SCHEMA] for s in c.status(timeout=2.0))
        before = _counters(c)
        decisions = c.decide_many(states)
        after = _counters(c)
        assert [_comparable(d) for d in decisions] == [
            _comparable(InProcessClient().decide(s)) for s in states
        ]
        sent = {r: (after[r][0] - before[r][0], after[r][1] - before[r][1]) for r in after}
        assert sent == {"A": (1, len(states) // 2), "B": (1, len(states) // 2)}

        before = _counters(c)
        assert not c.decide(MERGE).fallback and not c.decide_many([MERGE])[0].fallback
        after = _counters(c)
        assert sum(after[r][0] - before[r][0] for r in after) == 2  # two plain world states
        assert sum(after[r][1] - before[r][1] for r in after) == 2


def test_a_broken_state_gets_its_own_error_and_spoils_no_other(shared_replica):
    group, replica = shared_replica
    session = open_session(build_config(connect=[replica.endpoint]))
    try:
        states = [MERGE, UNKNOWN_METHOD, b'{"request_id": "cut", "time": ', MERGE]
        batch = encode_batch([MERGE, UNKNOWN_METHOD, MERGE], "step-3")
        (reply,) = session.get(f"{group.namespace}/decide", payload=batch, timeout=TIMEOUT_S)
        assert reply.ok is not None
        results = decode_batch_reply(reply.ok.payload.to_bytes()).results
        local = [decode_result(handle(s)[0]) for s in (MERGE, UNKNOWN_METHOD, MERGE)]
        assert [_comparable(decode_result(r)) for r in results] == [_comparable(d) for d in local]
    finally:
        session.close()
    with QGDMClient([replica.endpoint], timeout=TIMEOUT_S, namespace=group.namespace) as c:
        _wait_for(c, ["shared"])
        with pytest.raises(DecisionError) as caught:
            c.decide_many(states)
        assert (caught.value.index, caught.value.error.code) == (1, "unknown_method")
        assert c.rejected_replies == 0 and c.retries == 0


class OldReplica:
    """A replica from before batch messages, on a Zenoh peer: it reads every message as one
    world state (a batch is then ``unsupported_schema``), and decides it with the real handler."""

    def __init__(self, connect: str, namespace: str) -> None:
        listen = [endpoint(free_loopback_port())]
        self.session = open_session(build_config(connect=[connect], listen=listen))
        self.batches = 0
        self.states = 0

        def answer(query: zenoh.Query) -> None:
            payload = query.payload.to_bytes()
            with query:
                try:
                    decode_world_state(payload)
                except WorldError as exc:
                    self.batches += is_batch(payload)
                    query.reply_err(encode_error(error_reply(exc)), encoding=JSON)
                    return
                self.states += 1
                query.reply(query.key_expr, handle(payload)[0], encoding=JSON)

        self.queryable = self.session.declare_queryable(f"{namespace}/replica/OLD/decide", answer)
        self.token = self.session.liveliness().declare_token(f"{namespace}/alive/OLD")

    def close(self) -> None:
        self.session.close()


JSON = zenoh.Encoding.APPLICATION_JSON


def test_a_replica_without_batches_gets_the_states_one_by_one(shared_replica):
    group, replica = shared_replica
    old = OldReplica(replica.endpoint, group.namespace)
    try:
        with QGDMClient([replica.endpoint], timeout=TIMEOUT_S, namespace=group.namespace) as c:
            _wait_for(c, ["OLD", "shared"])
            expected = [_comparable(InProcessClient().decide(MERGE))] * 8
            seen = []
            for _ in range(3):
                assert [_comparable(d) for d in c.decide_many([MERGE] * 8)] == expected
                seen.append(old.states)
            assert old.batches == 1  # refused once, then sent world states only:
            assert seen[2] - seen[1] == seen[1] - seen[0] == 4  # its half of each later call
            assert c.rejected_replies == 0 and c.replicas == ["OLD", "shared"]
    finally:
        old.close()


def _expected(payloads: list[bytes]) -> list[Expected]:
    """What each reply must echo."""
    return [Expected.of(p) for p in payloads]


def test_plan_shares_states_out_within_the_message_limits():
    ids = iter(range(1000))
    new_id = lambda: f"b{next(ids)}"  # noqa: E731
    payloads = [MERGE] * 10
    queries = plan(range(10), payloads, _expected(payloads), 3, new_id)
    assert [q.indices for q in queries] == [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9]]
    assert all(q.batch_id is not None for q in queries)
    assert [len(json.loads(q.payload)["states"]) for q in queries] == [4, 4, 2]
    # Not JSON, NaN, or too big for a batch: alone, as a plain world state.
    nan = MERGE.replace(b'"speed": 18.0', b'"speed": NaN')
    big = _padded(MAX_PAYLOAD_BYTES - len(MERGE) - 100)
    mixed = [b"{oops", MERGE, nan, big, MERGE]
    queries = plan(range(5), mixed, _expected(mixed), 1, new_id)
    assert sorted((q.indices, q.batch_id is None) for q in queries) == [
        ([0], True), ([1, 4], False), ([2], True), ([3], True),
    ]  # fmt: skip
    # A batch never exceeds MAX_BATCH_STATES states nor the payload limit.
    many = [MERGE] * (MAX_BATCH_STATES + 5)
    counts = [len(q.indices) for q in plan(range(len(many)), many, _expected(many), 1, new_id)]
    assert counts == [MAX_BATCH_STATES, 5]
    large = [_padded(MAX_PAYLOAD_BYTES // 3)] * 7
    queries = plan(range(7), large, _expected(large), 1, new_id)
    assert [len(q.indices) for q in queries] == [2, 2, 2, 1]
    assert all(len(q.payload) <= MAX_PAYLOAD_BYTES for q in queries)


def _padded(size: int) -> bytes:
    """The merge state with an unknown field of ``size`` bytes."""
    return MERGE.rstrip()[:-1] + b', "pad": "' + b"x" * size + b'"}'


def test_submitted_batches_are_in_flight_together_and_read_later(shared_replica):
    """submit_many returns at once; two batches submitted before either is read are answered
    as in-process; a reply read after the deadline still counts (it waited in its channel);
    a rejection is raised by result(), not by the submission."""
    group, replica = shared_replica
    expected = [_comparable(InProcessClient().decide(MERGE))] * 3
    with QGDMClient([replica.endpoint], timeout=0.5, namespace=group.namespace) as c:
        _wait_for(c, ["shared"])
        first = c.submit_many([MERGE] * 3)
        second = c.submit_many([MERGE, UNKNOWN_METHOD])
        time.sleep(0.7)  # past the deadline of both: their replies came in long before
        decisions = first.result()
        assert [_comparable(d) for d in decisions] == expected and first.result() is decisions
        with pytest.raises(DecisionError) as caught:
            second.result()
        assert (caught.value.index, caught.value.error.code) == (1, "unknown_method")
        assert c.retries == 0
    local = InProcessClient().submit_many([MERGE, UNKNOWN_METHOD])  # decided, not yet raised
    with pytest.raises(DecisionError):
        local.result()
