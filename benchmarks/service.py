"""Benchmark of the decision service over Zenoh against a raw Zenoh echo and against deciding
in-process, in the same run.

Starts a raw echo server (a Zenoh queryable replying its payload), a bare decider (a queryable
that only calls ``handle``: :func:`~benchmarks._wire.serve_bare_decider`) and ``qgdm serve``
replicas as separate processes on 127.0.0.1, then measures with
``examples/world/merge-2p.json``, in interleaved rounds (echo, bare decider, service,
in-process, one after the other, so load on the shared machine hits them alike): one decision's
round trip (p50 / p99; the bare decider splits what the service adds to the echo and
in-process into what deciding in another process costs and what the service's own code does),
a batch of ``--batch`` states per call (``decide_many``) per decision, sustained throughput
with one and four client threads against one and then two replicas, and each replica's RSS.
Targets: decision p50 <= in-process p50 + 1.3x echo p50 (the service costs little more than the
wire), p99 <= in-process p99 + 4x echo p99; a batch of 50 <= 1.25x the in-process cost per
decision; >= 10,000 decisions/s from one replica with batches of 50; two replicas >= 1.6x one;
RSS <= 200 MB.
``--oversized-mb N`` then sends one N MB query to a replica while another client keeps deciding:
its peak RSS must grow by <= 32 MB (Zenoh drops the message as it arrives) and the other
client's slowest decision take <= 0.1 s. ``--check`` exits 1 on a MISS.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from importlib.metadata import version
from pathlib import Path

import numpy as np
import zenoh

from benchmarks._wire import (
    BARE_KEY,
    ECHO_KEY,
    add_cpu_latency_option,
    say_cpu_latency,
    start_bare_decider,
    start_echo,
    start_ready,
)
from qgdm_service.service import InProcessClient, QGDMClient
from qgdm_service.service.client import reply_spin
from qgdm_service.service.embedded import free_loopback_port
from qgdm_service.service.transport import build_config, first_reply, open_session
from qgdm_service.world.handler import handle

ROOT = Path(__file__).resolve().parent.parent
PAYLOAD = (ROOT / "examples" / "world" / "merge-2p.json").read_bytes()
NAMESPACE = "qgdm-bench"
P50_ECHOES, P99_ECHOES = 1.3, 4.0
"""A decision may cost its in-process time plus this many echo round trips (p50, p99)."""
BATCH_RATIO = 1.25
"""A batched decision through the service over one in-process decision."""
TARGET_RATE = 10_000.0
"""Decisions/s from one replica with batches of ``DEFAULT_BATCH``."""
DEFAULT_BATCH = 50
SCALE_RATIO = 1.6
TARGET_RSS_MB = 200.0
OVERSIZED_GROWTH_MB = 32.0
OVERSIZED_STALL_S = 0.1


def _free_endpoint() -> str:
    return f"tcp/127.0.0.1:{free_loopback_port()}"


def _replica(
    replica_id: str, listen: str, connect: list[str], processes, cpu_latency_us: int | None
) -> subprocess.Popen:
    command = [sys.executable, "-m", "qgdm_service.cli", "serve", "--listen", listen]
    command += ["--replica-id", replica_id, "--namespace", NAMESPACE, "--log-level", "warning"]
    for endpoint in connect:
        command += ["--connect", endpoint]
    if cpu_latency_us is not None:
        command += ["--cpu-latency-us", str(cpu_latency_us)]
    return start_ready(command, processes)


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError(f"no VmRSS for pid {pid}")


def interleaved(calls: dict[str, Callable[[], object]], count: int) -> dict[str, np.ndarray]:
    """Wall time of ``count`` rounds of every call one after the other, µs per call and
    name, after 100 untimed rounds: a burst of load hits every call alike. Each round starts
    one call further on, so that no call always follows the same one (what ran just before a
    call, a round trip or a computation, is part of that call's conditions)."""
    for _ in range(100):
        for call in calls.values():
            call()
    samples = {name: np.empty(count) for name in calls}
    order = list(calls.items())
    clock = time.perf_counter_ns
    for i in range(count):
        shift = i % len(order)
        for name, call in order[shift:] + order[:shift]:
            start = clock()
            call()
            samples[name][i] = clock() - start
    return {name: times / 1e3 for name, times in samples.items()}


def _peak_rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def _oversized(endpoint: str, pid: int, megabytes: int, client: QGDMClient) -> tuple[float, float]:
    """Send one ``megabytes`` MB query to the replica at ``endpoint`` while ``client`` keeps
    deciding; return the replica's peak-RSS growth (MB) and the client's slowest decision (s)."""
    before = _peak_rss_mb(pid)
    pad = b"x" * (megabytes << 20)
    payload = zenoh.ZBytes(b'{"request_id":"oversized","pad":"' + pad + b'"}')
    done = threading.Event()
    session = open_session(build_config(connect=[endpoint]))  # the sender's copies come first

    def send() -> None:
        list(session.get(f"{NAMESPACE}/replica/A/decide", payload=payload, timeout=15.0))
        done.set()

    threading.Thread(target=send, daemon=True).start()
    slowest = 0.0
    while not done.is_set():
        started = time.perf_counter()
        client.decide(PAYLOAD)
        slowest = max(slowest, time.perf_counter() - started)
    session.close()
    return _peak_rss_mb(pid) - before, slowest


def _cpu_s(pid: int) -> float:
    """User + system CPU time of process ``pid`` so far, s (from /proc/<pid>/stat)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Row:
    """One rate row: replies/s and the CPU µs per reply of the client and of the servers."""

    def __init__(self, rate: float, replies: int, client_cpu: float, server_cpu: float) -> None:
        self.rate = rate
        self.client_us = client_cpu / max(replies, 1) * 1e6
        self.server_us = server_cpu / max(replies, 1) * 1e6


def _throughput(
    batch_call: Callable[[], int], threads: int, seconds: float, servers: list[int]
) -> Row:
    """Replies per second with ``threads`` threads each calling ``batch_call`` back to back."""
    cpu_before = time.process_time(), sum(_cpu_s(pid) for pid in servers)
    stop = threading.Event()
    counts = [0] * threads

    def run(slot: int) -> None:
        while not stop.is_set():
            counts[slot] += batch_call()

    workers = [threading.Thread(target=run, args=(i,)) for i in range(threads)]
    start = time.perf_counter()
    for worker in workers:
        worker.start()
    time.sleep(seconds)
    stop.set()
    for worker in workers:
        worker.join(timeout=30)
    elapsed = time.perf_counter() - start
    client_cpu = time.process_time() - cpu_before[0]
    server_cpu = sum(_cpu_s(pid) for pid in servers) - cpu_before[1]
    return Row(sum(counts) / elapsed, sum(counts), client_cpu, server_cpu)


def _batch_payload(batch: int) -> bytes:
    """``batch`` copies of the world state as one JSON array: what the echo carries for a batch."""
    return b"[" + b",".join([PAYLOAD] * batch) + b"]"


def _echo_batch(session: zenoh.Session, batch: int) -> Callable[[], int]:
    """One echo of a batch's bytes per call (counted as ``batch`` replies), its reply waited
    for as the service's client waits (polling first for few states)."""
    payload = _batch_payload(batch)
    spin = reply_spin(batch)

    def call() -> int:
        reply = first_reply(session.get(ECHO_KEY, payload=payload, timeout=2.0), spin)
        return batch if reply is not None and reply.ok is not None else 0

    return call


def _bare_decision(session: zenoh.Session) -> Callable[[], None]:
    """One decision by the bare decider (:func:`~benchmarks._wire.serve_bare_decider`), its
    reply waited for as the service's client waits."""
    spin = reply_spin(1)

    def call() -> None:
        reply = first_reply(session.get(BARE_KEY, payload=PAYLOAD, timeout=2.0), spin)
        if reply is None or reply.ok is None:
            raise RuntimeError("the bare decider did not answer")

    return call


def _decide_batch(client: QGDMClient, batch: int, fallbacks: list[int]) -> Callable[[], int]:
    def call() -> int:
        decisions = client.decide_many([PAYLOAD] * batch)
        missed = sum(d.fallback for d in decisions)
        fallbacks[0] += missed
        return batch - missed

    return call


def _wait_for_replicas(client: QGDMClient, expected: list[str]) -> None:
    deadline = time.monotonic() + 10
    while client.replicas != expected:
        if time.monotonic() > deadline:
            raise RuntimeError(f"replicas {client.replicas}, expected {expected}")
        time.sleep(0.01)


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="benchmarks.service", description=__doc__)
    parser.add_argument("--requests", type=int, default=1000, help="sequential round trips")
    parser.add_argument("--batches", type=int, default=100, help="timed batches per path")
    parser.add_argument("--seconds", type=float, default=2.5, help="duration of a rate row")
    parser.add_argument("--batch", type=int, default=DEFAULT_BATCH, help="states per batch")
    parser.add_argument("--oversized-mb", type=int, default=0, help="size of one oversized query")
    add_cpu_latency_option(parser)
    parser.add_argument("--check", action="store_true", help="exit 1 on any MISS")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()[0]
    print(f"service: {len(PAYLOAD)} B merge-2p world state over Zenoh tcp/127.0.0.1; "
          f"{args.requests} interleaved round trips, {args.batches} batches of {args.batch}, "
          f"{args.seconds:g} s per rate row; {platform.python_implementation()} "
          f"{platform.python_version()}, eclipse-zenoh {version('eclipse-zenoh')}, "
          f"{os.cpu_count()} CPUs")  # fmt: skip
    say_cpu_latency(args.cpu_latency_us)
    processes: list[subprocess.Popen] = []
    echo_at, bare_at = _free_endpoint(), _free_endpoint()
    a_at, b_at = _free_endpoint(), _free_endpoint()
    local = InProcessClient()
    batch = [PAYLOAD] * args.batch
    try:
        start_echo(echo_at, processes)
        start_bare_decider(bare_at, processes)
        replica_a = _replica("A", a_at, [], processes, args.cpu_latency_us)
        raw = open_session(build_config(connect=[echo_at, bare_at], default_listen=[]))
        client = QGDMClient([a_at, b_at], timeout=2.0, namespace=NAMESPACE)
        _wait_for_replicas(client, ["A"])
        fallbacks = [0]
        echo_batch = _echo_batch(raw, args.batch)
        single = interleaved(
            {
                "echo": _echo_batch(raw, 1),
                "bare decider": _bare_decision(raw),
                "service": lambda: client.decide(PAYLOAD),
                "in-process": lambda: handle(PAYLOAD),
            },
            args.requests,
        )
        batched = interleaved(
            {
                "echo": echo_batch,
                "service": lambda: client.decide_many(batch),
                "in-process": lambda: local.decide_many(batch),
            },
            args.batches,
        )
        rows: dict[tuple[str, int], Row] = {}
        one = [replica_a.pid]
        for threads in (1, 4):
            rows["echo", threads] = _throughput(
                echo_batch, threads, args.seconds, [processes[0].pid]
            )
            decide = _decide_batch(client, args.batch, fallbacks)
            rows["1 replica", threads] = _throughput(decide, threads, args.seconds, one)
        replica_b = _replica("B", b_at, [a_at], processes, args.cpu_latency_us)
        _wait_for_replicas(client, ["A", "B"])
        both = [replica_a.pid, replica_b.pid]
        for threads in (1, 4):
            decide = _decide_batch(client, args.batch, fallbacks)
            rows["2 replicas", threads] = _throughput(decide, threads, args.seconds, both)
        rss = max(_rss_mb(replica_a.pid), _rss_mb(replica_b.pid))
        if args.oversized_mb:
            growth, slowest = _oversized(a_at, replica_a.pid, args.oversized_mb, client)
        client.close()
        raw.close()
    finally:
        for process in processes:
            process.kill()
            process.wait(timeout=10)
            process.stdout.close()

    p50 = {name: np.percentile(times, 50) for name, times in single.items()}
    p99 = {name: np.percentile(times, 99) for name, times in single.items()}
    per_decision = {name: np.median(times) / args.batch for name, times in batched.items()}
    print(f"{'round trip (µs)':<22} {'p50':>8} {'p99':>8} {'batch, per state':>17}")
    for name in single:
        batched_us = f"{per_decision[name]:>17.1f}" if name in per_decision else f"{'-':>17}"
        print(f"{name:<22} {p50[name]:>8.0f} {p99[name]:>8.0f} {batched_us}")
    elsewhere = p50["bare decider"] - p50["echo"] - p50["in-process"]
    own = p50["service"] - p50["bare decider"]
    print(f"p50: deciding in another process costs {elsewhere:.0f} µs more than the echo and "
          f"in-process together (bare decider); the service's own code (replica, client) "
          f"{own:.0f} µs more than the bare decider; the target allows "
          f"{(P50_ECHOES - 1) * p50['echo']:.0f} µs for both")  # fmt: skip
    print(f"{'rate':<22} {'threads':>7} {'replies/s':>10} {'client CPU µs':>14} "
          f"{'server CPU µs':>14}  (CPU per reply; batches of {args.batch})")  # fmt: skip
    for (name, threads), row in rows.items():
        print(f"{name:<22} {threads:>7} {row.rate:>10.0f} {row.client_us:>14.0f} "
              f"{row.server_us:>14.0f}")  # fmt: skip
    one = max(rows["1 replica", 1].rate, rows["1 replica", 4].rate)
    two = max(rows["2 replicas", 1].rate, rows["2 replicas", 4].rate)
    p50_limit = p50["in-process"] + P50_ECHOES * p50["echo"]
    p99_limit = p99["in-process"] + P99_ECHOES * p99["echo"]
    batch_ratio = per_decision["service"] / per_decision["in-process"]
    checks = [
        (f"decision p50 {p50['service']:.0f} µs <= in-process {p50['in-process']:.0f} + "
         f"{P50_ECHOES:g}x echo {p50['echo']:.0f} = {p50_limit:.0f} µs",
         p50["service"] <= p50_limit),
        (f"decision p99 {p99['service']:.0f} µs <= in-process {p99['in-process']:.0f} + "
         f"{P99_ECHOES:g}x echo {p99['echo']:.0f} = {p99_limit:.0f} µs",
         p99["service"] <= p99_limit),
        (f"batch of {args.batch}: {per_decision['service']:.1f} µs per decision <= "
         f"{BATCH_RATIO:g}x in-process {per_decision['in-process']:.1f} µs ({batch_ratio:.2f}x)",
         batch_ratio <= BATCH_RATIO),
        (f"one replica {one:.0f} decisions/s (batches of {args.batch}) >= {TARGET_RATE:g}",
         one >= TARGET_RATE),
        (f"two replicas {two:.0f}/s >= {SCALE_RATIO:g}x one replica ({two / one:.2f}x)",
         two >= SCALE_RATIO * one),
        (f"replica RSS {rss:.0f} MB <= {TARGET_RSS_MB:g} MB", rss <= TARGET_RSS_MB),
        (f"no fallback decision during the run ({fallbacks[0]})", fallbacks[0] == 0),
    ]  # fmt: skip
    if args.oversized_mb:
        checks += [
            (f"{args.oversized_mb} MB query: replica peak RSS +{growth:.0f} MB <= "
             f"{OVERSIZED_GROWTH_MB:g} MB", growth <= OVERSIZED_GROWTH_MB),
            (f"meanwhile another client's slowest decision {slowest * 1e3:.0f} ms <= "
             f"{OVERSIZED_STALL_S * 1e3:g} ms", slowest <= OVERSIZED_STALL_S),
        ]  # fmt: skip
    for text, ok in checks:
        print(f"{_verdict(ok)}  {text}")
    print(f"load average (1 min) before / after: {load_before:.2f} / {os.getloadavg()[0]:.2f}")
    return 1 if args.check and not all(ok for _, ok in checks) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
