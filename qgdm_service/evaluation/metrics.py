"""Episode records and the paper's metrics (spec §5) with 95 % Wilson intervals.

CR: share of episodes with an ego collision; SR: share with no collision and not stuck (the
ego completed its maneuver in time); n_col: number of collision episodes; headway, speed,
acceleration, duration: means over episodes of per-episode means; CLL / CLR / KL: shares of
lane-left / lane-right / keep-lane decisions among all decisions; ``eu_episodes``: share of
episodes with at least one step-3 ('expected_utility') decision (do real conflicts arise?).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable
from statistics import fmean

import msgspec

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
    wall_s: float = 0.0
    """Wall time of the whole episode, s."""

    @property
    def collision(self) -> bool:
        return self.outcome == "collision"

    @property
    def success(self) -> bool:
        return self.outcome == "success"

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
        kl=_share(decisions - maneuvers["lane_left"] - maneuvers["lane_right"], decisions),
        eu_decisions=_share(steps["expected_utility"], decisions),
        eu_episodes=_share(sum(1 for r in rows if r.steps.get("expected_utility")), n),
        fallbacks=sum(r.fallbacks for r in rows),
        decision_ms=fmean(timed) if timed else 0.0,
    )
