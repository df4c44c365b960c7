"""Episode records and the QGDM paper's metrics (Sec. IV, Results) with 95 % Wilson intervals.

CR: share of episodes with an ego collision; SR: share of successes (the ego completed its
maneuver in time: a timeout fails too); SR_paper: share with no collision and not stuck, the
paper's count (it fails an episode only for a collision or for getting stuck); n_col: number of
collision episodes; headway, speed, acceleration, duration: means over episodes of per-episode
means; CLL / CLR / KL: shares of lane-left / lane-right / keep-lane decisions among all
decisions, and the same counts per simulated minute; ``eu_decisions``: share of dilemma
(step-3, 'expected_utility') decisions; ``eu_episodes``: share of episodes with at least one
(do real conflicts arise?). :func:`compare` pairs every method with a reference method on the
same episodes (same seeds) and tests the difference with an exact McNemar test;
:func:`pareto_front` names the methods no other beats on both CR and SR.
Both group the rows of a DataFrame (:mod:`qgdm_service.evaluation.frame`); the means are
``statistics.fmean`` (exactly rounded sums), so the numbers do not depend on the row order.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping
from statistics import fmean
from typing import TYPE_CHECKING

import msgspec

from qgdm_service.engine.pipeline import STEPS
from qgdm_service.world.methods import BASELINE_STEP

if TYPE_CHECKING:
    import pandas as pd

FALLBACK_STEP = "fallback"
"""Step of a decision the client's fallback rule took (the client reports it under this name)."""
DECISION_STEPS = (*STEPS, BASELINE_STEP, FALLBACK_STEP)
"""What can decide: the pipeline's three steps, a baseline method, the client's fallback."""
REFERENCE_METHOD = "qgdm-g"
"""The method every other one is compared with (paired, same seeds)."""
METHOD_ORDER = ("qgdm-g", "qgdm-u", "cg-ms", "cg-epd", "cg-ne", "cor-mp", "idm", "mobil",
                "idm-mobil")  # fmt: skip
"""The QGDM paper's order of the methods (quantum, classical games, rule baselines): reports
list methods in this order, any other method after them by name."""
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
    shared: str = ""
    """The method whose row this is a copy of (its timing columns too); empty: played.
    See :mod:`qgdm_service.frontend.sharing`."""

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


def method_rank(method: str) -> tuple[int, str]:
    """Sort key of a method: its place in METHOD_ORDER, unknown methods after them by name."""
    known = method in METHOD_ORDER
    return (METHOD_ORDER.index(method) if known else len(METHOD_ORDER), method)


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
    sr_paper: float
    """Share of episodes with no collision and not stuck (the paper's success)."""
    sr_paper_ci: tuple[float, float]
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
    left_per_min: float
    """Lane-left decisions per simulated minute (all episodes' counts over their time)."""
    right_per_min: float
    keep_per_min: float
    eu_decisions: float
    """Share of decisions taken at step 3 (expected utility)."""
    eu_episodes: float
    fallbacks: int
    decision_ms: float
    """Mean decision round trip over the played episodes with decisions (copies left out)."""
    shared: int
    """Episodes that are copies of another method's row (:attr:`EpisodeRecord.shared`)."""


def summarise(frame: pd.DataFrame) -> list[Summary]:
    """One Summary per (scenario, method), in first-seen order; ``frame`` as from
    :func:`~qgdm_service.evaluation.frame.load_results` or ``records_frame``."""
    groups = frame.groupby(["scenario", "method"], sort=False)
    return [_summary(scenario, method, rows) for (scenario, method), rows in groups]


def _share(part: int, whole: int) -> float:
    return part / whole if whole else 0.0


def _per(count: int, minutes: float) -> float:
    return count / minutes if minutes > 0 else 0.0


def _total(rows: pd.DataFrame, column: str) -> int:
    return int(rows[column].sum())


