"""Benchmark of what one replica spends per decision: the CPU time of a ``qgdm serve`` process
answering batch messages, per world state.

A replica of this checkout (and, with ``--against CHECKOUT``, one of another checkout's code, a
git worktree of an older commit) on 127.0.0.1 answers ``--rounds`` rounds of ``--per-round``
batch messages of ``--batch`` copies of an example world state, sent one after the other; with
two replicas the rounds alternate between them (in turn first), so load from other jobs on a
shared machine hits both alike. Reported per decision: each replica's CPU time (user + system,
from ``/proc``) and the client's wall time, and the ratio new/old. One core at this CPU cost
gives ``1e6 / cpu`` decisions/s, so the target is the service benchmark's one replica at
10,000/s: at most 100 µs of this checkout's replica per decision (``--check`` exits 1 if not).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import select
import subprocess
import sys
import time
from pathlib import Path

from qgdm_service.service.embedded import free_loopback_port
from qgdm_service.service.transport import build_config, open_session
from qgdm_service.world.codec import encode_batch

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples" / "world"
READY_TIMEOUT_S = 30.0
TARGET_CPU_US = 100.0
"""A replica's CPU per decision in batches: one core then gives 10,000 decisions/s."""


def _cpu_s(pid: int) -> float:
    """User + system CPU time of process ``pid`` so far, s."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _replica(side: str, checkout: Path) -> tuple[subprocess.Popen, str]:
    """A ``qgdm serve`` replica running ``checkout``'s code, once ready, and its endpoint."""
    endpoint = f"tcp/127.0.0.1:{free_loopback_port()}"
    command = [sys.executable, "-m", "qgdm_service.cli", "serve", "--listen", endpoint]
    command += ["--replica-id", side, "--namespace", f"cpu-{side}", "--log-level", "warning"]
    env = dict(os.environ, PYTHONPATH=str(checkout))
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, cwd=checkout, env=env, text=True
    )
    deadline = time.monotonic() + READY_TIMEOUT_S
    while time.monotonic() < deadline and process.poll() is None:
        if select.select([process.stdout], [], [], 0.1)[0] and "ready" in process.stdout.readline():
            return process, endpoint
    process.kill()
    raise RuntimeError(f"replica of {checkout} not ready within {READY_TIMEOUT_S:g} s")


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="benchmarks.replica_cpu", description=__doc__)
    parser.add_argument("--example", default="merge-2p", help="example world state (name)")
    parser.add_argument("--method", default=None, help="method (default: the example's)")
    parser.add_argument("--batch", type=int, default=50, help="states per batch message")
    parser.add_argument("--rounds", type=int, default=20, help="rounds per replica")
    parser.add_argument("--per-round", type=int, default=20, help="batch messages per round")
    parser.add_argument("--against", type=Path, help="also a replica of this checkout's code")
    parser.add_argument("--check", action="store_true", help="exit 1 if the target is missed")
    args = parser.parse_args(argv)
    request = json.loads((EXAMPLES / f"{args.example}.json").read_bytes())
    if args.method:
        request["method"] = args.method
    state = json.dumps(request, separators=(",", ":")).encode()
    message = encode_batch([state] * args.batch, "replica-cpu")
    load_before = os.getloadavg()[0]
    sides = {"new": ROOT} | ({"old": args.against.resolve()} if args.against else {})
    replicas: dict[str, tuple[subprocess.Popen, str]] = {}
    try:
        for side, checkout in sides.items():
            replicas[side] = _replica(side, checkout)
        session = open_session(build_config(connect=[ep for _p, ep in replicas.values()]))
        time.sleep(1.0)  # both routes established

        def send(side: str) -> None:
            key = f"cpu-{side}/replica/{side}/decide"
            (reply,) = session.get(key, payload=message, timeout=5.0)
            if reply.ok is None:
                raise RuntimeError(f"replica {side} did not answer")

        for side in replicas:  # warm-up
            for _ in range(args.per_round):
                send(side)
        cpu = dict.fromkeys(replicas, 0.0)
        wall = dict.fromkeys(replicas, 0.0)
        order = list(replicas)
        for round_ in range(args.rounds):
            for side in order if round_ % 2 == 0 else order[::-1]:
                pid = replicas[side][0].pid
                cpu_start, start = _cpu_s(pid), time.perf_counter()
                for _ in range(args.per_round):
                    send(side)
                wall[side] += time.perf_counter() - start
                cpu[side] += _cpu_s(pid) - cpu_start
        session.close()
    finally:
        for process, _endpoint in replicas.values():
            process.terminate()
            process.wait(timeout=10)
            process.stdout.close()
    decisions = args.rounds * args.per_round * args.batch
    print(f"replica_cpu: {args.example} ({request['method']}), {decisions} decisions per replica "
          f"in batches of {args.batch}, {args.rounds} rounds; {platform.python_implementation()} "
          f"{platform.python_version()}, {os.cpu_count()} CPUs")  # fmt: skip
    for side, checkout in sides.items():
        used, waited = cpu[side] / decisions * 1e6, wall[side] / decisions * 1e6
        print(
            f"{side:<4} {checkout!s:<40} replica CPU {used:6.1f} µs/decision "
            f"(one core: {1e6 / used:,.0f}/s), client wall {waited:6.1f} µs/decision"
        )
    if args.against:
        print(f"CPU new/old {cpu['new'] / cpu['old']:.3f}")
    used = cpu["new"] / decisions * 1e6
    met = used <= TARGET_CPU_US
    print(
        f"{'PASS' if met else 'MISS'}  replica CPU {used:.1f} µs per decision <= {TARGET_CPU_US:g}"
    )
    print(f"load average (1 min) before / after: {load_before:.2f} / {os.getloadavg()[0]:.2f}")
    return 1 if args.check and not met else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
