"""Clients of the decision service: :class:`QGDMClient` over Zenoh, :class:`InProcessClient` local.

Both take a world state (a :class:`WorldState`, a dict, or JSON bytes / text) and return a
:class:`DecisionMsg`; a rejected input raises :class:`DecisionError` carrying the service's
:class:`ErrorMsg`. :class:`QGDMClient` finds live replicas through their liveliness tokens,
sends each request to one of them in turn (round robin: Zenoh itself does not balance load);
:meth:`~QGDMClient.decide_many` sends its states as batch messages, one per live replica
(:mod:`batching`). It retries on another replica when one fails or disappears, and, when no
replica answers within the deadline, returns :func:`fallback_decision`: brake at
``FALLBACK_ACCEL`` in the current lane, marked ``fallback: true`` and ``step: "fallback"``. It
never waits past its deadline.
A reply that does not fit its request (:mod:`vetting`) is never returned and takes its replica
out of rotation; a replica that keeps missing deadlines is suspended (:mod:`rotation`).
"""

from __future__ import annotations

import contextlib
import functools
import json
import logging
import math
import threading
import time
import weakref
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import msgspec
import zenoh

from ..world.codec import decode_error, encode
from ..world.decide import load_kernels
from ..world.handler import handle
from ..world.schema import MAX_PAYLOAD_BYTES, DecisionMsg, ErrorMsg, WorldState
from . import log
from .batching import Outcome, Query, batch_ids, plan, read_reply, refuses_batches
from .fallback import fallback_decision
from .rotation import PROBE_TIMEOUT_S, Rotation
from .transport import (
    DEFAULT_ENDPOINT,
    DEFAULT_NAMESPACE,
    DEFAULT_SPIN_S,
    Keys,
    build_config,
    first_reply,
    open_session,
)
from .vetting import Expected

WorldInput = WorldState | Mapping[str, Any] | bytes | bytearray | memoryview | str

RETRY_PAUSE_S = 0.01
FOLLOWER_JOIN_S = 2.0
"""s: how long closing a client waits for its liveliness thread to end (it ends at once)."""
SHARED = "<shared>"
"""Stands for the shared decide key (any replica) where a replica id goes."""
_ALONE = object()
"""A replica's answer to a batch that it decides world states only one by one."""
JSON = zenoh.Encoding.APPLICATION_JSON
SPIN_STATES = 2
"""A message of at most this many world states polls for its reply (the client's ``spin``);
a larger one sleeps at once: its reply comes later than a poll would last, and polling took
the core the replica's transport needed (batches of 50: 10-25 % slower, docs/benchmarks.md)."""


def reply_spin(states: int, spin: float = DEFAULT_SPIN_S) -> float:
    """How long to poll for the reply to a message of ``states`` world states: ``spin`` up to
    :data:`SPIN_STATES`, else 0."""
    return spin if states <= SPIN_STATES else 0.0


class DecisionError(Exception):
    """The service rejected a world state: ``error`` is its :class:`ErrorMsg`.

    ``index`` is the position of the rejected state in a :meth:`decide_many` batch.
    """

    def __init__(self, error: ErrorMsg, index: int | None = None) -> None:
        where = "" if index is None else f" (state {index})"
        super().__init__(f"{error.code} at {error.path}{where}: {error.message}")
        self.error = error
        self.index = index


class ServiceUnavailable(TimeoutError):
    """No replica answered within the deadline (raised only when fallback is off)."""


def to_payload(state: WorldInput) -> bytes:
    """The JSON bytes of a world state given as a struct, a mapping, bytes or text."""
    if isinstance(state, WorldState):
        return encode(state)
    if isinstance(state, bytes | bytearray | memoryview):
        return bytes(state)
    if isinstance(state, str):
        return state.encode()
    if isinstance(state, Mapping):
        return msgspec.json.encode(dict(state))
    raise TypeError(f"expected a WorldState, a mapping or JSON bytes, got {type(state).__name__}")


