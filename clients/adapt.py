"""`qgdm-bench adapt CAMPAIGN.toml`: learn qgdm-a's table (a circuit per game context), resumable.

qgdm-a is qgdm-g with its EWL circuit chosen per game from the game's context (scenario, shape,
buckets of the ego's payoffs; :mod:`qgdm_service.world.adaptive`). This command learns which
candidate circuit each context plays, on the campaign's training episodes only: per family,
the baselines are played first (the CR bound is the lowest baseline CR plus the file's margin),
then coordinate ascent over the contexts, most visited first — each candidate circuit is tried
in one context, the others fixed, and kept if it raises the study's score (SR subject to the
CR bound, :func:`qgdm_bench.tune.score`). Only the episodes whose step-3 decisions in that
context the candidate would change are replayed; every other episode is unchanged, since the
simulation and the decisions are deterministic. A context an earlier family chose stays fixed.

Every played episode is kept (one JSON line, keyed by the table it was played with and its
seed), so a rerun resumes where it stopped; the table file is rewritten after every family.
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec

from qgdm_bench.tune import Rows, play, rates, score
from qgdm_bench.tune_space import StudyError

TRAINING_STOP = 200_000
"""Training seeds must lie below the study's evaluation range (200000 and up)."""


def candidate_circuits(players: int) -> dict[str, dict | None]:
    """The candidate circuits of a game with ``players`` two-action players, by name.

    ``preset``: the paper's (None). The others are the paper's EWL family at gamma = 0 from the
    basis state |0...0>: the ego plays U(theta), so it yields with probability
    sin^2(theta / 2) in the joint, and every IV plays H (uniform) — or, for ``assume-go``,
    I (every IV goes) with the ego at one half.
    """

    def circuit(theta: float, iv_gate: str) -> dict:
        return {
            "gamma": 0.0,
            "operators": [{"theta": theta}] + [{"gate": iv_gate}] * (players - 1),
            "psi0": [1.0] + [0.0] * ((1 << players) - 1),
            "encoding": "binary",
        }

    candidates: dict[str, dict | None] = {"preset": None}
    for share, theta in (("0", 0.0), ("0.25", math.pi / 3), ("0.5", math.pi / 2),
                         ("0.75", 2 * math.pi / 3), ("1", math.pi)):  # fmt: skip
        candidates[f"yield-{share}"] = circuit(theta, "H")
    candidates["assume-go"] = circuit(math.pi / 2, "I")
    return candidates


@dataclass(frozen=True)
class Campaign:
    """An adapt campaign file, read and checked."""

    output: Path
    table: Path
    baselines: tuple[str, ...]
    margin: float
    min_visits: int
    edges: dict[str, list[float]]
    training: range
    families: tuple[str, ...]
    workers: int


def read_campaign(path: Path) -> Campaign:
    """The campaign in ``path`` (StudyError on a missing key, a bad value or evaluation seeds)."""
    try:
        raw = tomllib.loads(path.read_text())
        seeds = range(
            raw["training"]["seed"], raw["training"]["seed"] + raw["training"]["episodes"]
        )
        campaign = Campaign(
            output=Path(raw["output"]),
            table=Path(raw["table"]),
            baselines=tuple(raw["baselines"]),
            margin=float(raw.get("margin", 0.0)),
            min_visits=int(raw.get("min_visits", 1)),
            edges={k: [float(x) for x in v] for k, v in raw["edges"].items()},
            training=seeds,
            families=tuple(raw["families"]),
            workers=int(raw.get("workers", 1)),
        )
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise StudyError(f"{path}: {exc}") from None
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise StudyError(f"{path}: missing or bad key {exc}") from None
    if not seeds or seeds.start < 0 or seeds.stop > TRAINING_STOP:
        raise StudyError(f"{path}: training seeds must lie in 0-{TRAINING_STOP - 1} (evaluation"
                         " seeds start at 200000: nothing is tuned on them)")  # fmt: skip
    from qgdm_bench.highway.scenarios import SCENARIOS
    from qgdm_service.world.adaptive import FEATURES
    from qgdm_service.world.methods import METHODS

    bad = sorted({*campaign.families} - set(SCENARIOS) | {*campaign.baselines} - set(METHODS))
    bad += sorted(set(campaign.edges) - set(FEATURES))
    if bad:
        raise StudyError(f"{path}: unknown families, methods or features: {', '.join(bad)}")
    return campaign


# ------------------------------------------------------------------- playing with a table


def table_decider(
    table: Mapping[str, str], edges: Mapping[str, list[float]], log: list
) -> Callable:
    """In-process qgdm-a decisions with ``table`` (context -> candidate name); every step-3
    decision appends ``[context, action of each candidate]`` to ``log``."""
    import numpy as np

    from qgdm_service.engine import Game, solve
    from qgdm_service.world.adaptive import BASE_METHOD, FORMAT, VERSION, parse_table
    from qgdm_service.world.decide import decide

    contexts = parse_table({"format": FORMAT, "version": VERSION, "edges": edges, "table": {}})

    def decide_with(state: Any) -> Any:
        state = msgspec.structs.replace(state, method=BASE_METHOD)
        first = decide(state)
        if first.step != "expected_utility":
            return first
        u = np.array(first.game.payoffs)
        context = contexts.context(state.scenario, u)
        candidates = candidate_circuits(u.shape[0])
        game = Game.create(u, tuple(tuple(a) for a in first.game.actions))
        log.append([context, [solve(game, BASE_METHOD, c).action for c in candidates.values()]])
        quantum = candidates[table.get(context, "preset")]
        if quantum is None:
            return first
        return decide(msgspec.structs.replace(state, params={**state.params, "quantum": quantum}))

    return decide_with


