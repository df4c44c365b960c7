"""How a client waits for a reply (:func:`first_reply`): polling first, then sleeping, with
the same answer either way: the reply, or None when the query closes without one."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import pytest
import zenoh

from qgdm_service.service import QGDMClient
from qgdm_service.service.transport import build_config, first_reply, open_session

KEY = "qgdm-test/first-reply"


@pytest.fixture
def session(free_endpoint: str) -> Iterator[zenoh.Session]:
    """A session on loopback with a queryable on ``KEY`` that answers each query after the
    number of seconds its payload says (negative: holds it that long, then drops it unanswered)."""
    with open_session(build_config(listen=[free_endpoint], default_listen=[])) as s:
        queryable = s.declare_queryable(KEY, zenoh.handlers.FifoChannel(64), complete=True)

        def answer(query: zenoh.Query) -> None:
            with query:
                delay = float(query.payload.to_bytes())
                time.sleep(abs(delay))
                if delay >= 0:
                    query.reply(KEY, b"answer")

        def serve() -> None:
            for query in queryable.handler:  # ends when the session closes
                threading.Thread(target=answer, args=(query,), daemon=True).start()

        threading.Thread(target=serve, daemon=True).start()
        yield s


def _ask(session: zenoh.Session, delay: float, spin: float, timeout: float = 2.0):
    started = time.perf_counter()
    replies = session.get(KEY, payload=str(delay).encode(), timeout=timeout)
    return first_reply(replies, spin), time.perf_counter() - started


@pytest.mark.parametrize("spin", [0.0, 0.001, 0.5])
def test_a_reply_is_returned_whether_it_comes_while_polling_or_after(session, spin):
    for delay in (0.0, 0.05):
        reply, _ = _ask(session, delay, spin)
        assert reply is not None and reply.ok is not None
        assert reply.ok.payload.to_bytes() == b"answer"


@pytest.mark.parametrize("spin", [0.0, 0.5])
def test_a_query_nobody_answers_gives_none_at_its_timeout_not_after_the_spin(session, spin):
    reply, waited = _ask(session, -1.0, spin, timeout=0.2)
    # Zenoh answers a timed-out query with its own error reply, or closes it empty.
    assert reply is None or reply.ok is None
    assert 0.15 < waited < 1.5


def test_a_key_without_queryable_gives_none_at_once(session):
    started = time.perf_counter()
    assert first_reply(session.get("qgdm-test/nobody", timeout=2.0), 0.5) is None
    assert time.perf_counter() - started < 0.4


@pytest.mark.parametrize("spin", [-0.001, float("inf"), float("nan")])
def test_the_client_refuses_a_spin_that_is_not_a_duration(spin):
    with pytest.raises(ValueError, match="spin must be a number of seconds >= 0"):
        QGDMClient(["tcp/127.0.0.1:9"], timeout=0.5, spin=spin)


def test_a_spin_longer_than_the_deadline_still_ends_at_the_deadline(session):
    reply, waited = _ask(session, -1.0, spin=5.0, timeout=0.2)
    assert reply is None or reply.ok is None
    assert waited < 1.5