def _single(decide_many: Callable[..., list[DecisionMsg]], state: WorldInput, *args) -> DecisionMsg:
    """``decide_many`` for one state, its rejection raised without a batch index."""
    try:
        return decide_many([state], *args)[0]
    except DecisionError as exc:
        raise DecisionError(exc.error) from None


class Pending:
    """Decisions asked for and not read yet (:meth:`QGDMClient.submit_many`): :meth:`result`
    waits for them, within the deadline that started at submission."""

    def __init__(self, complete: Callable[[], list[DecisionMsg]]) -> None:
        self._complete: Callable[[], list[DecisionMsg]] | None = complete
        self._outcome: list[DecisionMsg] | DecisionError | None = None

    def result(self) -> list[DecisionMsg]:
        """The decisions, in order (the same list at every call); raise
        :class:`DecisionError` for the first state the service rejected."""
        if self._complete is not None:
            complete, self._complete = self._complete, None
            try:
                self._outcome = complete()
            except DecisionError as exc:
                self._outcome = exc
        if isinstance(self._outcome, DecisionError):
            raise self._outcome
        return self._outcome  # type: ignore[return-value]  # set by the first call


class InProcessClient:
    """The service's request handling called directly (no network), with the client interface:
    the same messages (a batch for :meth:`decide_many`) through ``handler.handle``."""

    overlaps = False
    """:meth:`submit_many` decides before it returns: nothing to do in the meantime."""

    def __init__(self) -> None:
        self._ids = batch_ids()
        load_kernels()  # now rather than in the first decision's round trip

    def __enter__(self) -> InProcessClient:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Nothing to release; present for symmetry with :class:`QGDMClient`."""

    def decide(self, state: WorldInput) -> DecisionMsg:
        """Decide one world state; raise :class:`DecisionError` if it is rejected."""
        return _single(self.decide_many, state)

    def decide_many(self, states: Iterable[WorldInput]) -> list[DecisionMsg]:
        """Decide every state; raise :class:`DecisionError` for the first rejected one."""
        return self.submit_many(states).result()

    def submit_many(self, states: Iterable[WorldInput]) -> Pending:
        """:meth:`decide_many` as :meth:`QGDMClient.submit_many` offers it: decided now (there
        is no other process to overlap with), read with :meth:`Pending.result`."""
        pending = Pending(functools.partial(self._decide_all, list(states)))
        with contextlib.suppress(DecisionError):  # kept in pending: raised by its result()
            pending.result()
        return pending

    def _decide_all(self, states: Iterable[WorldInput]) -> list[DecisionMsg]:
        payloads = [to_payload(state) for state in states]
        expected = [Expected.of(payload) for payload in payloads]
        results: list[DecisionMsg | DecisionError | None] = [None] * len(payloads)
        for query in plan(range(len(payloads)), payloads, expected, 1, self._ids):
            out, ok = handle(query.payload)
            outcomes, problem = read_reply(query, ok, out)
            if outcomes is None:
                raise RuntimeError(f"the handler's own reply does not fit: {problem}")
            _store(query, outcomes, results)
        for result in results:
            if isinstance(result, DecisionError):
                raise result
        return results  # type: ignore[return-value]  # every state has its decision now


def _store(
    query: Query, outcomes: list[Outcome], results: list[DecisionMsg | DecisionError | None]
) -> None:
    """Put each state's decision, or its rejection as a :class:`DecisionError`, in its place."""
    for index, outcome in zip(query.indices, outcomes, strict=True):
        results[index] = DecisionError(outcome, index) if isinstance(outcome, ErrorMsg) else outcome