def play_chunk(scenario: str, table: dict, edges: dict, seeds: list[int]) -> list[dict]:
    """One worker's episodes: outcome and step-3 log of each seed, played with ``table``."""
    from qgdm_bench.highway.episode import run_episode
    from qgdm_bench.highway.scenarios import make_scenario

    env = make_scenario(scenario)
    log: list = []
    rows = []
    for seed in seeds:
        log.clear()
        record = run_episode(env, table_decider(table, edges, log), scenario, "qgdm-a", seed, seed)
        rows.append({"seed": seed, "outcome": record.outcome, "log": [list(x) for x in log]})
    env.close()
    return rows


class Played:
    """Episodes played with a table, kept one JSON line each by (table, seed): resumable."""

    def __init__(self, path: Path, scenario: str, edges: dict, pool: ProcessPoolExecutor) -> None:
        self.rows = Rows(path)
        self.scenario, self.edges, self.pool = scenario, edges, pool

    def get(self, table: Mapping[str, str], seeds: list[int], workers: int) -> dict[int, dict]:
        """Each seed's row with ``table``, playing the ones not kept yet."""
        label = json.dumps(dict(sorted(table.items())))
        todo = self.rows.missing(label, seeds)  # type: ignore[arg-type]
        if todo:
            size = max(1, math.ceil(len(todo) / (2 * workers)))
            chunks = [todo[i : i + size] for i in range(0, len(todo), size)]
            jobs = [self.pool.submit(play_chunk, self.scenario, dict(table), self.edges, chunk)
                    for chunk in chunks]  # fmt: skip
            for job in jobs:
                self.rows.add(label, job.result())
        return {s: self.rows.rows[(label, s)] for s in seeds}


def baseline_rows(rows: Rows, scenario: str, method: str, seeds: range, pool: Any) -> list[dict]:
    """``method``'s rows on ``seeds`` (kept under its name; played where missing)."""
    todo = rows.missing(method, seeds)
    size = max(1, math.ceil(len(todo) / 8))
    jobs = [pool.submit(play, scenario, method, todo[i : i + size], None)
            for i in range(0, len(todo), size)]  # fmt: skip
    for job in jobs:
        rows.add(method, [{"seed": r["seed"], "outcome": r["outcome"]} for r in job.result()])
    return rows.of(method, seeds)


# ------------------------------------------------------------------- coordinate ascent


def learn_family(
    campaign: Campaign,
    scenario: str,
    table: dict[str, str],
    frozen: set[str],
    pool: Any,
    save: Callable[[dict], None],
) -> None:
    """Coordinate ascent of ``table`` over ``scenario``'s contexts (``frozen`` ones excepted),
    in place; ``save`` gets the family's training report after every context, so a run stopped
    at a deadline leaves the table of the contexts decided so far. Every context the family saw
    is frozen afterwards (a later family's games of the same shape do not change it)."""
    folder = campaign.output / scenario
    folder.mkdir(parents=True, exist_ok=True)
    seeds = list(campaign.training)
    base = Rows(folder / "baselines.jsonl")
    seen = {m: rates(baseline_rows(base, scenario, m, campaign.training, pool))
            for m in campaign.baselines}  # fmt: skip
    bound = min(cr for cr, _ in seen.values()) + campaign.margin
    played = Played(folder / "episodes.jsonl", scenario, campaign.edges, pool)
    current = played.get(table, seeds, campaign.workers)
    start = rates(list(current.values()))
    print(f"{scenario}: bound CR {100 * bound:.2f} % (" + ", ".join(
        f"{m} {100 * cr:.1f} / {100 * sr:.1f}" for m, (cr, sr) in seen.items())
        + f"); start CR {100 * start[0]:.1f} SR {100 * start[1]:.1f}", flush=True)  # fmt: skip
    names = list(candidate_circuits(2))
    visits: dict[str, int] = {}
    for row in current.values():
        for context, _ in row["log"]:
            visits[context] = visits.get(context, 0) + 1
    order = sorted((c for c in visits if c not in frozen and visits[c] >= campaign.min_visits),
                   key=lambda c: (-visits[c], c))  # fmt: skip

    def report(done: int) -> dict:
        return {
            "seeds": [campaign.training.start, campaign.training.stop - 1],
            "bound_cr": bound,
            "baselines": {m: {"cr": cr, "sr": sr} for m, (cr, sr) in seen.items()},
            "start": {"cr": first[0], "sr": first[1]},
            "learned": {"cr": start[0], "sr": start[1]},
            "contexts": {c: visits[c] for c in sorted(visits)},
            "searched": order[:done],
        }

    first = start
    for done, context in enumerate(order, 1):
        mine = table.get(context, "preset")
        best = (score(*start, bound), mine, current)
        for name in names:
            if name == mine:
                continue
            k, j = names.index(name), names.index(mine)
            affected = [
                s
                for s, row in current.items()
                if any(c == context and acts[k] != acts[j] for c, acts in row["log"])
            ]
            if not affected:
                continue
            trial = {**table, context: name}
            replayed = played.get(trial, affected, campaign.workers)
            rows = {**current, **replayed}
            cr, sr = rates(list(rows.values()))
            print(f"  {context} ({visits[context]} visits) {mine} -> {name}: {len(affected)}"
                  f" replayed, CR {100 * cr:.1f} SR {100 * sr:.1f}", flush=True)  # fmt: skip
            if score(cr, sr, bound) > best[0] + 1e-12:
                best = (score(cr, sr, bound), name, rows)
        if best[1] != mine:
            table[context] = best[1]
            current = best[2]
            start = rates(list(current.values()))
            print(f"  {context}: {best[1]} (CR {100 * start[0]:.1f} SR {100 * start[1]:.1f})",
                  flush=True)  # fmt: skip
        save(report(done))
    save(report(len(order)))
    frozen.update(visits)


