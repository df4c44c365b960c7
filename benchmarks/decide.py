"""Benchmark of one in-process request: ``handle(payload)`` (decode, game, payoffs, solve, encode).

Median and p99 per example world state and method against the targets (median <= 150 µs,
p99 <= 1 ms); the rows are timed in interleaved rounds. Beside the wall time, the median CPU
time of the calling thread (``cpu µs``): on a machine shared with other work a call's wall
time includes the time it waited for a core, its CPU time does not. ``--check`` exits 1 if
any row misses. ``--against CHECKOUT`` times the same rows with another checkout's code too
(a git worktree of an older commit, in a subprocess), round by round in turn with this code,
and reports both sides and their ratio: on a loaded machine the one comparison that holds.
``--batch N`` times batch messages of N copies of each state instead (the figures per state).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from qgdm_service.world.codec import decode_error, encode_batch
from qgdm_service.world.handler import handle
from qgdm_service.world.schema import METHODS

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "world"
TARGET_MEDIAN_US = 150.0
TARGET_P99_US = 1000.0
OTHER_CHECKOUT = """
import json, sys, time
from qgdm_service.world.handler import handle
payloads = [p.encode() for p in json.loads(sys.stdin.readline())]
accepted = [handle(p)[1] for p in payloads]
for payload in payloads:  # the same untimed warm-up as this side's
    for _ in range(int(sys.argv[1])):
        handle(payload)
print(json.dumps(accepted), flush=True)
clock, cpu = time.perf_counter_ns, time.thread_time_ns
for line in sys.stdin:
    rows = []
    for payload in payloads:
        wall, used = [], []
        for _ in range(int(line)):
            start, start_cpu = clock(), cpu()
            handle(payload)
            used.append(cpu() - start_cpu)
            wall.append(clock() - start)
        rows.append([wall, used])
    print(json.dumps(rows), flush=True)
