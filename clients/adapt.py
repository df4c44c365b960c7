"""`qgdm-bench adapt CAMPAIGN.toml`: learn qgdm-a's table (circuits per game shape and context).

qgdm-a is qgdm-g with its EWL circuit chosen per game from the game's context (scenario, shape,
buckets of the ego's payoffs; :mod:`qgdm_service.world.adaptive`). This command learns which
candidate circuit (:func:`candidate_circuits`) each game plays, on the campaign's training
episodes only. Per family: the baselines are played first (the CR bound is their lowest CR plus
the file's margin); then every game shape of the family picks its default circuit, and every
context seen often enough an exception to it, most visited first. A choice is kept only if it
raises the study's score (SR subject to the CR bound, :func:`qgdm_bench.tune.score`) by at least
``min_gain`` on all training episodes and lowers it on neither half (even and odd seeds, each
against its own bound): a context keeps its circuit unless another wins by a margin everywhere.
Only the episodes whose step-3 decisions the candidate would change are replayed; every other
episode is unchanged, since the simulation and the decisions are deterministic. Keys an earlier
family chose stay fixed.

Episodes run as tasks on the project's executors (this machine or Ray), one task per (table,
seed); every played episode is kept (one JSON line, keyed by the table it was played with and
its seed), so a rerun resumes where it stopped and the result does not depend on the workers.
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from qgdm_bench.adapt_play import (
    CANDIDATES,
    PRESET,
    AdaptSettings,
    Played,
    candidate_circuits,
    make_player,
    table_label,
)
from qgdm_bench.tune import rates, score
from qgdm_bench.tune_space import StudyError
from qgdm_service.frontend.executor import Executor, Job

TRAINING_STOP = 200_000
"""Training seeds must lie below the study's evaluation range (200000 and up)."""


@dataclass(frozen=True)
class Campaign:
    """An adapt campaign file, read and checked."""

    output: Path
    table: Path
    baselines: tuple[str, ...]
    margin: float
    min_visits: int
    min_gain: float
    candidates: tuple[str, ...]
    """The candidates searched (the file's ``candidates``; default: every one)."""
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
            min_gain=float(raw.get("min_gain", 0.0)),
            candidates=tuple(raw.get("candidates", CANDIDATES)),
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
    bad += sorted(set(campaign.candidates) - set(CANDIDATES))
    if bad:
        raise StudyError(f"{path}: unknown families, methods or features: {', '.join(bad)}")
    return campaign


# ------------------------------------------------------------------- coordinate ascent


@dataclass
class Ascent:
    """One family's search state: its table, rows and the acceptance rule."""

    table: dict[str, str]
    rows: dict[int, dict]
    folds: tuple[list[int], ...]
    bounds: tuple[float, ...]
    """CR bound of all seeds, then of each fold."""
    min_gain: float
    candidates: tuple[str, ...]
    """The candidate names tried at each key."""

    def scores(self, rows: Mapping[int, dict]) -> tuple[float, ...]:
        """The score on all seeds, then on each fold."""
        sets = [list(rows.values())] + [[rows[s] for s in fold] for fold in self.folds]
        return tuple(score(*rates(r), b) for r, b in zip(sets, self.bounds, strict=True))

    def wins(self, new: tuple[float, ...], old: tuple[float, ...]) -> bool:
        """Better by ``min_gain`` on all seeds (and by something) and no worse on any fold."""
        gain = new[0] - old[0]
        return (gain > 1e-12 and gain >= self.min_gain - 1e-12
                and all(n >= o - 1e-12 for n, o in zip(new[1:], old[1:], strict=True)))  # fmt: skip


def effective(table: Mapping[str, str], context: str) -> str:
    """The candidate ``context`` plays: its exception, else its shape's default, else preset."""
    return table.get(context, table.get(context.rsplit(":", 1)[0], PRESET))


def governed(table: Mapping[str, str], key: str, context: str) -> bool:
    """Whether the choice at ``key`` (a shape or a context) decides ``context``'s games."""
    if key.count(":") == 2:
        return context == key
    return context.rsplit(":", 1)[0] == key and context not in table


