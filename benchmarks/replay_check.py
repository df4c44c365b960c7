"""Replay stored highway-env campaign episodes and check the rows come out the same.

Draws ``--episodes`` random rows of ``docs/campaign/highway-env/episodes.csv.gz`` (the paper's
campaign: seed 0, highway-env's default frequencies), plays their (scenario, method, episode)
again with today's qgdm-bench code through the shared front-end layer (in-process decisions,
``--workers`` processes) and compares every column but the wall-clock ones. A difference means
the code no longer reproduces the campaign. ``--check`` exits 1 on any difference.
``--scenario`` restricts the draw (comma-separated scenarios); ``--rows`` draws from another
seed-0 run's rows instead (e.g. a campaign being regenerated, before its rows are published).
"""

from __future__ import annotations

import argparse
import csv
import gzip
import random
import sys
import time
from pathlib import Path

from qgdm_bench.highway.episode import RunSettings, make_player
from qgdm_service.evaluation.rows import NOT_REPLAYED
from qgdm_service.evaluation.store import to_row
from qgdm_service.frontend.executor import Job, LocalExecutor, Task
from qgdm_service.frontend.service import ServiceOptions

CAMPAIGN = Path(__file__).resolve().parents[1] / "docs/campaign/highway-env/episodes.csv.gz"
CAMPAIGN_SEED = 0
"""The campaign's ``--seed`` (episode i was played with seed i)."""


def _cell(value: object) -> str:
    """A row value as the CSV writer stores it."""
    return "" if value is None else str(value)


def sample_rows(
    count: int, seed: int, scenarios: frozenset[str] | None = None, path: Path = CAMPAIGN
) -> list[dict[str, str]]:
    """``count`` distinct stored rows (of ``scenarios``, all if None) drawn with ``seed`` from
    ``path`` (``episodes.csv``, or gzipped ``.gz``)."""
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt", newline="") as handle:
        rows = [
            r for r in csv.DictReader(handle) if scenarios is None or r["scenario"] in scenarios
        ]
    return random.Random(seed).sample(rows, min(count, len(rows)))


def replay(rows: list[dict[str, str]], workers: int = 1) -> dict[Task, dict[str, tuple]]:
    """Replay ``rows``; per task, the columns that differ: column -> (stored, replayed)."""
    tasks = [Task(r["scenario"], r["method"], int(r["episode"])) for r in rows]
    stored = {task: row for task, row in zip(tasks, rows, strict=True)}
    settings = RunSettings(
        scenarios=tuple(sorted({t.scenario for t in tasks})),
        methods=tuple(sorted({t.method for t in tasks})),
        episodes=max(t.episode for t in tasks) + 1,
        seed=CAMPAIGN_SEED,
    )
    job = Job(settings, ServiceOptions(in_process=True), make_player)
    differences: dict[Task, dict[str, tuple]] = {}
    for task, ((record,), _summary) in LocalExecutor(workers).run(job, tasks):
        replayed = {name: _cell(value) for name, value in to_row(record).items()}
        old = stored[task]
        differences[task] = {
            name: (old.get(name), replayed.get(name))
            for name in old.keys() | replayed.keys()
            if name not in NOT_REPLAYED and old.get(name) != replayed.get(name)
        }
    return differences


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="benchmarks.replay_check", description=__doc__)
    parser.add_argument("--episodes", type=int, default=100, help="rows to replay (100)")
    parser.add_argument("--sample-seed", type=int, default=0, help="seed of the draw (0)")
    parser.add_argument("--workers", type=int, default=1, help="worker processes (1)")
    parser.add_argument("--check", action="store_true", help="exit 1 on any difference")
    parser.add_argument("--scenario", help="comma-separated scenarios to draw from (all)")
    parser.add_argument(
        "--rows", type=Path, default=CAMPAIGN, metavar="FILE",
        help="the rows to draw from: episodes.csv or .csv.gz of a seed-0 run at the default"
        " frequencies (default: the published campaign's)",
    )  # fmt: skip
    args = parser.parse_args(argv)
    started = time.perf_counter()
    scenarios = frozenset(args.scenario.split(",")) if args.scenario else None
    rows = sample_rows(args.episodes, args.sample_seed, scenarios, args.rows)
    differences = replay(rows, args.workers)
    changed = {task: diff for task, diff in differences.items() if diff}
    for task, diff in sorted(changed.items()):
        print(f"DIFFERS {task.scenario} / {task.method} / episode {task.episode}: {diff}")
    print(
        f"replay_check: {len(differences)} campaign episode(s) replayed (draw seed"
        f" {args.sample_seed}), {len(differences) - len(changed)} identical, {len(changed)}"
        f" different (wall-clock columns aside); {time.perf_counter() - started:.0f} s"
    )
    return 1 if args.check and changed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