class QGDMClient:
    """A Zenoh client of the decision service that spreads requests over the live replicas.

    ``connect``: endpoints of one or more replicas or routers (default: those of the Zenoh
    config file, else ``DEFAULT_ENDPOINT``); ``timeout``: the default deadline of a request
    (s); ``fallback``: on a missed deadline return :func:`fallback_decision` (default) or raise
    :class:`ServiceUnavailable`. ``zenoh_config`` is a Zenoh JSON5 file (default:
    ``$ZENOH_CONFIG``); ``connect``, ``mode`` and ``listen`` override only what they name.
    Where nothing says otherwise the session is a Zenoh peer that listens nowhere and has
    multicast scouting off. ``spin``: how long (s) a request polls for its reply before it
    sleeps (:func:`~.transport.first_reply`: less latency for a core's worth of polling; the
    poll holds the interpreter lock, so a program whose other threads must not wait that long
    passes 0). Only messages of at most ``SPIN_STATES`` states poll.
    """

    overlaps = True
    """:meth:`submit_many` returns while the replicas decide: the caller may work meanwhile."""

    def __init__(
        self,
        connect: Sequence[str] | None = None,
        timeout: float = 0.5,
        namespace: str = DEFAULT_NAMESPACE,
        *,
        fallback: bool = True,
        mode: str | None = None,
        listen: Sequence[str] | None = None,
        zenoh_config: str | Path | None = None,
        spin: float = DEFAULT_SPIN_S,
    ) -> None:
        if not timeout > 0:
            raise ValueError(f"timeout must be positive, got {timeout}")
        if not 0 <= spin < math.inf:
            raise ValueError(f"spin must be a number of seconds >= 0, got {spin}")
        self.timeout = timeout
        self.spin = spin
        self.fallback = fallback
        self.keys = Keys(namespace)
        config = build_config(
            mode=mode,
            listen=None if listen is None else list(listen),
            connect=None if connect is None else list(connect),
            config_file=zenoh_config,
            default_mode="peer",
            default_connect=[DEFAULT_ENDPOINT],
        )
        self._session = open_session(config)
        # Our own daemon thread (started below), not a Zenoh callback (whose thread would block
        # interpreter exit).
        follower = threading.Thread(target=self._follow_liveliness, daemon=True)
        # An open session left at interpreter exit hangs it: close it then at the latest.
        self._closer = weakref.finalize(self, _close, self._session, follower)
        self._rotation = Rotation(self._probe)
        self._unbatched: set[str] = set()  # replicas that answered a batch: "unsupported_schema"
        self._batch_id = batch_ids()
        self.retries = 0  # attempts without a usable answer (replica died, timed out): re-sent
        self.rejected_replies = 0  # replies that did not fit their request: never returned
        liveliness = self._session.liveliness()
        self._subscriber = liveliness.declare_subscriber(self.keys.alive_glob, history=True)
        follower.start()
        for reply in liveliness.get(self.keys.alive_glob, timeout=min(timeout, 1.0)):
            if reply.ok is not None:
                self._rotation.add(self.keys.replica_of(str(reply.ok.key_expr)))

    def __enter__(self) -> QGDMClient:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the Zenoh session (idempotent)."""
        self._closer()

    @property
    def replicas(self) -> list[str]:
        """Ids of the live replicas in rotation, sorted."""
        return list(self._rotation.active())

    @property
    def out_of_rotation(self) -> dict[str, str]:
        """Live replicas this client does not use, and why: ``suspended`` (missed deadlines;
        readmitted when a probe is answered) or ``rejected`` (sent a reply that did not fit)."""
        return self._rotation.out()

    def decide(self, state: WorldInput, timeout: float | None = None) -> DecisionMsg:
        """Decide one world state within ``timeout`` (default: the client's)."""
        return _single(self.decide_many, state, timeout)

    def decide_many(
        self, states: Iterable[WorldInput], timeout: float | None = None
    ) -> list[DecisionMsg]:
        """Decide many states at once (one batch message per live replica, all sent, then
        gathered), in order.

        The deadline applies to the call. Raises :class:`DecisionError` for the first state
        the service rejected (after all were answered).
        """
        return self.submit_many(states, timeout).result()

    def submit_many(self, states: Iterable[WorldInput], timeout: float | None = None) -> Pending:
        """Send :meth:`decide_many`'s messages and return at once; :meth:`Pending.result`
        gathers the replies (retrying, falling back) within the deadline, which starts now.

        In between the caller is free, e.g. to simulate other egos while the replicas decide
        these (read one pending result before the next retry matters: a reply waits in its
        query's channel, but a retry is sent only when ``result`` is called).
        """
        started = time.monotonic()
        budget = self.timeout if timeout is None else timeout
        payloads = [to_payload(state) for state in states]
        self._rotation.probe_due()
        results: list[DecisionMsg | DecisionError | None] = [None] * len(payloads)
        expected: list[Expected | None] = [None] * len(payloads)
        for index, payload in enumerate(payloads):
            if len(payload) > MAX_PAYLOAD_BYTES:  # refused here, as the replica would
                results[index] = DecisionError(decode_error(handle(payload)[0]), index)
            else:
                expected[index] = Expected.of(payload)
        to_send = [i for i, e in enumerate(expected) if e is not None]
        parts = len(self._rotation.active())
        queries = plan(to_send, payloads, expected, parts, self._batch_id)  # type: ignore[arg-type]
        sent = self._send_round(queries, payloads, started + budget)

        def complete() -> list[DecisionMsg]:
            self._gather_all(sent, payloads, results, started + budget)
            return self._finish(results, payloads, started, budget)

        return Pending(complete)

    def _send_round(
        self, todo: list[Query], payloads: list[bytes], deadline: float
    ) -> list[tuple[Query, str, zenoh.handlers.Handler]]:
        """Send each query to a replica it has not tried yet (none once the deadline passed)."""
        remaining = deadline - time.monotonic()
        sent: list[tuple[Query, str, zenoh.handlers.Handler]] = []
        if remaining <= 0:
            return sent
        for query in todo:
            replica = self._pick(query.tried)
            if replica is None:
                continue
            query.tried.add(replica)
            attempt = remaining if self._last_candidate(query.tried) else remaining / 2
            alone = query.batch_id is not None and replica in self._unbatched
            for part in query.singles(payloads, query.tried) if alone else [query]:
                sent.append((part, replica, self._send(replica, part.payload, attempt)))
        return sent

    def _gather_all(
        self,
        sent: list[tuple[Query, str, zenoh.handlers.Handler]],
        payloads: list[bytes],
        results: list[DecisionMsg | DecisionError | None],
        deadline: float,
    ) -> None:
        """Gather the replies to ``sent``, retry the unanswered elsewhere until the deadline;
        store each state's outcome in ``results``."""
        while sent:
            todo = []
            for query, replica, replies in sent:
                outcomes = self._outcomes(replica, replies, query)
                if isinstance(outcomes, list):
                    _store(query, outcomes, results)
                elif outcomes is _ALONE:  # a replica without batches: its states one by one
                    todo.extend(query.singles(payloads, set()))
                else:
                    todo.append(query)
                    self.retries += 1
            if todo and self.replicas and all(self._last_candidate(q.tried) for q in todo):
                self._pause(deadline)
                for query in todo:
                    query.tried.clear()
            sent = self._send_round(todo, payloads, deadline)

    def status(self, timeout: float | None = None) -> list[dict[str, Any]]:
        """The status object of every replica that answers within ``timeout``, by replica id."""
        replies = self._session.get(
            self.keys.status,
            target=zenoh.QueryTarget.ALL,
            consolidation=zenoh.ConsolidationMode.NONE,
            timeout=self.timeout if timeout is None else timeout,
        )
        found = []
        for reply in replies:
            if reply.ok is not None:
                try:
                    status = json.loads(reply.ok.payload.to_bytes())
                except ValueError:
                    continue
                if isinstance(status, dict):
                    found.append(status)
        return sorted(found, key=lambda s: str(s.get("replica")))

    def _finish(
        self,
        results: list[DecisionMsg | DecisionError | None],
        payloads: list[bytes],
        started: float,
        budget: float,
    ) -> list[DecisionMsg]:
        """Fill unanswered states with the fallback (or raise); raise the first rejection."""
        elapsed_us = (time.monotonic() - started) * 1e6
        decisions = []
        for index, result in enumerate(results):
            if isinstance(result, DecisionError):
                raise result
            if result is None:
                if not self.fallback:
                    raise ServiceUnavailable(
                        f"no qgdm replica answered within {budget:g} s "
                        f"(namespace {self.keys.namespace!r})"
                    )
                result = fallback_decision(payloads[index], elapsed_us)
            decisions.append(result)
        return decisions

    def _follow_liveliness(self) -> None:
        """Track replicas appearing and disappearing until the session closes."""
        for sample in self._subscriber.handler:
            replica = self.keys.replica_of(str(sample.key_expr))
            if sample.kind == zenoh.SampleKind.PUT:
                self._unbatched.discard(replica)  # it may have been upgraded
                self._rotation.add(replica)
            else:
                self._rotation.remove(replica)

    def _pick(self, tried: set[str]) -> str | None:
        """The next replica in rotation (round robin) not yet tried for this request; else
        ``SHARED`` once when none is in rotation (one may have been discovered before its
        token: any replica may answer the shared key); else None."""
        candidates = [r for r in self._rotation.active() if r not in tried]
        if candidates:
            return self._rotation.next(candidates)
        if not self._rotation.active() and SHARED not in tried:
            return SHARED
        return None

    def _last_candidate(self, tried: set[str]) -> bool:
        return all(r in tried for r in self._rotation.active())

    def _pause(self, deadline: float) -> None:
        """Wait a little before a new round over replicas that all failed (one may recover)."""
        time.sleep(max(0.0, min(RETRY_PAUSE_S, deadline - time.monotonic())))

    def _send(self, replica: str, payload: bytes, timeout: float) -> zenoh.handlers.Handler:
        key = self.keys.decide if replica is SHARED else self.keys.replica_decide(replica)
        return self._session.get(key, payload=payload, encoding=JSON, timeout=timeout)

    def _outcomes(
        self, replica: str, replies: zenoh.handlers.Handler, query: Query
    ) -> list[Outcome] | object | None:
        """The outcome of each state of ``query`` in the first reply, if it fits the query;
        ``_ALONE`` if the replica speaks no batch messages; None if there was no reply
        (replica gone, deadline passed: a miss) or it did not fit (the replica is then out of
        rotation): the query is then retried elsewhere."""
        reply = first_reply(replies, reply_spin(len(query.indices), self.spin))
        if reply is None or _from_zenoh(reply):
            if replica is not SHARED:
                self._rotation.missed(replica)
            return None
        ok = reply.ok is not None
        payload = (reply.ok if ok else reply.err).payload.to_bytes()
        if refuses_batches(query, ok, payload):
            if replica is not SHARED:
                self._rotation.answered(replica)
                self._unbatched.add(replica)
            return _ALONE
        outcomes, problem = read_reply(query, ok, payload)
        if problem is None:
            if replica is not SHARED:
                self._rotation.answered(replica)
            return outcomes
        self.rejected_replies += 1
        log.event(logging.WARNING, "reply_rejected", replica=replica, problem=problem)
        if replica is not SHARED:
            self._rotation.reject(replica)
        return None

    def _probe(self, replica: str, on_answer: Callable[[], None]) -> None:
        """Ask a suspended replica for its status; ``on_answer()`` when it replies."""

        def on_reply(reply: zenoh.Reply) -> None:
            if reply.ok is not None:
                on_answer()

        with contextlib.suppress(zenoh.ZError):  # the session is closing
            self._session.get(
                self.keys.replica_status(replica), handler=on_reply, timeout=PROBE_TIMEOUT_S
            )


def _close(session: zenoh.Session, follower: threading.Thread) -> None:
    """Close ``session``, then wait for the thread that reads its liveliness handler to end: a
    daemon thread still inside Zenoh when the interpreter finalises is unwound through Rust
    frames, which aborts the process ("FATAL: exception not rethrown")."""
    session.close()
    if follower.is_alive() and follower is not threading.current_thread():
        follower.join(timeout=FOLLOWER_JOIN_S)


def _from_zenoh(reply: zenoh.Reply) -> bool:
    """Whether ``reply`` is Zenoh's own error (``Timeout``, from this session or a node on the
    way), not a replica's: replicas send their errors as JSON."""
    return reply.err is not None and str(reply.err.encoding) != str(JSON)
