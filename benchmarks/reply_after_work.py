"""Benchmark of the wire alone when its reply follows some work: a raw Zenoh echo that keeps its
core busy for ``W`` µs before it replies, against the same echo replying at once.

The service benchmark's p50 target allows a decision its in-process time plus 1.3 round trips
of the raw echo. A reply that leaves after a decision's worth of computation is not the echo's
case, though: this measures what the wire alone costs then, with no service code on either side
(the server busy-waits, the client polls for the reply as the service's client does). Per work
``W``: the p50 round trip, what it costs beyond ``W``, the excess over the echo's own p50, and
whether ``W`` + 1.3x echo holds. The rounds are interleaved (each starting one work further on),
so load on the shared machine hits every row alike. A report, no target of its own.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from importlib.metadata import version

import numpy as np
import zenoh

from benchmarks._wire import ECHO_KEY, start_ready
from benchmarks.service import P50_ECHOES, interleaved
from qgdm_service.service.embedded import free_loopback_port
from qgdm_service.service.transport import build_config, first_reply, open_session

PAYLOAD_BYTES = 738
"""About the merge-2p world state's size (the service benchmark's message)."""
WORK_DIGITS = 8
"""The payload starts with the work to do, µs, as this many ASCII digits."""


def serve(listen: str) -> None:
    """The echo that works first: busy-waits the µs its payload starts with, then replies with
    the payload (run in its own process)."""
    session = open_session(build_config(listen=[listen]))
    queryable = session.declare_queryable(ECHO_KEY, zenoh.handlers.FifoChannel(4096), complete=True)
    print("echo: ready", flush=True)
    clock = time.perf_counter
    for query in queryable.handler:
        with query:
            payload = query.payload.to_bytes() if query.payload else b"0" * WORK_DIGITS
            until = clock() + int(payload[:WORK_DIGITS]) * 1e-6
            while clock() < until:
                pass
            query.reply(ECHO_KEY, payload)


def _payload(work_us: int) -> bytes:
    return f"{work_us:0{WORK_DIGITS}d}".encode() + b"x" * (PAYLOAD_BYTES - WORK_DIGITS)


def _caller(session: zenoh.Session, payload: bytes) -> Callable[[], None]:
    """One round trip of ``payload`` through the echo, waited for as the service's client
    waits."""

    def call() -> None:
        if first_reply(session.get(ECHO_KEY, payload=payload, timeout=2.0)) is None:
            raise RuntimeError("the echo did not answer")

    return call


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="benchmarks.reply_after_work", description=__doc__)
    parser.add_argument("--requests", type=int, default=1000, help="round trips per work")
    parser.add_argument(
        "--work", type=int, action="append", help="µs of work before the reply (default: "
        "0, 100, 250, 400; 0 is always measured)"
    )  # fmt: skip
    args = parser.parse_args(argv)
    works = sorted({0, *(args.work or (100, 250, 400))})
    if works[0] < 0:
        parser.error("--work must be >= 0 µs")
    load_before = os.getloadavg()[0]
    print(f"reply_after_work: {PAYLOAD_BYTES} B over Zenoh tcp/127.0.0.1, a raw echo that works "
          f"W µs first; {args.requests} interleaved round trips per W; "
          f"{platform.python_implementation()} {platform.python_version()}, eclipse-zenoh "
          f"{version('eclipse-zenoh')}, {os.cpu_count()} CPUs")  # fmt: skip
    processes: list[subprocess.Popen] = []
    endpoint = f"tcp/127.0.0.1:{free_loopback_port()}"
    code = f"from benchmarks.reply_after_work import serve; serve({endpoint!r})"
    try:
        start_ready([sys.executable, "-c", code], processes)
        with open_session(build_config(connect=[endpoint], default_listen=[])) as session:
            calls = {w: _caller(session, _payload(w)) for w in works}
            times = interleaved(calls, args.requests)
    finally:
        for process in processes:
            process.kill()
            process.wait(timeout=10)
            process.stdout.close()
    p50 = {w: float(np.percentile(t, 50)) for w, t in times.items()}
    echo = p50[0]
    print(f"{'work W µs':>9} {'p50 µs':>8} {'p50 - W':>8} {'over echo':>9}  "
          f"p50 <= W + {P50_ECHOES:g}x echo")  # fmt: skip
    for w in works:
        within = p50[w] <= w + P50_ECHOES * echo
        print(f"{w:>9} {p50[w]:>8.0f} {p50[w] - w:>8.0f} {p50[w] - w - echo:>+9.0f}  "
              f"{'yes' if within else 'no'} ({w + P50_ECHOES * echo:.0f})")  # fmt: skip
    print(f"load average (1 min) before / after: {load_before:.2f} / {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