def table_file(campaign: Campaign, table: Mapping[str, str], report: Mapping) -> dict:
    """The data file of ``table``: its contexts' circuits and how it was trained."""
    from qgdm_service.world.adaptive import FORMAT, VERSION

    entries = {}
    for context, name in sorted(table.items()):
        players = len(context.split(":")[1].split("x"))
        entries[context] = {"name": name, "quantum": candidate_circuits(players)[name]}
    return {
        "format": FORMAT,
        "version": VERSION,
        "edges": campaign.edges,
        "table": entries,
        "training": {"margin": campaign.margin, "families": dict(report)},
    }


def run(campaign: Campaign, families: tuple[str, ...] | None = None) -> dict:
    """Learn the campaign's ``families`` (default: all) in turn, writing the table file after
    each; returns the file. Entries of other scenarios already in the file are kept, so runs of
    disjoint scenarios (merge, roundabout) may share one table."""
    from multiprocessing import get_context

    table: dict[str, str] = {}
    frozen: set[str] = set()
    report: dict[str, dict] = {}
    data: dict = {}
    with ProcessPoolExecutor(campaign.workers, mp_context=get_context("spawn")) as pool:
        for scenario in families or campaign.families:

            def save(family_report: dict, scenario: str = scenario) -> None:
                nonlocal data
                report[scenario] = family_report
                data = write_table(campaign, table, report)

            learn_family(campaign, scenario, table, frozen, pool, save)
            print(f"{scenario}: table written to {campaign.table} ({len(table)} contexts)",
                  flush=True)  # fmt: skip
    return data


def write_table(campaign: Campaign, table: Mapping[str, str], report: Mapping) -> dict:
    """Write ``table`` (validated first) with the file's entries of scenarios not in ``report``."""
    from qgdm_service.world.adaptive import TableError, load_table, parse_table

    mine = {family.split("-")[0] for family in report}
    table, report = dict(table), dict(report)
    try:
        kept = load_table(campaign.table) if campaign.table.exists() else None
    except TableError:
        kept = None
    if kept is not None and {k: list(v) for k, v in kept.edges.items()} == campaign.edges:
        old = json.loads(campaign.table.read_text())
        table |= {k: n for k, n in kept.names.items() if k.split(":")[0] not in mine}
        report = {f: r for f, r in old["training"]["families"].items() if f not in report} | report
    data = table_file(campaign, table, report)
    parse_table(data)
    campaign.table.parent.mkdir(parents=True, exist_ok=True)
    campaign.table.write_text(json.dumps(data, indent=1) + "\n")
    return data


def add_parser(sub: Any) -> None:
    """Register ``qgdm-bench adapt`` on the sub-command parsers of qgdm-bench."""
    adapt = sub.add_parser("adapt", help="learn qgdm-a's circuit per game context, resumable")
    adapt.add_argument("campaign", help="campaign file (campaigns/adaptive.toml)")
    adapt.add_argument("--family", default="all", help="comma-separated families of the file")
    adapt.set_defaults(func=main)


def main(args: Any) -> int:
    """``qgdm-bench adapt``: learn the table of the campaign file and write it."""
    from qgdm_service.frontend.errors import fail

    try:
        campaign = read_campaign(Path(args.campaign))
        wanted = campaign.families if args.family == "all" else tuple(args.family.split(","))
        unknown = sorted(set(wanted) - set(campaign.families))
        if unknown:
            raise StudyError(f"unknown family {', '.join(unknown)}; the file has"
                             f" {', '.join(campaign.families)}")  # fmt: skip
        run(campaign, tuple(f for f in campaign.families if f in wanted))
    except StudyError as exc:
        return fail("qgdm-bench", "adapt", exc)
    return 0
