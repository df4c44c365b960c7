"""Episode records and the paper's metrics (spec §5) with 95 % Wilson intervals.

CR: share of episodes with an ego collision; SR: share with no collision and not stuck (the
ego completed its maneuver in time); n_col: number of collision episodes; headway, speed,
acceleration, duration: means over episodes of per-episode means; CLL / CLR / KL: shares of
lane-left / lane-right / keep-lane decisions among all decisions; ``eu_decisions``: share of
dilemma (step-3, 'expected_utility') decisions; ``eu_episodes``: share of episodes with at
least one (do real conflicts arise?). :func:`compare` pairs every method with a reference
method on the same episodes (same seeds) and tests the difference with an exact McNemar test.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable
from statistics import fmean

import msgspec

from qgdm_service.engine.pipeline import STEPS
from qgdm_service.service.client import FALLBACK_STEP
from qgdm_service.world.decide import BASELINE_STEP

DECISION_STEPS = (*STEPS, BASELINE_STEP, FALLBACK_STEP)
"""What can decide: the pipeline's three steps, a baseline method, the client's fallback."""
REFERENCE_METHOD = "qgdm-g"
"""The method every other one is compared with (paired, same seeds)."""
OUTCOMES = ("success", "collision", "stuck", "timeout")
Z95 = 1.959963984540054
"""Two-sided 95 % standard-normal quantile."""


class EpisodeRecord(msgspec.Struct, forbid_unknown_fields=False):
    """One episode's result: one row of the results store."""

    scenario: str
    method: str
    episode: int
    seed: int
    outcome: str
    """One of OUTCOMES."""
    duration: float
    """Simulated seconds until the episode ended."""
    decisions: int
    mean_speed: float
    mean_accel: float
    mean_headway: float | None
    """Mean bumper-to-bumper gap to the leader on the ego's lane (None: never had one)."""
    steps: dict[str, int] = msgspec.field(default_factory=dict)
    """Decision count per pipeline step ('dominant', 'unique_pure_ne', 'expected_utility')."""
    maneuvers: dict[str, int] = msgspec.field(default_factory=dict)
    fallbacks: int = 0
    decision_ms: float = 0.0
    """Mean wall time of one decision request, ms (client side, round trip)."""
    decision_p50_ms: float | None = None
    """Median decision round trip of the episode, ms (None: not measured per decision)."""
    decision_p99_ms: float | None = None
    wall_s: float = 0.0
    """Wall time of the whole episode, s."""

    @property
    def collision(self) -> bool:
        return self.outcome == "collision"

    @property
    def success(self) -> bool:
        return self.outcome == "success"

    @property
    def stuck(self) -> bool:
        return self.outcome == "stuck"

    @property
    def keep_lane(self) -> int:
        """Decisions that were not a lane change."""
        return (
            self.decisions
            - self.maneuvers.get("lane_left", 0)
            - self.maneuvers.get("lane_right", 0)
        )

    def key(self) -> tuple[str, str, int]:
        return (self.scenario, self.method, self.episode)