def choose(ascent: Ascent, key: str, played: Played, say: Callable[[str], None]) -> None:
    """Try every candidate at ``key``, the rest of the table fixed; keep the best that wins."""
    table = ascent.table
    mine = table.get(key, PRESET) if key.count(":") == 1 else effective(table, key)
    j = CANDIDATES.index(mine)
    trials: dict[str, tuple[dict[str, str], list[int]]] = {}
    for name in ascent.candidates:
        k = CANDIDATES.index(name)
        affected = [
            s
            for s, row in ascent.rows.items()
            if any(governed(table, key, c) and acts[k] != acts[j] for c, acts in row["log"])
        ]
        if name != mine and affected:
            trials[name] = ({**table, key: name}, affected)
    replayed = played.get((table_label(t, played.scenario), seeds) for t, seeds in trials.values())
    best = (ascent.scores(ascent.rows), mine, ascent.rows)
    for name, (trial, seeds) in trials.items():
        rows = {**ascent.rows, **replayed[table_label(trial, played.scenario)]}
        got = ascent.scores(rows)
        cr, sr = rates(list(rows.values()))
        say(f"  {key} {mine} -> {name}: {len(seeds)} replayed, CR {100 * cr:.1f} SR"
            f" {100 * sr:.1f}, folds {' '.join(f'{x:.3f}' for x in got[1:])}")  # fmt: skip
        if ascent.wins(got, best[0]):
            best = (got, name, rows)
    if best[1] != mine:
        table[key] = best[1]
        ascent.rows = best[2]
        cr, sr = rates(list(ascent.rows.values()))
        say(f"  {key}: {best[1]} (CR {100 * cr:.1f} SR {100 * sr:.1f})")


def learn_family(
    campaign: Campaign,
    scenario: str,
    table: dict[str, str],
    frozen: set[str],
    executor: Executor,
    job: Job,
    save: Callable[[dict], None],
) -> None:
    """Shape defaults, then context exceptions, of ``table`` for ``scenario`` (``frozen`` keys
    excepted), in place; ``save`` gets the family's training report after every key, so a run
    stopped at a deadline leaves the keys decided so far. Every key the family saw is frozen
    afterwards (a later family's games of the same shape do not change it)."""

    def say(line: str) -> None:
        print(line, flush=True)

    folder = campaign.output / scenario
    folder.mkdir(parents=True, exist_ok=True)
    seeds = list(campaign.training)
    folds = (seeds[0::2], seeds[1::2])
    base = Played(folder / "baselines.jsonl", scenario, executor, job)
    got = base.get((m, seeds) for m in campaign.baselines)
    seen = {m: rates(list(rows.values())) for m, rows in got.items()}
    bounds = tuple(
        min(rates([got[m][s] for s in part])[0] for m in campaign.baselines) + campaign.margin
        for part in (seeds, *folds)
    )
    played = Played(folder / "episodes.jsonl", scenario, executor, job)
    start = table_label(table, scenario)
    ascent = Ascent(table, played.get([(start, seeds)])[start], folds, bounds, campaign.min_gain,
                    campaign.candidates)  # fmt: skip
    first = rates(list(ascent.rows.values()))
    say(f"{scenario}: bound CR {100 * bounds[0]:.2f} % (" + ", ".join(
        f"{m} {100 * cr:.1f} / {100 * sr:.1f}" for m, (cr, sr) in seen.items())
        + f"); start CR {100 * first[0]:.1f} SR {100 * first[1]:.1f}")  # fmt: skip
    visits: dict[str, int] = {}
    for row in ascent.rows.values():
        for context, _ in row["log"]:
            for key in (context.rsplit(":", 1)[0], context):
                visits[key] = visits.get(key, 0) + 1
    order = sorted((k for k in visits if k not in frozen and visits[k] >= campaign.min_visits),
                   key=lambda k: (k.count(":"), -visits[k], k))  # fmt: skip

    def report(done: int) -> dict:
        cr, sr = rates(list(ascent.rows.values()))
        return {
            "seeds": [campaign.training.start, campaign.training.stop - 1],
            "bound_cr": bounds[0],
            "fold_bounds_cr": list(bounds[1:]),
            "baselines": {m: {"cr": cr, "sr": sr} for m, (cr, sr) in seen.items()},
            "start": {"cr": first[0], "sr": first[1]},
            "learned": {"cr": cr, "sr": sr},
            "visits": {k: visits[k] for k in sorted(visits)},
            "searched": order[:done],
        }

    for done, key in enumerate(order, 1):
        choose(ascent, key, played, say)
        save(report(done))
    save(report(len(order)))
    frozen.update(visits)