def _summary(scenario: str, method: str, rows: pd.DataFrame) -> Summary:
    n = len(rows)
    outcomes = Counter(str(outcome) for outcome in rows["outcome"])
    decisions = _total(rows, "decisions")
    headways = rows["mean_headway"].dropna()
    paper_successes = n - outcomes["collision"] - outcomes["stuck"]
    minutes = float(rows["duration"].sum()) / 60.0
    played = rows["shared"] == ""
    timed = rows.loc[played & (rows["decisions"] > 0), "decision_ms"]
    return Summary(
        scenario=str(scenario),
        method=str(method),
        episodes=n,
        n_col=outcomes["collision"],
        cr=_share(outcomes["collision"], n),
        cr_ci=wilson_interval(outcomes["collision"], n),
        sr=_share(outcomes["success"], n),
        sr_ci=wilson_interval(outcomes["success"], n),
        sr_paper=_share(paper_successes, n),
        sr_paper_ci=wilson_interval(paper_successes, n),
        stuck=outcomes["stuck"],
        timeout=outcomes["timeout"],
        headway=fmean(headways) if len(headways) else None,
        speed=fmean(rows["mean_speed"]),
        accel=fmean(rows["mean_accel"]),
        duration=fmean(rows["duration"]),
        decisions=decisions,
        cll=_share(_total(rows, "maneuvers_lane_left"), decisions),
        clr=_share(_total(rows, "maneuvers_lane_right"), decisions),
        kl=_share(_total(rows, "keep_lane"), decisions),
        left_per_min=_per(_total(rows, "maneuvers_lane_left"), minutes),
        right_per_min=_per(_total(rows, "maneuvers_lane_right"), minutes),
        keep_per_min=_per(_total(rows, "keep_lane"), minutes),
        eu_decisions=_share(_total(rows, "steps_expected_utility"), decisions),
        eu_episodes=_share(int((rows["steps_expected_utility"] > 0).sum()), n),
        fallbacks=_total(rows, "fallbacks"),
        decision_ms=fmean(timed) if len(timed) else 0.0,
        shared=int((~played).sum()),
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
    success_paper: Paired
    """No collision and not stuck (the paper's success)."""


def _paired(pairs: pd.DataFrame, outcome: str) -> Paired:
    mine, theirs = pairs[outcome], pairs[f"{outcome}_reference"]
    only_mine, only_theirs = int((mine & ~theirs).sum()), int((theirs & ~mine).sum())
    return Paired(len(pairs), only_mine, only_theirs, exact_mcnemar(only_mine, only_theirs))


def compare(frame: pd.DataFrame, reference: str = REFERENCE_METHOD) -> list[Comparison]:
    """Every other method of each scenario against ``reference``, on the common episodes
    (same scenario, episode and seed; a later duplicate row wins)."""
    key = ["scenario", "episode", "seed"]
    rows = frame.drop_duplicates([*key, "method"], keep="last")
    rows = rows.assign(success_paper=~rows["collision"] & ~rows["stuck"])
    outcomes = ["collision", "success", "success_paper"]
    theirs = rows.loc[rows["method"] == reference, [*key, *outcomes]]
    pairs = rows[rows["method"] != reference].merge(theirs, on=key, suffixes=("", "_reference"))
    return [
        Comparison(
            str(scenario),
            str(method),
            reference,
            *(_paired(group, outcome) for outcome in outcomes),
        )
        for (scenario, method), group in pairs.groupby(["scenario", "method"], sort=True)
    ]


def pareto_front(points: Mapping[str, tuple[float, float]]) -> set[str]:
    """The names whose (CR, SR) no other point beats: none has a CR as low and an SR as high,
    one of them strictly (lower CR and higher SR are better)."""

    def beats(a: tuple[float, float], b: tuple[float, float]) -> bool:
        return a[0] <= b[0] and a[1] >= b[1] and a != b

    return {name for name, p in points.items() if not any(beats(q, p) for q in points.values())}
