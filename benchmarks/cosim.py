"""Benchmark of the SUMO co-simulation: simulated seconds per wall second and decisions per second.

Each network at high demand with 0 (SUMO and the client's bookkeeping only), 1, 10 and 50 egos
deciding at 1 Hz (method qgdm-g), each egos row run ``--rounds`` times each way, alternating:
through a ``qgdm serve`` replica on loopback (``zenoh``: an embedded replica started by the
benchmark) and through the in-process client (``local``), same seed, so the runs differ only
in where decisions are computed; the run of median decision time is shown. Targets:
>= 50x real time with 10 egos deciding over Zenoh; with 50 egos, the decisions over Zenoh take
<= 1.25x the in-process run's (``decide_many`` sends each step as one batch message). The
50-egos rows also run a third way, the yardstick of the wire (``wire``: each step's batch message
echoed by a raw Zenoh queryable in its own process, then decided in-process, see
:class:`~benchmarks._wire.WireThenLocal`): what the Zenoh path would cost if the service added
nothing to the transport.
``decide s``: wall time inside ``decide_many``; ``dec/s``: decisions per wall second of the
whole run (few egos are under control at once: each only while it merges / enters).
``--check`` exits 1 if a row misses its target.
"""

from __future__ import annotations

import argparse
import os
import platform

from benchmarks._wire import WireThenLocal, add_cpu_latency_option, say_cpu_latency
from qgdm_cosim.run import RunSettings, simulate
from qgdm_networks import NETWORK_NAMES
from qgdm_service.service.client import InProcessClient, QGDMClient
from qgdm_service.service.embedded import EmbeddedService

TARGET_REAL_TIME = 50.0
TARGET_EGOS = 10
BATCH_RATIO = 1.25
"""Decision wall time over Zenoh / in-process, with ``BATCH_EGOS`` egos."""
BATCH_EGOS = 50


def measure(network: str, egos: int, duration: float, seed: int, method: str, client) -> dict:
    """One run's network summary (wall time, real-time factor, decisions)."""
    settings = RunSettings(network=network, demand="high", method=method, egos=egos,
                           duration=duration, seed=seed)  # fmt: skip
    return simulate(settings, 0, client).network


def median_runs(runs: dict[str, list[dict]]) -> dict[str, dict]:
    """Per path, its run of median decision time (the runs of one row are otherwise alike)."""
    return {
        via: sorted(rows, key=lambda row: row["decision_wall_s"])[len(rows) // 2]
        for via, rows in runs.items()
    }


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="benchmarks.cosim", description=__doc__)
    parser.add_argument("--duration", type=float, default=300.0, help="simulated s per row")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--method", default="qgdm-g")
    parser.add_argument("--egos", type=int, action="append", help="default: 0, 1, 10, 50")
    parser.add_argument("--network", action="append", choices=NETWORK_NAMES)
    parser.add_argument(
        "--rounds",
        type=int,
        default=3,
        help="runs per row and path, alternating zenoh / local; the run of median decision "
        "time is shown",
    )
    add_cpu_latency_option(parser)
    parser.add_argument("--check", action="store_true", help="exit 1 if a row misses")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()[0]
    print(f"cosim: libsumo, high demand, {args.duration:g} s of egos inserted (then until every "
          f"trip ends), step 0.1 s, decisions at 1 Hz, method {args.method}, seed {args.seed}; "
          f"{platform.python_implementation()} {platform.python_version()}")  # fmt: skip
    print(f"target: >= {TARGET_REAL_TIME:g}x real time with {TARGET_EGOS} egos; decide s over "
          f"Zenoh <= {BATCH_RATIO:g}x in-process with {BATCH_EGOS} egos")  # fmt: skip
    print(f"{'network':<11} {'egos':>4} {'via':>5} {'sim s':>7} {'wall s':>7} {'x real':>7} "
          f"{'decide s':>8} {'decisions':>9} {'dec/s':>7} {'vehicles':>8}  result")  # fmt: skip
    say_cpu_latency(args.cpu_latency_us)
    missed = 0
    with (
        EmbeddedService(cpu_latency_us=args.cpu_latency_us) as service,
        QGDMClient([service.endpoint], timeout=2.0, namespace=service.namespace) as remote,
        InProcessClient() as local,
        WireThenLocal() as wire,
    ):
        for network in args.network or NETWORK_NAMES:
            for egos in args.egos or (0, 1, 10, 50):
                paths = (("zenoh", remote), ("local", local), ("wire", wire))
                paths = paths[: 3 if egos == BATCH_EGOS else 2 if egos else 1]
                runs: dict[str, list[dict]] = {via: [] for via, _client in paths}
                for k in range(args.rounds if egos else 1):
                    for via, client in paths if k % 2 == 0 else paths[::-1]:
                        runs[via].append(
                            measure(network, egos, args.duration, args.seed, args.method, client)
                        )
                shown = median_runs(runs)
                for via, row in shown.items():
                    factor = row["real_time_factor"]
                    verdict = ""
                    if egos == TARGET_EGOS and via == "zenoh":
                        ok = factor >= TARGET_REAL_TIME
                        missed += not ok
                        verdict = "PASS" if ok else "MISS"
                    if egos == BATCH_EGOS and via == "local":
                        ratio = shown["zenoh"]["decision_wall_s"] / max(
                            row["decision_wall_s"], 1e-9
                        )
                        ok = ratio <= BATCH_RATIO
                        missed += not ok
                        verdict = f"zenoh/local {ratio:.2f}x {'PASS' if ok else 'MISS'}"
                    if via == "wire":
                        wire_s = max(row["decision_wall_s"], 1e-9)
                        local_s = max(shown["local"]["decision_wall_s"], 1e-9)
                        zenoh_s = shown["zenoh"]["decision_wall_s"]
                        verdict = f"wire/local {wire_s / local_s:.2f}x, "
                        verdict += f"zenoh/wire {zenoh_s / wire_s:.2f}x"
                    print(f"{network:<11} {egos:>4} {via if egos else '-':>5} "
                          f"{row['simulated_s']:>7.0f} {row['wall_s']:>7.2f} {factor:>7.0f} "
                          f"{row['decision_wall_s']:>8.2f} {row['decisions']:>9} "
                          f"{row['decisions_per_wall_s']:>7.0f} "
                          f"{row['vehicles_arrived'] or 0:>8.0f}  {verdict}")  # fmt: skip
    print(f"{missed} row(s) missed the target" if missed else "all rows met the target")
    print(f"load average (1 min) before / after: {load_before:.2f} / {os.getloadavg()[0]:.2f}")
    return 1 if args.check and missed else 0