def table_file(campaign: Campaign, table: Mapping[str, str], report: Mapping) -> dict:
    """The data file of ``table``: its keys' circuits and how it was trained."""
    from qgdm_service.world.adaptive import FORMAT, VERSION

    entries = {}
    for key, name in sorted(table.items()):
        if name == (table.get(key.rsplit(":", 1)[0], PRESET) if key.count(":") == 2 else PRESET):
            continue  # what the key plays without an entry
        players = len(key.split(":")[1].split("x"))
        entries[key] = {"name": name, "quantum": candidate_circuits(players)[name]}
    return {
        "format": FORMAT,
        "version": VERSION,
        "edges": campaign.edges,
        "table": entries,
        "training": {"margin": campaign.margin, "min_gain": campaign.min_gain,
                     "min_visits": campaign.min_visits, "families": dict(report)},
    }  # fmt: skip


def run(campaign: Campaign, executor: Executor, families: tuple[str, ...] | None = None) -> dict:
    """Learn the campaign's ``families`` (default: all) in turn on ``executor``, writing the
    table file after each key; returns the file. Entries of other scenarios already in the file
    are kept, so runs of disjoint scenarios (merge, roundabout) may share one table."""
    from qgdm_service.frontend.service import ServiceOptions

    settings = AdaptSettings(tuple((k, tuple(v)) for k, v in campaign.edges.items()))
    job = Job(settings, ServiceOptions(in_process=True), make_player)
    families = families or campaign.families
    table, frozen = learned_elsewhere(campaign, families)
    report: dict[str, dict] = {}
    data: dict = {}
    for scenario in families:

        def save(family_report: dict, scenario: str = scenario) -> None:
            nonlocal data
            report[scenario] = family_report
            data = write_table(campaign, table, report)

        learn_family(campaign, scenario, table, frozen, executor, job, save)
        print(f"{scenario}: table written to {campaign.table} ({len(data['table'])} entries)",
              flush=True)  # fmt: skip
    return data


def learned_elsewhere(campaign: Campaign, families: tuple[str, ...]) -> tuple[dict, set[str]]:
    """The table file's choices of the families this run does not learn, and every key those
    families saw (fixed for this run): a run of one family trains beside the others' keys."""
    from qgdm_service.world.adaptive import TableError, load_table

    try:
        kept = load_table(campaign.table) if campaign.table.exists() else None
    except TableError:
        kept = None
    if kept is None or {k: list(v) for k, v in kept.edges.items()} != campaign.edges:
        return {}, set()
    trained = json.loads(campaign.table.read_text())["training"]["families"]
    frozen = {key for family, r in trained.items() if family not in families
              for key in r.get("visits", ())}  # fmt: skip
    return {k: kept.names[k] for k in frozen if k in kept.names}, frozen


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
    from qgdm_service.frontend.executor_options import add_executor_options

    adapt = sub.add_parser("adapt", help="learn qgdm-a's circuit per game context, resumable")
    adapt.add_argument("campaign", help="campaign file (campaigns/adaptive.toml)")
    adapt.add_argument("--family", default="all", help="comma-separated families of the file")
    add_executor_options(adapt)
    adapt.set_defaults(func=main)


def main(args: Any) -> int:
    """``qgdm-bench adapt``: learn the table of the campaign file and write it (``--workers``
    not given: the file's ``workers``)."""
    from qgdm_service.frontend.errors import fail
    from qgdm_service.frontend.executor import TaskError
    from qgdm_service.frontend.executor_options import (
        ExecutorError,
        ExecutorOptions,
        open_executor,
    )

    try:
        campaign = read_campaign(Path(args.campaign))
        wanted = campaign.families if args.family == "all" else tuple(args.family.split(","))
        unknown = sorted(set(wanted) - set(campaign.families))
        if unknown:
            raise StudyError(f"unknown family {', '.join(unknown)}; the file has"
                             f" {', '.join(campaign.families)}")  # fmt: skip
        workers = args.workers or (campaign.workers if args.executor == "local" else None)
        options = ExecutorOptions(args.executor, workers, args.ray_address)
        with open_executor(options, lambda line: print(f"qgdm-bench adapt: {line}")) as executor:
            run(campaign, executor, tuple(f for f in campaign.families if f in wanted))
    except (StudyError, ExecutorError, ValueError) as exc:
        return fail("qgdm-bench", "adapt", exc)
    except TaskError as exc:
        return fail("qgdm-bench", "adapt", f"{exc}; played episodes are kept")
    return 0
