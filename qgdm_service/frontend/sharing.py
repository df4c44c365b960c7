"""Sharing settled episodes: the one rule for when a game method's episode need not be played.

Every game method on the scenario's own game (not COR-MP's keep-speed game, not a rule
baseline) decides steps 1 and 2 of the QGDM pipeline — a strictly dominant ego action, the
unique pure Nash equilibrium — exactly alike: the probability source, the circuit and
``params.eu`` only enter at step 3 (expected utility). An episode in which the reference
method never reached step 3 (and never fell back) is therefore the same episode, decision for
decision, for every such method: its row can be copied instead of played, marked with the
method that played it (``shared``). Anything but a step-1 or step-2 decision counts as
reaching step 3, so an unknown step is played, never copied.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import msgspec

from qgdm_service.engine.pipeline import STEPS
from qgdm_service.evaluation.metrics import REFERENCE_METHOD, EpisodeRecord
from qgdm_service.frontend.executor import Task
from qgdm_service.world.methods import REGISTRY

SETTLING_STEPS = frozenset(STEPS[:2])
"""The steps every sharing method takes alike: the dominant action, the unique pure NE."""


def shares_first_steps(method: str) -> bool:
    """True: ``method`` decides steps 1 and 2 as every other game method on the scenario's
    game does (its parameters, e.g. ``params.eu``, only change step 3)."""
    known = REGISTRY.get(method)
    return known is not None and known.game and not known.keep_speed


def reached_step_3(row: EpisodeRecord | Mapping[str, Any]) -> bool:
    """The episode had a decision other than step 1 or 2 (step 3, a fallback, a baseline's or
    an unknown step): the only episodes in which sharing methods may differ. ``row``: a record,
    or its JSON form (a mapping with ``steps`` and ``fallbacks``)."""
    if isinstance(row, Mapping):
        steps, fallbacks = row["steps"], row.get("fallbacks", 0)
    else:
        steps, fallbacks = row.steps, row.fallbacks
    return bool(fallbacks) or any(n for step, n in steps.items() if step not in SETTLING_STEPS)


def reference_method(methods: Iterable[str]) -> str | None:
    """The method whose episodes the others share: qgdm-g if it is among ``methods``, else the
    first sharing one (None: no two methods share)."""
    sharing = [m for m in dict.fromkeys(methods) if shares_first_steps(m)]
    if len(sharing) < 2:
        return None
    return REFERENCE_METHOD if REFERENCE_METHOD in sharing else sharing[0]


def shared_copy(reference: EpisodeRecord, method: str) -> EpisodeRecord:
    """``reference``'s row as ``method``'s, marked with the method that played it (a copy of a
    copy names the original)."""
    return msgspec.structs.replace(
        reference, method=method, shared=reference.shared or reference.method
    )


@dataclass(frozen=True)
class Sharing:
    """How one run shares: its reference method and the methods that copy from it."""

    reference: str
    sharers: frozenset[str]

    @classmethod
    def of(cls, tasks: Sequence[Task]) -> Sharing | None:
        """The sharing of a run of ``tasks`` (None: fewer than two sharing methods)."""
        methods = [task.method for task in tasks]
        reference = reference_method(methods)
        if reference is None:
            return None
        sharers = {m for m in methods if m != reference and shares_first_steps(m)}
        return cls(reference, frozenset(sharers))

    def first(self, tasks: Sequence[Task]) -> list[Task]:
        """The tasks played before any copy is decided: every one not of a sharer."""
        return [task for task in tasks if task.method not in self.sharers]

    def settle(
        self, tasks: Sequence[Task], references: Mapping[tuple[str, int], EpisodeRecord]
    ) -> tuple[list[EpisodeRecord], list[Task]]:
        """The sharers' tasks of ``tasks`` split into copies and tasks to play.

        ``references``: the reference's rows by (scenario, episode). A task is copied when its
        reference row exists and never reached step 3, else played.
        """
        copies, play = [], []
        for task in tasks:
            if task.method not in self.sharers:
                continue
            reference = references.get((task.scenario, task.episode))
            if reference is None or reached_step_3(reference):
                play.append(task)
            else:
                copies.append(shared_copy(reference, task.method))
        return copies, play
