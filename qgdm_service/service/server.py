"""``qgdm serve``: one replica of the decision service on Zenoh.

A replica answers world states, alone or in batch messages, on ``<ns>/decide`` (Zenoh picks one
replica: failover) and on ``<ns>/replica/<id>/decide`` (this replica: clients spread load over
the live ones), announces itself with the liveliness token ``<ns>/alive/<id>`` and reports its
counters on ``<ns>/status`` and ``<ns>/replica/<id>/status``. A request never kills it;
SIGINT/SIGTERM drain it: the token goes first, in-flight requests are answered, then everything
closes.
"""

from __future__ import annotations

import gc
import json
import logging
import os
import re
import secrets
import signal
import threading
import time
from collections import deque
from collections.abc import Callable
from types import FrameType

import zenoh

from ..world.codec import decode_error, encode
from ..world.decide import load_kernels
from ..world.handler import Handled, respond
from ..world.schema import BATCH_SCHEMA, WORLD_SCHEMA, ErrorMsg
from . import log
from .transport import Keys, open_session

REPLICA_ID = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")
ACCEPTS = (WORLD_SCHEMA, BATCH_SCHEMA)
"""The messages a replica decides (its status says so)."""
LATENCY_WINDOW = 10_000
QUEUE_CAPACITY = 4096
QUIET_S = 0.05
JSON = zenoh.Encoding.APPLICATION_JSON
GC_THRESHOLDS = (100_000, 50, 50)
"""A replica's garbage-collector thresholds (Python's default: 700, 10, 10, which a batch of 50
decisions passes several times over; replica CPU per decision about 0.9x with these)."""


def new_replica_id() -> str:
    """A random short replica id (6 hex digits)."""
    return secrets.token_hex(3)