def wilson_interval(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion; (0, 1) when there are no trials."""
    if trials <= 0:
        return (0.0, 1.0)
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    return (max(0.0, centre - half), min(1.0, centre + half))


class Summary(msgspec.Struct):
    """The metrics of one (scenario, method) group of episodes."""

    scenario: str
    method: str
    episodes: int
    n_col: int
    cr: float
    cr_ci: tuple[float, float]
    sr: float
    sr_ci: tuple[float, float]
    stuck: int
    timeout: int
    headway: float | None
    speed: float
    accel: float
    duration: float
    decisions: int
    cll: float
    clr: float
    kl: float
    eu_decisions: float
    """Share of decisions taken at step 3 (expected utility)."""
    eu_episodes: float
    fallbacks: int
    decision_ms: float


def summarise(records: Iterable[EpisodeRecord]) -> list[Summary]:
    """One Summary per (scenario, method), in first-seen order."""
    groups: dict[tuple[str, str], list[EpisodeRecord]] = {}
    for record in records:
        groups.setdefault((record.scenario, record.method), []).append(record)
    return [_summary(scenario, method, rows) for (scenario, method), rows in groups.items()]


def _share(part: int, whole: int) -> float:
    return part / whole if whole else 0.0


def _summary(scenario: str, method: str, rows: list[EpisodeRecord]) -> Summary:
    n = len(rows)
    outcomes = Counter(r.outcome for r in rows)
    maneuvers: Counter[str] = Counter()
    steps: Counter[str] = Counter()
    for r in rows:
        maneuvers.update(r.maneuvers)
        steps.update(r.steps)
    decisions = sum(r.decisions for r in rows)
    headways = [r.mean_headway for r in rows if r.mean_headway is not None]
    timed = [r.decision_ms for r in rows if r.decisions]
    return Summary(
        scenario=scenario,
        method=method,
        episodes=n,
        n_col=outcomes["collision"],
        cr=_share(outcomes["collision"], n),
        cr_ci=wilson_interval(outcomes["collision"], n),
        sr=_share(outcomes["success"], n),
        sr_ci=wilson_interval(outcomes["success"], n),
        stuck=outcomes["stuck"],
        timeout=outcomes["timeout"],
        headway=fmean(headways) if headways else None,
        speed=fmean(r.mean_speed for r in rows),
        accel=fmean(r.mean_accel for r in rows),
        duration=fmean(r.duration for r in rows),
        decisions=decisions,
        cll=_share(maneuvers["lane_left"], decisions),
        clr=_share(maneuvers["lane_right"], decisions),
        kl=_share(sum(r.keep_lane for r in rows), decisions),
        eu_decisions=_share(steps["expected_utility"], decisions),
        eu_episodes=_share(sum(1 for r in rows if r.steps.get("expected_utility")), n),
        fallbacks=sum(r.fallbacks for r in rows),
        decision_ms=fmean(timed) if timed else 0.0,
    )


def exact_mcnemar(only_first: int, only_second: int) -> float:
    """Two-sided exact McNemar p-value: binomial test of the discordant pairs against 1/2."""
    from scipy.stats import binomtest  # scipy.stats takes long to import: only for reports

    discordant = only_first + only_second
    if discordant == 0:
        return 1.0
    return float(binomtest(only_first, discordant, 0.5, alternative="two-sided").pvalue)


class Paired(msgspec.Struct):
    """One outcome of ``method`` against the reference on the episodes both played."""

    pairs: int
    method_only: int
    """Pairs where only ``method`` had the outcome (e.g. collided)."""
    reference_only: int
    p_value: float


class Comparison(msgspec.Struct):
    """A method against the reference method in one scenario (paired by episode and seed)."""

    scenario: str
    method: str
    reference: str
    collision: Paired
    success: Paired


def _paired(pairs: list[tuple[EpisodeRecord, EpisodeRecord]], outcome: str) -> Paired:
    mine = sum(1 for m, r in pairs if getattr(m, outcome) and not getattr(r, outcome))
    theirs = sum(1 for m, r in pairs if getattr(r, outcome) and not getattr(m, outcome))
    return Paired(len(pairs), mine, theirs, exact_mcnemar(mine, theirs))


def compare(
    records: Iterable[EpisodeRecord], reference: str = REFERENCE_METHOD
) -> list[Comparison]:
    """Every other method of each scenario against ``reference``, on the common episodes."""
    by_key = {(r.scenario, r.method, r.episode, r.seed): r for r in records}
    groups = sorted({(s, m) for s, m, _, _ in by_key if m != reference})
    comparisons = []
    for scenario, method in groups:
        pairs = [
            (row, by_key[(scenario, reference, episode, seed)])
            for (s, m, episode, seed), row in by_key.items()
            if (s, m) == (scenario, method) and (scenario, reference, episode, seed) in by_key
        ]
        if pairs:
            comparisons.append(
                Comparison(
                    scenario,
                    method,
                    reference,
                    _paired(pairs, "collision"),
                    _paired(pairs, "success"),
                )
            )
    return comparisons
