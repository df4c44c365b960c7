"""A request too expensive to decide, against two real replicas: refused by the one that got it,
never re-sent to the other, and neither is tied up."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from qgdm_service.service import DecisionError, QGDMClient

ROOT = Path(__file__).resolve().parents[2]
MERGE = (ROOT / "examples" / "world" / "merge-2p.json").read_bytes()
CLIENT_TIMEOUT_S = 0.5
"""The client's default deadline: its first attempt, with two replicas, waits half of it."""


def expensive_request() -> bytes:
    """2 KB of highway asking cg-ms to solve a 5-player game of 3 actions each (minutes)."""
    tree = json.loads((ROOT / "examples" / "world" / "highway.json").read_bytes())
    tree["method"] = "cg-ms"
    tree["params"] = {"players": 4, "horizon": 10}
    return json.dumps(tree).encode()


def _wait_for(client: QGDMClient, expected: list[str], limit_s: float = 5.0) -> None:
    deadline = time.monotonic() + limit_s
    while client.replicas != expected and time.monotonic() < deadline:
        time.sleep(0.01)
    assert client.replicas == expected


def test_a_too_expensive_request_is_refused_once_and_leaves_both_replicas_free(replicas):
    a = replicas.start("A")
    b = replicas.start("B", connect=[a])
    with QGDMClient(
        [a.endpoint, b.endpoint], timeout=CLIENT_TIMEOUT_S, namespace=replicas.namespace
    ) as client:
        _wait_for(client, ["A", "B"])
        assert not client.decide(MERGE).fallback  # both warm and answering
        assert not client.decide(MERGE).fallback
        before = {s["replica"]: s["errors"] for s in client.status(timeout=2.0)}

        started = time.monotonic()
        with pytest.raises(DecisionError) as refused:
            client.decide(expensive_request())
        answered_s = time.monotonic() - started
        error = refused.value.error
        assert (error.code, error.path) == ("too_expensive", "$.params")
        # (the ego has 2 actions: its lane change left is blocked, see tests/world/test_budget.py)
        assert "2x3x3x3x3 game" in error.message and "limit of 50 ms" in error.message
        assert answered_s < CLIENT_TIMEOUT_S / 2  # before the client would try elsewhere
        assert client.retries == 0

        after = {s["replica"]: s["errors"] for s in client.status(timeout=2.0)}
        assert sum(after.values()) - sum(before.values()) == 1  # one replica saw it, once
        for _ in range(4):  # and neither is busy with it: both decide at once
            decision = client.decide(MERGE)
            assert not decision.fallback
            assert decision.elapsed_us < 50_000
