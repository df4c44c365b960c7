"""The wire alone, as a yardstick for the benchmarks that go through the service: a raw Zenoh
echo server (one queryable replying its payload, in its own process on 127.0.0.1) and a client
that sends each message the service would carry through that echo, then decides in-process.

:class:`WireThenLocal` is what a front end would pay if the service added nothing to the
transport: the same messages cross the same Zenoh hops (a world state, or a batch message for
:meth:`~WireThenLocal.decide_many`), and the decisions are the in-process client's, so the
episodes are the same as in-process.
"""

from __future__ import annotations

import argparse
import select
import subprocess
import sys
import time
from collections.abc import Iterable
from pathlib import Path

import zenoh

from qgdm_service.service import InProcessClient
from qgdm_service.service.client import Pending, WorldInput, reply_spin, to_payload
from qgdm_service.service.embedded import free_loopback_port
from qgdm_service.service.transport import build_config, first_reply, open_session
from qgdm_service.world.codec import encode_batch
from qgdm_service.world.schema import DecisionMsg

ROOT = Path(__file__).resolve().parent.parent
ECHO_KEY = "qgdm-bench/echo"
BARE_KEY = "qgdm-bench/bare"
READY_TIMEOUT_S = 20.0
ECHO_TIMEOUT_S = 2.0


def serve_echo(listen: str) -> None:
    """The raw echo: one queryable, replies with the query's payload (run in its own process)."""
    session = open_session(build_config(listen=[listen]))
    queryable = session.declare_queryable(ECHO_KEY, zenoh.handlers.FifoChannel(4096), complete=True)
    print("echo: ready", flush=True)
    for query in queryable.handler:
        with query:
            query.reply(ECHO_KEY, query.payload.to_bytes() if query.payload else b"")


def serve_bare_decider(listen: str) -> None:
    """A bare decider: one queryable whose only code is ``handle`` and its reply, in its own
    process, prepared as a replica is (:func:`~qgdm_service.service.server.prepare_to_decide`),
    but without the replica's workers, counters, token and checks. The service minus this is the
    service's own cost; this minus the echo is what deciding in another process costs."""
    from qgdm_service.service.server import prepare_to_decide
    from qgdm_service.world.handler import handle

    session = open_session(build_config(listen=[listen]))
    prepare_to_decide()
    queryable = session.declare_queryable(BARE_KEY, zenoh.handlers.FifoChannel(4096), complete=True)
    print("bare decider: ready", flush=True)
    for query in queryable.handler:
        with query:
            query.reply(BARE_KEY, handle(query.payload.to_bytes() if query.payload else b"")[0])


def add_cpu_latency_option(parser: argparse.ArgumentParser) -> None:
    """``--cpu-latency-us US``: start the benchmark's replicas with ``qgdm serve
    --cpu-latency-us US``."""
    parser.add_argument(
        "--cpu-latency-us",
        type=int,
        metavar="US",
        help="start the benchmark's replica(s) with qgdm serve --cpu-latency-us US (needs root; "
        "machine-wide)",
    )


def say_cpu_latency(microseconds: int | None) -> None:
    """Print the CPU latency bound the benchmark's replicas hold, if any (it is machine-wide,
    so every path of the run is measured under it)."""
    if microseconds is not None:
        print(
            f"every CPU's wake-up latency held at {microseconds} µs (qgdm serve --cpu-latency-us)"
        )


def start_ready(command: list[str], processes: list[subprocess.Popen]) -> subprocess.Popen:
    """Start a server process (kept in ``processes``) and wait for its ready line on stdout."""
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, cwd=ROOT, text=True
    )
    processes.append(process)
    deadline = time.monotonic() + READY_TIMEOUT_S
    while time.monotonic() < deadline and process.poll() is None:
        if select.select([process.stdout], [], [], 0.1)[0] and "ready" in process.stdout.readline():
            return process
    raise RuntimeError(f"not ready within {READY_TIMEOUT_S:g} s: {' '.join(command)}")


def start_echo(listen: str, processes: list[subprocess.Popen]) -> subprocess.Popen:
    """A raw echo server process listening on ``listen``, once ready."""
    code = f"from benchmarks._wire import serve_echo; serve_echo({listen!r})"
    return start_ready([sys.executable, "-c", code], processes)


def start_bare_decider(listen: str, processes: list[subprocess.Popen]) -> subprocess.Popen:
    """A bare decider process (:func:`serve_bare_decider`) listening on ``listen``, once ready."""
    code = f"from benchmarks._wire import serve_bare_decider; serve_bare_decider({listen!r})"
    return start_ready([sys.executable, "-c", code], processes)


class WireThenLocal:
    """``with WireThenLocal() as client:`` a raw echo server for the block, and the client
    interface (``decide``, ``decide_many``): each call's message crosses the echo, then the
    in-process client decides it."""

    overlaps = True
    """:meth:`submit_many` returns while its message crosses the echo (as the service's client)."""

    def __init__(self) -> None:
        self.endpoint = f"tcp/127.0.0.1:{free_loopback_port()}"
        self._processes: list[subprocess.Popen] = []
        self._session: zenoh.Session | None = None
        self._local = InProcessClient()

    def __enter__(self) -> WireThenLocal:
        try:
            start_echo(self.endpoint, self._processes)
            self._session = open_session(build_config(connect=[self.endpoint], default_listen=[]))
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the session and stop the echo server."""
        if self._session is not None:
            self._session.close()
            self._session = None
        for process in self._processes:
            process.kill()
            process.wait(timeout=10)
            if process.stdout is not None:
                process.stdout.close()
        self._processes.clear()

    def decide(self, state: WorldInput) -> DecisionMsg:
        """One world state: its message echoed, then decided in-process."""
        self._echo(to_payload(state))
        return self._local.decide(state)

    def decide_many(self, states: Iterable[WorldInput]) -> list[DecisionMsg]:
        """Many world states: one batch message echoed (one state: the state), then decided
        in-process."""
        return self.submit_many(states).result()

    def submit_many(self, states: Iterable[WorldInput]) -> Pending:
        """:meth:`decide_many`'s message sent to the echo now; :meth:`Pending.result` waits
        for the echo, then decides in-process (the wire overlaps the caller's work, as the
        service's does with :meth:`QGDMClient.submit_many`)."""
        states = list(states)
        payloads = [to_payload(state) for state in states]
        if len(payloads) == 1:
            replies = self._send(payloads[0])
        elif payloads:
            replies = self._send(encode_batch(payloads, "wire"))

        def complete() -> list[DecisionMsg]:
            if payloads:
                self._wait(replies, len(payloads))
            return self._local.decide_many(states)

        return Pending(complete)

    def _echo(self, payload: bytes) -> None:
        """Send one world state through the echo and wait for it."""
        self._wait(self._send(payload), 1)

    def _send(self, payload: bytes) -> zenoh.handlers.Handler:
        assert self._session is not None, "use WireThenLocal in a with block"
        return self._session.get(ECHO_KEY, payload=payload, timeout=ECHO_TIMEOUT_S)

    def _wait(self, replies: zenoh.handlers.Handler, states: int) -> None:
        """Wait for the echo of a message of ``states`` world states as the service's client
        waits for its reply (polling first, as it does for few states)."""
        reply = first_reply(replies, reply_spin(states))
        if reply is None or reply.ok is None:
            raise RuntimeError("the raw echo did not answer")