class Stats:
    """Thread-safe counters and a window of the latest handling times of one replica.

    ``requests`` counts world states (each state of a batch is one), ``messages`` the queries.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.started = time.monotonic()
        self.messages = 0
        self.requests = 0
        self.errors = 0
        self.internal_errors = 0
        self.in_flight = 0
        self.last_activity = time.monotonic()
        self._latencies_us: deque[float] = deque(maxlen=LATENCY_WINDOW)

    def begin(self) -> None:
        with self._lock:
            self.in_flight += 1
            self.last_activity = time.monotonic()

    def record(self, elapsed_us: float, states: int, errors: int, internal: int) -> None:
        """Count one handled message of ``states`` world states, ``errors`` of them rejected
        (``internal`` by a fault of ours), before its reply leaves, so a status sent after the
        reply always includes it."""
        with self._lock:
            self.messages += 1
            self.requests += states
            self.errors += errors
            self.internal_errors += internal
            self._latencies_us.append(elapsed_us)

    def end(self) -> None:
        with self._lock:
            self.in_flight -= 1
            self.last_activity = time.monotonic()

    def idle_for(self) -> float:
        """Seconds since the last request began or ended; 0 while one is in flight."""
        with self._lock:
            return 0.0 if self.in_flight else time.monotonic() - self.last_activity

    def snapshot(self) -> dict[str, object]:
        """Counters and p50/p99 of the handling time (µs) over the latest messages."""
        with self._lock:
            latencies = sorted(self._latencies_us)
            counters = {
                "uptime_s": round(time.monotonic() - self.started, 3),
                "messages": self.messages,
                "requests": self.requests,
                "decisions": self.requests - self.errors,
                "errors": self.errors,
                "internal_errors": self.internal_errors,
                "in_flight": self.in_flight,
            }
        counters["latency_us"] = {
            "p50": _percentile(latencies, 0.50),
            "p99": _percentile(latencies, 0.99),
            "window": len(latencies),
        }
        return counters


def _percentile(ordered: list[float], q: float) -> float | None:
    if not ordered:
        return None
    return round(ordered[min(len(ordered) - 1, int(q * len(ordered)))], 1)


class Replica:
    """The queryables, token and worker threads of one replica on an open session."""

    def __init__(self, session: zenoh.Session, replica_id: str, namespace: str) -> None:
        self.session = session
        self.replica_id = replica_id
        self.keys = Keys(namespace)
        self.stats = Stats()
        self._queryables: list[zenoh.Queryable] = []
        self._workers: list[threading.Thread] = []
        self._token: zenoh.LivelinessToken | None = None

    def start(self) -> None:
        """Declare the decide and status queryables, start the workers, then announce liveness."""
        for key in (self.keys.decide, self.keys.replica_decide(self.replica_id)):
            queryable = self.session.declare_queryable(
                key, zenoh.handlers.FifoChannel(QUEUE_CAPACITY), complete=True
            )
            worker = threading.Thread(
                target=self._work, args=(queryable, key), name=f"qgdm-{key}", daemon=True
            )
            self._queryables.append(queryable)
            self._workers.append(worker)
            worker.start()
        for key in (self.keys.status, self.keys.replica_status(self.replica_id)):
            self._queryables.append(
                self.session.declare_queryable(key, self._status_handler(key), complete=False)
            )
        self._token = self.session.liveliness().declare_token(self.keys.alive(self.replica_id))

    def stop(self, drain_timeout: float = 5.0) -> int:
        """Withdraw the token, answer what is in flight, undeclare; return requests left over."""
        if self._token is not None:
            self._token.undeclare()
            self._token = None
        deadline = time.monotonic() + drain_timeout
        while self.stats.idle_for() < QUIET_S and time.monotonic() < deadline:
            time.sleep(0.005)
        left = self.stats.in_flight
        for queryable in self._queryables:
            queryable.undeclare()
        for worker in self._workers:
            worker.join(timeout=max(0.1, deadline - time.monotonic()))
        return left

    def status(self) -> dict[str, object]:
        """The status JSON object of this replica."""
        identity = {
            "replica": self.replica_id,
            "namespace": self.keys.namespace,
            "pid": os.getpid(),
            "accepts": list(ACCEPTS),
        }
        return identity | self.stats.snapshot()

    def _status_handler(self, key: str) -> Callable[[zenoh.Query], None]:
        """The callback answering status queries on ``key``."""

        def reply(query: zenoh.Query) -> None:
            try:
                with query:
                    query.reply(key, json.dumps(self.status()).encode(), encoding=JSON)
            except zenoh.ZError as exc:
                log.event(logging.WARNING, "reply_failed", key=key, error=exc)

        return reply

    def _work(self, queryable: zenoh.Queryable, key: str) -> None:
        channel = queryable.handler  # not the queryable itself: undeclare() must not wait for us
        while True:
            try:
                query = channel.recv()
            except zenoh.ZError:  # empty and closed: the replica is stopping
                return
            self._answer(query, key)

    def _answer(self, query: zenoh.Query, key: str) -> None:
        """Decide one query and reply; whatever happens, the replica carries on."""
        start = time.perf_counter()
        self.stats.begin()
        try:
            with query:
                payload = query.payload
                handled = _respond_safely(payload.to_bytes() if payload is not None else b"")
                internal = sum(map(_log_if_internal, handled.rejected))
                elapsed_us = (time.perf_counter() - start) * 1e6
                self.stats.record(elapsed_us, handled.states, len(handled.rejected), internal)
                if handled.ok:
                    query.reply(key, handled.reply, encoding=JSON)
                else:
                    query.reply_err(handled.reply, encoding=JSON)
        except zenoh.ZError as exc:  # the querier is gone or its deadline passed
            log.event(logging.WARNING, "reply_failed", key=key, error=exc)
        finally:
            self.stats.end()


def _respond_safely(payload: bytes) -> Handled:
    """``handler.respond`` promises not to raise; should it ever, the message gets an error
    reply."""
    try:
        return respond(payload)
    except Exception as exc:
        log.event(logging.ERROR, "handler_crashed", error=f"{type(exc).__name__}: {exc}")
        error = encode(ErrorMsg("internal", f"internal error: {type(exc).__name__}"))
        return Handled(error, False, 1, [error])


def _log_if_internal(error_payload: bytes) -> bool:
    """Log an ``internal`` error reply (a bug, not bad input); True if it was one."""
    error = decode_error(error_payload)
    if error.code != "internal":
        log.event(logging.DEBUG, "rejected", code=error.code, path=error.path)
        return False
    log.event(logging.ERROR, "internal_error", request_id=error.request_id, error=error.message)
    return True


def prepare_to_decide() -> None:
    """Ready this process to answer decisions: the kernels loaded before the first request
    (which must not wait for them), and what is alive by then (modules, tables, the session)
    kept out of the collector's passes, which are made rarer (a batch's games are short-lived
    and acyclic: the reference counts free them)."""
    load_kernels()
    gc.freeze()
    gc.set_threshold(*GC_THRESHOLDS)


def serve(
    config: zenoh.Config,
    replica_id: str,
    namespace: str,
    drain_timeout: float = 5.0,
    ready: Callable[..., object] = print,
) -> int:
    """Run one replica until SIGINT/SIGTERM, then drain and close; return the exit code 0."""
    stop = threading.Event()

    def on_signal(signum: int, _frame: FrameType | None) -> None:
        log.event(logging.INFO, "signal", signal=signal.Signals(signum).name)
        stop.set()

    listen = ",".join(json.loads(config.get_json("listen/endpoints")) or ["none"])
    session = open_session(config)
    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        prepare_to_decide()
        replica = Replica(session, replica_id, namespace)
        replica.start()
        mode = json.loads(config.get_json("mode"))
        log.event(
            logging.INFO,
            "ready",
            replica=replica_id,
            namespace=namespace,
            mode=mode,
            listen=listen,
            pid=os.getpid(),
        )
        ready(f"qgdm serve: ready replica={replica_id} listen={listen}", flush=True)
        while not stop.wait(0.5):
            pass
        log.event(logging.INFO, "stopping", replica=replica_id, in_flight=replica.stats.in_flight)
        left = replica.stop(drain_timeout)
        summary = replica.stats.snapshot()
        log.event(
            logging.INFO,
            "stopped",
            replica=replica_id,
            requests=summary["requests"],
            errors=summary["errors"],
            unanswered=left,
        )
    finally:
        session.close()
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    return 0
