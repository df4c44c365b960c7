"""Benchmark of the highway-env client (qgdm-bench): episodes per second, in-process against
over Zenoh, and with one against two worker processes.

Part 1, per scenario (method qgdm-g, one process, seeds 0..N-1): the same episodes are played
with the in-process client and with a :class:`QGDMClient` talking to a ``qgdm serve`` replica
started for the benchmark (:class:`EmbeddedService`, loopback), in alternating rounds (ABBA) so
that load drifts hit both paths alike, and a third way as the yardstick of the wire: each world
state echoed once by a raw Zenoh queryable in its own process, then decided in-process
(:class:`~benchmarks._wire.WireThenLocal`: what the service path would cost if the service added
nothing to the transport). Reported: episodes/s of each path, the share of wall time spent
waiting for decisions, the service's and the wire's wall time over in-process (``wall x``,
``wire x``) and the service's over the wire's (``svc/wire``). Target: the service path costs
<= 10 % more wall time than in-process, per scenario. ``--lockstep K`` plays K episodes side by
side on every path (as ``qgdm-bench run --lockstep K``): their states go out in batch
messages, so the wire's round trip is shared, and over Zenoh (the service, the wire) half of them
simulate while the other half's batch is out. Part 2: the merge and roundabout episodes
on a pool of one and then two spawned worker processes (in-process decisions; the pool is warmed
up first, so process start and imports are not timed; two alternating rounds), with the CPU
the workers got (cores busy = their CPU seconds / wall seconds: below 2 with two workers means
the machine did not give them two cores). Target: two workers >= 1.7x one.
``--check`` exits 1 on a MISS.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import platform
import time
from collections.abc import Sequence
from importlib.metadata import version
from pathlib import Path

from benchmarks._wire import WireThenLocal, add_cpu_latency_option, say_cpu_latency
from qgdm_bench.highway.episode import RunSettings, make_player, run_episode, run_side_by_side
from qgdm_bench.highway.scenarios import SCENARIOS, make_scenario
from qgdm_service.evaluation.metrics import EpisodeRecord
from qgdm_service.evaluation.rows import CLOCK_COLUMNS
from qgdm_service.frontend.executor import Job, Task, init_pool_worker, play_in_pool
from qgdm_service.frontend.service import ServiceOptions
from qgdm_service.service.client import InProcessClient, QGDMClient
from qgdm_service.service.embedded import EmbeddedService

METHOD = "qgdm-g"
SERVICE_OVERHEAD = 0.10
"""The service path may take at most this much more wall time than in-process."""
SCALE_TARGET = 1.7
"""Episodes/s with two workers over one worker."""
POOL_SCENARIOS = ("merge-2p", "merge-3p", "roundabout-2p", "roundabout-3p")


class PathTotals:
    """Wall time and decision waiting of one decision path, summed over rounds."""

    def __init__(self) -> None:
        self.wall = 0.0
        self.waiting = 0.0
        self.episodes = 0
        self.decisions = 0
        self.fallbacks = 0
        self.rows: dict[tuple, tuple] = {}

    def add(self, records: list[EpisodeRecord], wall: float) -> None:
        self.wall += wall
        self.episodes += len(records)
        for r in records:
            self.waiting += r.decision_ms * r.decisions / 1e3
            self.decisions += r.decisions
            self.fallbacks += r.fallbacks
            fields = [f for f in r.__struct_fields__ if f not in CLOCK_COLUMNS]
            self.rows[r.key()] = tuple(getattr(r, f) for f in fields)

    @property
    def rate(self) -> float:
        return self.episodes / self.wall if self.wall else 0.0


def _play(scenario: str, client, episodes: int, envs: list) -> tuple[list, float]:
    """Play episodes 0..episodes-1 of ``scenario``, ``len(envs)`` side by side (one: one at a
    time, as ``qgdm-bench run --lockstep``); their records and the wall time."""
    started = time.perf_counter()
    if len(envs) == 1:
        records = [run_episode(envs[0], client.decide, scenario, METHOD, e, e)
                   for e in range(episodes)]  # fmt: skip
    else:
        records = []
        for first in range(0, episodes, len(envs)):
            group = [(e, e) for e in range(first, min(episodes, first + len(envs)))]
            records += run_side_by_side(envs, client, scenario, METHOD, group)
    return records, time.perf_counter() - started


def compare_paths(
    scenarios: Sequence[str],
    episodes: int,
    highway_episodes: int,
    rounds: int,
    cpu_latency_us: int | None = None,
    lockstep: int = 1,
) -> list[tuple[str, PathTotals, PathTotals, PathTotals]]:
    """Per scenario: totals of the in-process, the service and the wire path over ``rounds``
    rounds (in turn, the order reversed every other round); ``cpu_latency_us``: the replica's
    ``--cpu-latency-us`` (machine-wide, so every path runs under it); ``lockstep``: episodes
    played side by side, in batch messages (two in flight over Zenoh)."""
    results = []
    with (
        EmbeddedService(replica_id="bench-client", cpu_latency_us=cpu_latency_us) as service,
        InProcessClient() as local,
        WireThenLocal() as wire,
        QGDMClient([service.endpoint], timeout=2.0, namespace=service.namespace) as remote,
    ):
        paths = {"local": local, "service": remote, "wire": wire}
        for scenario in scenarios:
            count = highway_episodes if scenario == "highway" else episodes
            envs = [make_scenario(scenario) for _ in range(min(lockstep, count))]
            for client in paths.values():  # warm caches (circuits, envs) first
                _play(scenario, client, len(envs), envs)
            totals = {name: PathTotals() for name in paths}
            for k in range(rounds):
                for name in list(paths) if k % 2 == 0 else list(paths)[::-1]:
                    totals[name].add(*_play(scenario, paths[name], count, envs))
            results.append((scenario, totals["local"], totals["service"], totals["wire"]))
    return results


def _children_cpu_s() -> float:
    """CPU seconds (user + system) used so far by this process's multiprocessing children."""
    total = 0.0
    for child in multiprocessing.active_children():
        try:
            fields = Path(f"/proc/{child.pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    return total


def pool_rates(tasks: list[Task], rounds: int) -> list[tuple[float, float]]:
    """(episodes/s, cores busy) of ``tasks`` on warmed-up pools of one and of two spawned
    worker processes, timed in alternating rounds (the idle pool waits on its queue)."""
    settings = RunSettings(scenarios=POOL_SCENARIOS, methods=(METHOD,), episodes=0)
    job = Job(settings, ServiceOptions(in_process=True), make_player)
    groups = [(task,) for task in tasks]
    context = multiprocessing.get_context("spawn")
    pools = [context.Pool(w, initializer=init_pool_worker, initargs=(job,)) for w in (1, 2)]
    try:
        for w, pool in zip((1, 2), pools, strict=True):
            warm = [(Task(s, METHOD, 1000 + k),) for s in POOL_SCENARIOS for k in range(2 * w)]
            pool.map(play_in_pool, warm, chunksize=1)
        walls, cpus = [0.0, 0.0], [0.0, 0.0]
        for _ in range(rounds):
            for k, pool in enumerate(pools):
                started, cpu = time.perf_counter(), _children_cpu_s()
                for _result in pool.imap_unordered(play_in_pool, groups, chunksize=1):
                    pass
                walls[k] += time.perf_counter() - started
                cpus[k] += _children_cpu_s() - cpu
    finally:
        for pool in pools:
            pool.terminate()
            pool.join()
    return [(rounds * len(tasks) / wall, cpu / wall) for wall, cpu in zip(walls, cpus, strict=True)]


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="benchmarks.bench_client", description=__doc__)
    parser.add_argument(
        "--episodes",
        type=int,
        default=5,
        help="episodes per merge / roundabout scenario, path and round",
    )
    parser.add_argument(
        "--highway-episodes", type=int, default=1, help="episodes of highway per path and round"
    )
    parser.add_argument("--rounds", type=int, default=4, help="alternating rounds per path")
    parser.add_argument(
        "--pool-episodes",
        type=int,
        default=10,
        help="episodes per scenario in the worker comparison",
    )
    parser.add_argument(
        "--scenario", action="append", choices=tuple(SCENARIOS), help="default: every scenario"
    )
    parser.add_argument(
        "--lockstep",
        type=int,
        default=1,
        metavar="K",
        help="episodes played side by side on every path, in batch messages, two in flight over"
        " Zenoh (qgdm-bench run --lockstep; default 1)",
    )
    add_cpu_latency_option(parser)
    parser.add_argument("--check", action="store_true", help="exit 1 on any MISS")
    args = parser.parse_args(argv)  # fmt: skip
    if args.lockstep < 1:
        parser.error(f"--lockstep must be >= 1, got {args.lockstep}")
    started = time.perf_counter()
    load_before = os.getloadavg()[0]
    print(f"bench_client: qgdm-bench episodes, method {METHOD}, seeds 0.., 10 Hz / 2 Hz; "
          f"highway-env {version('highway-env')}, {platform.python_implementation()} "
          f"{platform.python_version()}, {os.cpu_count()} CPUs")  # fmt: skip
    if args.lockstep > 1:
        print(f"episodes side by side: up to {args.lockstep} (two batches in flight over Zenoh)")
    print(f"target: service wall time <= {1 + SERVICE_OVERHEAD:.2f}x in-process per scenario; "
          f"2 workers >= {SCALE_TARGET}x the episodes/s of 1")  # fmt: skip
    print(
        f"{'scenario':<14} {'N':>3} {'local ep/s':>10} {'zenoh ep/s':>10} {'local wait':>10} "
        f"{'zenoh wait':>10} {'ms/dec l':>8} {'ms/dec z':>8} {'wall x':>7} {'wire x':>7} "
        f"{'svc/wire':>8} {'same':>5}  result"
    )
    missed = 0
    say_cpu_latency(args.cpu_latency_us)
    for scenario, local, remote, wire in compare_paths(
        args.scenario or tuple(SCENARIOS),
        args.episodes,
        args.highway_episodes,
        args.rounds,
        args.cpu_latency_us,
        args.lockstep,
    ):
        ratio = remote.wall / local.wall
        ok = ratio <= 1 + SERVICE_OVERHEAD and remote.fallbacks == 0
        missed += not ok
        same = "yes" if local.rows == remote.rows == wire.rows else "NO"
        print(f"{scenario:<14} {local.episodes:>3} {local.rate:>10.2f} {remote.rate:>10.2f} "
              f"{local.waiting / local.wall:>10.1%} {remote.waiting / remote.wall:>10.1%} "
              f"{1e3 * local.waiting / local.decisions:>8.2f} "
              f"{1e3 * remote.waiting / remote.decisions:>8.2f} {ratio:>7.3f} "
              f"{wire.wall / local.wall:>7.3f} {remote.wall / wire.wall:>8.3f} {same:>5}  "
              f"{_verdict(ok)}")  # fmt: skip
    tasks = [Task(s, METHOD, e) for s in POOL_SCENARIOS for e in range(args.pool_episodes)]
    if tasks:
        (one, one_cores), (two, two_cores) = pool_rates(tasks, rounds=2)
        ok = two >= SCALE_TARGET * one
        missed += not ok
        print(f"workers: 2 rounds x {len(tasks)} episodes of {', '.join(POOL_SCENARIOS)}: "
              f"1 worker {one:.2f} ep/s ({one_cores:.2f} cores busy), 2 workers {two:.2f} "
              f"ep/s ({two_cores:.2f} cores busy), x{two / one:.2f}  {_verdict(ok)}")  # fmt: skip
    else:
        print("workers: not compared (--pool-episodes 0)")
    print(f"{missed} row(s) missed the target" if missed else "all rows met the target")
    print(f"wall {time.perf_counter() - started:.0f} s; load average (1 min) before / after: "
          f"{load_before:.2f} / {os.getloadavg()[0]:.2f}")  # fmt: skip
    return 1 if args.check and missed else 0
