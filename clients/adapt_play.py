"""Playing qgdm-a's training episodes for ``qgdm-bench adapt``: the candidate circuits, the
decider that plays a table (key -> candidate name) and logs every step-3 decision, the player
the project's executors run (one task per (family, table label, seed)), and the kept rows.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec

from qgdm_bench.tune import Rows
from qgdm_service.frontend.executor import Executor, Job, Task, TaskResult

PRESET = "preset"
"""The candidate that plays the paper's circuit (no table entry)."""


def candidate_circuits(players: int) -> dict[str, dict | None]:
    """The candidate circuits of a game with ``players`` two-action players, by name.

    ``preset``: the paper's (None). The others are the paper's EWL family at gamma = 0 from the
    basis state |0...0>: the ego plays U(theta), so it yields with probability
    sin^2(theta / 2) in the joint, and every IV plays H (uniform) — ``yield-0.5`` is the uniform
    joint distribution — or, for ``assume-go``, I (every IV goes) with the ego at one half.
    """

    def circuit(theta: float, iv_gate: str) -> dict:
        return {
            "gamma": 0.0,
            "operators": [{"theta": theta}] + [{"gate": iv_gate}] * (players - 1),
            "psi0": [1.0] + [0.0] * ((1 << players) - 1),
            "encoding": "binary",
        }

    candidates: dict[str, dict | None] = {PRESET: None}
    for share, theta in (("0", 0.0), ("0.25", math.pi / 3), ("0.5", math.pi / 2),
                         ("0.75", 2 * math.pi / 3), ("1", math.pi)):  # fmt: skip
        candidates[f"yield-{share}"] = circuit(theta, "H")
    candidates["assume-go"] = circuit(math.pi / 2, "I")
    return candidates


CANDIDATES = tuple(candidate_circuits(2))
"""Candidate names, in the order of each step-3 decision's logged actions."""


@dataclass(frozen=True)
class AdaptSettings:
    """What a training episode depends on besides its task (scenario, table label, seed)."""

    edges: tuple[tuple[str, tuple[float, ...]], ...]
    """The context buckets, feature by feature (the campaign's ``[edges]``)."""


def table_label(table: Mapping[str, str], family: str) -> str:
    """The task label of a table (key -> candidate name) in ``family``: the sorted JSON of its
    keys of the family's world scenario (the others never play there; never a method name)."""
    prefix = family.split("-")[0] + ":"
    return json.dumps({k: n for k, n in sorted(table.items()) if k.startswith(prefix)})


def table_decider(
    decide: Callable, table: Mapping[str, str], edges: Mapping, log: list
) -> Callable:
    """qgdm-a decisions with ``table`` (key -> candidate name), asked of ``decide`` (a decision
    client's) as qgdm-g with the chosen circuit; every step-3 decision appends
    ``[context, action of each candidate]`` to ``log``."""
    import numpy as np

    from qgdm_service.engine import Game, solve
    from qgdm_service.world.adaptive import BASE_METHOD, FORMAT, VERSION, parse_table, shape_key

    contexts = parse_table({"format": FORMAT, "version": VERSION, "edges": edges, "table": {}})

    def decide_with(state: Any) -> Any:
        state = msgspec.structs.replace(state, method=BASE_METHOD)
        first = decide(state)
        if first.step != "expected_utility" or first.fallback:
            return first
        u = np.array(first.game.payoffs)
        context = contexts.context(state.scenario, u)
        candidates = candidate_circuits(u.shape[0])
        game = Game.create(u, tuple(tuple(a) for a in first.game.actions))
        log.append([context, [solve(game, BASE_METHOD, c).action for c in candidates.values()]])
        name = table.get(context, table.get(shape_key(state.scenario, u), PRESET))
        if candidates[name] is None:
            return first
        return decide(
            msgspec.structs.replace(state, params={**state.params, "quantum": candidates[name]})
        )

    return decide_with


def make_player(settings: AdaptSettings, client: Any) -> Callable[[Task], TaskResult]:
    """One worker's player: a task is (family, label, seed); ``label`` is a baseline method or
    a :func:`table_label`. Its result: the episode's row and ``{"outcome", "log"}``."""
    from qgdm_bench.highway.episode import run_episode
    from qgdm_bench.highway.scenarios import make_scenario
    from qgdm_service.world.adaptive import BASE_METHOD

    envs: dict[str, Any] = {}
    edges = {name: list(values) for name, values in settings.edges}

    def play(task: Task) -> TaskResult:
        if task.scenario not in envs:
            envs[task.scenario] = make_scenario(task.scenario)
        log: list = []
        if task.method.startswith("{"):
            decide = table_decider(client.decide, json.loads(task.method), edges, log)
            method = BASE_METHOD
        else:
            decide, method = client.decide, task.method
        record = run_episode(envs[task.scenario], decide, task.scenario, method, task.episode,
                             task.episode)  # fmt: skip
        return TaskResult([record], {"outcome": record.outcome, "log": log})

    return play


class Played:
    """A family's episodes, kept one JSON line each by (label, seed): resumable."""

    def __init__(self, path: Path, scenario: str, executor: Executor, job: Job) -> None:
        self.rows = Rows(path)
        self.scenario, self.executor, self.job = scenario, executor, job

    def get(self, wanted: Iterable[tuple[str, list[int]]]) -> dict[str, dict[int, dict]]:
        """Each label's rows on its seeds, playing (in one executor run) those not kept yet."""
        wanted = list(wanted)
        tasks = [
            Task(self.scenario, label, seed)
            for label, seeds in wanted
            for seed in self.rows.missing(label, seeds)  # type: ignore[arg-type]
        ]
        if tasks:
            for task, result in self.executor.run(self.job, tasks):
                self.rows.add(task.method, [{"seed": task.episode, **(result.summary or {})}])
        return {label: {s: self.rows.rows[(label, s)] for s in seeds} for label, seeds in wanted}
