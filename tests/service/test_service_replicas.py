"""Several real replicas: load spread round robin, a SIGKILLed replica loses no request, SIGTERM
drains in-flight requests and exits 0, no replica at all gives the fallback in time."""

from __future__ import annotations

import signal
import threading
import time
from pathlib import Path

import pytest

from qgdm_service.service import FALLBACK_ACCEL, QGDMClient, ServiceUnavailable

ROOT = Path(__file__).resolve().parents[2]
MERGE = (ROOT / "examples" / "world" / "merge-2p.json").read_bytes()
TIMEOUT_S = 2.0


def _wait_for(client: QGDMClient, expected: list[str], limit_s: float = 5.0) -> None:
    deadline = time.monotonic() + limit_s
    while client.replicas != expected and time.monotonic() < deadline:
        time.sleep(0.01)
    assert client.replicas == expected


def _served(client: QGDMClient) -> dict[str, int]:
    return {s["replica"]: s["requests"] for s in client.status(timeout=2.0)}


def _wait_until(condition, limit_s: float = 10.0) -> None:
    """Wait for ``condition()`` (bounded), so a loaded machine slows the test, not fails it."""
    deadline = time.monotonic() + limit_s
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.01)


def _stream(client: QGDMClient, results: list, stop: threading.Event, batch: int) -> None:
    """Send requests back to back (single ones and batches) until told to stop."""
    while not stop.is_set():
        if batch == 1:
            results.append(client.decide(MERGE))
        else:
            results.extend(client.decide_many([MERGE] * batch))


def test_two_replicas_share_the_load_and_a_sigkilled_one_loses_no_request(replicas):
    a = replicas.start("A")
    b = replicas.start("B", connect=[a])
    with QGDMClient([a.endpoint, b.endpoint], timeout=TIMEOUT_S, namespace=replicas.namespace) as c:
        _wait_for(c, ["A", "B"])
        assert all(not d.fallback for d in c.decide_many([MERGE] * 40))
        shares = _served(c)
        assert shares["A"] >= 15 and shares["B"] >= 15, shares  # round robin, not one replica

        results: list = []
        stop = threading.Event()
        streams = [
            threading.Thread(target=_stream, args=(c, results, stop, n)) for n in (1, 1, 1, 8, 50)
        ]
        for t in streams:
            t.start()
        try:
            _wait_until(lambda: len(results) > 30)
            a.process.kill()  # the replica both the client and B connected to first
            killed_at = len(results)
            _wait_until(lambda: len(results) > killed_at + 30)
        finally:
            stop.set()
            for t in streams:
                t.join(timeout=10)
        assert not any(t.is_alive() for t in streams)
        assert killed_at > 20 and len(results) > killed_at + 20
        assert [d for d in results if d.fallback] == []
        assert c.retries > 0  # requests in flight on A were lost there and re-sent to B
        _wait_for(c, ["B"])
        assert not c.decide(MERGE).fallback


def test_sigterm_during_load_answers_in_flight_requests_and_exits_0(replicas):
    a = replicas.start("A")
    b = replicas.start("B", connect=[a])
    with QGDMClient([a.endpoint, b.endpoint], timeout=TIMEOUT_S, namespace=replicas.namespace) as c:
        _wait_for(c, ["A", "B"])
        results: list = []
        stop = threading.Event()
        streams = [threading.Thread(target=_stream, args=(c, results, stop, 16)) for _ in range(2)]
        for t in streams:
            t.start()
        try:
            time.sleep(0.5)
            code = a.terminate(signal.SIGTERM)
            time.sleep(0.3)
        finally:
            stop.set()
            for t in streams:
                t.join(timeout=10)
        assert code == 0, a.stderr()
        log = a.stderr()
        assert "event=stopping" in log and "unanswered=0" in log, log
        assert "Traceback" not in log
        assert len(results) > 50 and [d for d in results if d.fallback] == []
        _wait_for(c, ["B"])


def test_sigint_stops_an_idle_replica_with_exit_0(replicas):
    a = replicas.start("A")
    assert a.terminate(signal.SIGINT) == 0
    assert "event=stopped replica=A requests=0" in a.stderr()


def test_no_replica_gives_the_fallback_decision_within_the_deadline(free_endpoint):
    with QGDMClient([free_endpoint], timeout=0.3, namespace="qgdm-nobody") as c:
        start = time.monotonic()
        decision = c.decide(MERGE)
        batch = c.decide_many([MERGE, MERGE])
        elapsed = time.monotonic() - start
    assert elapsed < 0.6
    for d in [decision, *batch]:
        assert d.fallback and d.step == "fallback" and d.maneuver == "decelerate"
        assert d.target_accel == FALLBACK_ACCEL and d.method == "qgdm-g"
        assert d.request_id == "merge-2p-0001" and d.ego_id == "ego" and d.target_lane == -1
        assert d.target_speed == pytest.approx(18.0 + FALLBACK_ACCEL)


def test_no_replica_without_fallback_raises_service_unavailable(free_endpoint):
    with QGDMClient([free_endpoint], timeout=0.2, fallback=False) as c:
        start = time.monotonic()
        with pytest.raises(ServiceUnavailable):
            c.decide(MERGE)
        assert time.monotonic() - start < 0.5


def test_client_mode_clients_reach_replicas_through_a_router(replicas):
    """The multi-machine layout of docs/deployment.md: replicas and clients meet at a router."""
    router = replicas.start("R", [], "--mode", "router")
    peer = replicas.start("P", [router], "--mode", "client")
    with QGDMClient(
        [router.endpoint], timeout=TIMEOUT_S, namespace=replicas.namespace, mode="client"
    ) as c:
        _wait_for(c, ["P", "R"])
        assert all(not d.fallback for d in c.decide_many([MERGE] * 20))
        assert _served(c) == {"P": 10, "R": 10}
        peer.process.kill()
        assert all(not d.fallback for d in c.decide_many([MERGE] * 6))
        _wait_for(c, ["R"])