"""
"""The other checkout's side of ``--against``: it reads the payloads, warms up on each as this
side does (``argv[1]`` calls), says which it accepts, then times a round of ``handle`` calls per
row for each line it reads (ns, wall and thread CPU)."""


def payloads(method: str) -> dict[str, bytes]:
    """Each example world state, as wire bytes, with ``method`` set."""
    out = {}
    for path in sorted(EXAMPLES.glob("*.json")):
        request = json.loads(path.read_bytes())
        request["method"] = method
        out[path.stem] = json.dumps(request, separators=(",", ":")).encode()
    return out


def checked(payload: bytes) -> bytes:
    """``payload`` after one real request, raising if the service rejects it."""
    reply, ok = handle(payload)
    if not ok:
        error = decode_error(reply)
        raise RuntimeError(f"request rejected: {error.code} at {error.path}: {error.message}")
    return payload


def time_handle(payload: bytes, calls: int) -> np.ndarray:
    """Wall and thread CPU time of each of ``calls`` calls of ``handle(payload)``, µs,
    shape ``(2, calls)``."""
    samples = np.empty((2, calls))
    clock, cpu = time.perf_counter_ns, time.thread_time_ns
    for i in range(calls):
        start, start_cpu = clock(), cpu()
        handle(payload)
        samples[1, i] = cpu() - start_cpu
        samples[0, i] = clock() - start
    return samples / 1e3


class OtherCheckout:
    """The code of another checkout, timing the same payloads in a subprocess of its own."""

    def __init__(self, checkout: Path, payloads: list[bytes], warmup: int) -> None:
        env = {**os.environ, "PYTHONPATH": str(checkout.resolve())}
        self.process = subprocess.Popen(
            [sys.executable, "-c", OTHER_CHECKOUT, str(warmup)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            cwd=checkout,
            env=env,
        )
        self._send(json.dumps([p.decode() for p in payloads]))
        self.accepted: list[bool] = json.loads(self._reply())
        """Per payload: whether that code decides it (an older one may not know the method)."""

    def _send(self, line: str) -> None:
        assert self.process.stdin is not None
        self.process.stdin.write(line + "\n")
        self.process.stdin.flush()

    def time_rows(self, calls: int) -> list[np.ndarray]:
        """Wall and thread CPU time of ``calls`` calls per payload, µs, ``(2, calls)`` each."""
        self._send(str(calls))
        return [np.array(row) / 1e3 for row in json.loads(self._reply())]

    def _reply(self) -> str:
        assert self.process.stdout is not None
        reply = self.process.stdout.readline()
        if not reply:
            raise RuntimeError("the other checkout's process ended (is it a checkout?)")
        return reply

    def close(self) -> None:
        assert self.process.stdin is not None
        self.process.stdin.close()
        self.process.wait(timeout=30)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="benchmarks.decide", description=__doc__)
    parser.add_argument("--repeat", type=int, default=1000, help="timed calls per row")
    parser.add_argument("--warmup", type=int, default=100, help="untimed calls per row first")
    parser.add_argument(
        "--rounds",
        type=int,
        default=10,
        help="rows are timed in this many interleaved rounds, so a burst of load on the shared "
        "machine spreads over all rows instead of ruining one",
    )
    parser.add_argument("--method", action="append", choices=METHODS, help="default: all")
    parser.add_argument("--check", action="store_true", help="exit 1 if any row misses")
    parser.add_argument(
        "--against",
        type=Path,
        metavar="CHECKOUT",
        help="also time the rows with this checkout's code (e.g. `git worktree add DIR COMMIT`), "
        "in turn with this code every round, and report old/new side by side",
    )
    parser.add_argument(
        "--batch",
        type=int,
        default=1,
        metavar="N",
        help="time batch messages of N copies of each state (figures per state)",
    )
    args = parser.parse_args(argv)
    load_before = os.getloadavg()[0]
    rows = [
        (name, method, checked(payload))
        for method in args.method or METHODS
        for name, payload in payloads(method).items()
    ]
    if args.batch > 1:
        rows = [(n, m, encode_batch([p] * args.batch, "bench")) for n, m, p in rows]
    for _name, _method, payload in rows:
        time_handle(payload, args.warmup)
    per_round = max(1, args.repeat // args.rounds)
    other = (
        None
        if args.against is None
        else OtherCheckout(args.against, [p for *_, p in rows], args.warmup)
    )
    samples, other_samples = [], []
    try:
        if other is not None:
            other.time_rows(args.warmup)
        for round_index in range(args.rounds):
            if other is not None and round_index % 2:
                other_samples.append(other.time_rows(per_round))
            samples.append([time_handle(p, per_round) for _n, _m, p in rows])
            if other is not None and not round_index % 2:
                other_samples.append(other.time_rows(per_round))
    finally:
        if other is not None:
            other.close()
    what = "handle(payload)" if args.batch == 1 else f"handle(batch of {args.batch}) per state"
    print(f"decide: {what} in-process, {per_round * args.rounds} calls per row "
          f"({args.rounds} interleaved rounds) after {args.warmup} warm-up; "
          f"{platform.python_implementation()} {platform.python_version()}, "
          f"{platform.machine()}")  # fmt: skip
    print(f"target: median <= {TARGET_MEDIAN_US:g} µs, p99 <= {TARGET_P99_US:g} µs")
    against = "" if other is None else f" {'old med':>8} {'old cpu':>8} {'cpu new/old':>11}"
    print(f"{'scenario':<14} {'method':<10} {'bytes':>6} {'median µs':>10} {'p99 µs':>9} "
          f"{'cpu µs':>8}  result{against}")  # fmt: skip
    missed = 0
    for i, (name, method, payload) in enumerate(rows):
        wall, cpu = np.concatenate([r[i] for r in samples], axis=1) / args.batch
        median, p99 = np.percentile(wall, [50, 99])
        ok = median <= TARGET_MEDIAN_US and p99 <= TARGET_P99_US
        missed += not ok
        size = len(payload) // args.batch
        line = (f"{name:<14} {method:<10} {size:>6} {median:>10.1f} {p99:>9.1f} "
                f"{np.median(cpu):>8.1f}  {'PASS' if ok else 'MISS'}")  # fmt: skip
        if other is not None and not other.accepted[i]:
            line += f"   {'rejected by the other checkout':>29}"
        elif other is not None:
            old_wall, old_cpu = np.concatenate([r[i] for r in other_samples], axis=1) / args.batch
            line += (f"   {np.median(old_wall):>8.1f} {np.median(old_cpu):>8.1f} "
                     f"{np.median(cpu) / np.median(old_cpu):>11.3f}")  # fmt: skip
        print(line)
    print(f"{missed} row(s) missed the target" if missed else "all rows met the target")
    print(f"load average (1 min) before / after: {load_before:.2f} / {os.getloadavg()[0]:.2f}")
    return 1 if args.check and missed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
