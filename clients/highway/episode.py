"""One highway-env episode, the settings of a run, and the player a worker plays tasks with.

One episode (:func:`run_episode`): reset the scenario with the episode's seed; at every decision
step (policy frequency) draw the IVs' actions, and while the ego's maneuver is open observe the
world, ask the decider, apply the decision; then advance the simulation frame by frame. The loop
itself is :func:`drive`, which waits for each decision: the Gymnasium environments
(:mod:`.maneuver_env`) drive the same loop with an agent's maneuvers, and :class:`Episode` holds
one episode in play, so that :func:`run_side_by_side` decides several in one batch (and
simulates some while the service decides others). Ends:

* ``collision``: the ego crashed (into a vehicle or the obstacle closing the acceleration lane);
* ``success``: the ego reached the goal (merged and x >= 370 m; 10 m down the exit road;
  HIGHWAY_SECTION metres of highway) without collision;
* ``stuck``: the ego has been slower than STUCK_SPEED for STUCK_TIME seconds in a row;
* ``timeout``: the time limit passed first (the scenario's own, or the run's ``--time-limit``;
  also a failure: not a success).

Episode ``i`` of a run with seed ``S`` uses seed ``S + i`` in every scenario and for every
method: same initial setup and same IV draws (common random numbers). The run itself (pool,
resume, progress) is the shared front-end layer's (:mod:`qgdm_service.frontend`).
"""

from __future__ import annotations

import math
import time
from collections import Counter, deque
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field
from statistics import fmean
from typing import Protocol

import numpy as np

from qgdm_bench.highway.control import apply_decision, finish_maneuver
from qgdm_bench.highway.observe import observe
from qgdm_bench.highway.scenarios import (
    POLICY_FREQUENCY,
    SIMULATION_FREQUENCY,
    ScenarioEnv,
    make_scenario,
)
from qgdm_service.evaluation.metrics import EpisodeRecord
from qgdm_service.frontend.executor import Task
from qgdm_service.frontend.measures import COLLISION, HEADWAY_RANGE, STUCK, SUCCESS, TIMEOUT
from qgdm_service.frontend.service import DecisionClient
from qgdm_service.service.client import Pending
from qgdm_service.world.schema import DecisionMsg, WorldState

STUCK_SPEED = 0.5
"""m/s: slower than this counts as standing still."""
STUCK_TIME = 8.0
"""s: standing still this long in a row ends the episode as ``stuck``."""

Decide = Callable[[WorldState], DecisionMsg]


class Submitter(Protocol):
    """What :func:`run_side_by_side` decides with: a client's ``submit_many``, and whether it
    returns before the decisions are made (``overlaps``)."""

    overlaps: bool

    def submit_many(self, states: list[WorldState]) -> Pending: ...


def _headway(env: ScenarioEnv) -> float | None:
    """Bumper-to-bumper gap from the ego to its leader on its lane, if within HEADWAY_RANGE."""
    ego = env.ego
    front, _ = env.road.neighbour_vehicles(ego, ego.lane_index)
    if front is None:
        return None
    gap = ego.lane_distance_to(front) - 0.5 * (ego.LENGTH + front.LENGTH)
    return float(gap) if gap <= HEADWAY_RANGE else None


@dataclass
class Trace:
    """What :func:`drive` measured so far, and how the episode ended (None while it runs)."""

    outcome: str | None = None
    decision_step: int = 0
    """Decision steps started (with or without a decision of the method)."""
    speeds: list[float] = field(default_factory=list)
    accels: list[float] = field(default_factory=list)
    headways: list[float] = field(default_factory=list)


def drive(
    env: ScenarioEnv, trace: Trace, on_step: Callable[[], None] | None = None
) -> Generator[None, DecisionMsg, None]:
    """The loop of one episode of the (just reset) ``env``, one decision step at a time.

    It yields whenever the ego's maneuver is open and waits for the decision to be sent in
    (``loop.send(decision)``); once the maneuver is over it drives on alone until an outcome.
    ``on_step`` is called at the start and after every decision step's frames (e.g. to render
    one frame per decision step).
    """
    frames = env.frames_per_decision
    ego = env.ego
    still = 0.0
    dt = 1.0 / env.config["simulation_frequency"]
    if on_step is not None:
        on_step()
    while trace.outcome is None:
        env.draw_iv_actions()
        if not env.maneuver_done():
            apply_decision(env, (yield))
        elif ego.longitudinal != "idm":
            finish_maneuver(env)
        headway = _headway(env)
        if headway is not None:
            trace.headways.append(headway)
        trace.decision_step += 1
        for _ in range(frames):
            env.advance_frame()
            trace.speeds.append(float(ego.speed))
            trace.accels.append(float(ego.action["acceleration"]))
            still = still + dt if ego.speed < STUCK_SPEED else 0.0
            if ego.crashed:
                trace.outcome = COLLISION
            elif env.completed():
                trace.outcome = SUCCESS
            elif still >= STUCK_TIME:
                trace.outcome = STUCK
            elif env.time >= env.config["time_limit"] - 1e-9:
                trace.outcome = TIMEOUT
            if trace.outcome is not None:
                break
        if on_step is not None:
            on_step()


class Episode:
    """One episode in play: reset with its seed, then driven one decision at a time.

    ``state`` is the world state waiting for a decision (None once the episode has ended);
    :meth:`take` applies its decision and drives on to the next one. Episodes advance
    independently, so several can be played side by side and decided in one batch.
    """

    def __init__(
        self,
        env: ScenarioEnv,
        scenario: str,
        method: str,
        episode: int,
        seed: int,
        on_step: Callable[[], None] | None = None,
    ) -> None:
        self._wall = time.perf_counter()
        self.env = env
        self.scenario, self.method, self.episode, self.seed = scenario, method, episode, seed
        env.reset(seed=seed)
        self.steps: Counter[str] = Counter()
        self.maneuvers: Counter[str] = Counter()
        self.fallbacks = 0
        self.latencies: list[float] = []
        self.trace = Trace()
        self._loop = drive(env, self.trace, on_step)
        self.state: WorldState | None = None
        self._advance(None)

    def take(self, decision: DecisionMsg, seconds: float) -> None:
        """Count ``decision`` (``seconds``: what waiting for it cost), apply it and drive on."""
        self.latencies.append(seconds)
        self.steps[decision.step] += 1
        self.maneuvers[decision.maneuver] += 1
        self.fallbacks += decision.fallback
        self._advance(decision)

    def _advance(self, decision: DecisionMsg | None) -> None:
        """Drive to the next decision step (observing its state) or to the end."""
        try:
            if decision is None:
                next(self._loop)
            else:
                self._loop.send(decision)
        except StopIteration:
            self.state = None
            return
        tag = f"{self.scenario}:{self.episode}:{self.trace.decision_step}"
        self.state = observe(self.env, self.method, tag)

    def record(self) -> EpisodeRecord:
        """The episode's record (once it has ended)."""
        if self.state is not None:
            raise RuntimeError("the episode is still waiting for a decision")
        decisions = sum(self.steps.values())
        latencies = self.latencies
        p50, p99 = np.percentile(latencies, [50, 99]) * 1e3 if latencies else (None, None)
        trace = self.trace
        return EpisodeRecord(
            scenario=self.scenario,
            method=self.method,
            episode=self.episode,
            seed=self.seed,
            outcome=trace.outcome,
            duration=round(float(self.env.time), 6),
            decisions=decisions,
            mean_speed=fmean(trace.speeds),
            mean_accel=fmean(trace.accels),
            mean_headway=fmean(trace.headways) if trace.headways else None,
            steps=dict(self.steps),
            maneuvers=dict(self.maneuvers),
            fallbacks=self.fallbacks,
            decision_ms=1e3 * sum(latencies) / decisions if decisions else 0.0,
            decision_p50_ms=None if p50 is None else float(p50),
            decision_p99_ms=None if p99 is None else float(p99),
            wall_s=time.perf_counter() - self._wall,
        )


def run_episode(
    env: ScenarioEnv,
    decide: Decide,
    scenario: str,
    method: str,
    episode: int,
    seed: int,
    on_step: Callable[[], None] | None = None,
) -> EpisodeRecord:
    """Play one episode of ``env`` with ``method`` and return its record (``on_step``: see
    :func:`drive`)."""
    played = Episode(env, scenario, method, episode, seed, on_step)
    while played.state is not None:  # the loop waits for a decision: decide, send it in
        started = time.perf_counter()
        decision = decide(played.state)
        played.take(decision, time.perf_counter() - started)
    return played.record()


def run_side_by_side(
    envs: Sequence[ScenarioEnv],
    client: Submitter,
    scenario: str,
    method: str,
    episodes: Sequence[tuple[int, int]],
) -> list[EpisodeRecord]:
    """Play the ``(episode, seed)`` episodes at once, one on each env of ``envs``, their
    states decided in batches (one batch message through the service). A ``client`` that
    overlaps (:meth:`QGDMClient.submit_many`) has two batches in flight: while the service
    decides one, the episodes of the other take their decisions and simulate on to their next
    states; otherwise every state waiting goes in one batch. Each record is the one
    :func:`run_episode` gives; its decision time is its share of what submitting and waiting
    for each of its batches cost, its wall time from its reset to its end.
    """
    if len(envs) < len(episodes):
        raise ValueError(f"{len(episodes)} episodes side by side need as many envs")
    playing = [
        Episode(env, scenario, method, episode, seed)
        for env, (episode, seed) in zip(envs, episodes, strict=False)
    ]
    in_flight: deque[tuple[list[Episode], Pending, float]] = deque()

    def submit(batch: list[Episode]) -> None:
        started = time.perf_counter()
        pending = client.submit_many([played.state for played in batch])  # type: ignore[misc]
        in_flight.append((batch, pending, time.perf_counter() - started))

    def submit_waiting(batch: list[Episode]) -> None:
        """Submit the episodes of ``batch`` still playing; in two batches if the client
        overlaps and none other is in flight (one is decided while the other simulates)."""
        waiting = [played for played in batch if played.state is not None]
        halves = [waiting[: len(waiting) // 2], waiting[len(waiting) // 2 :]]
        for part in halves if client.overlaps and not in_flight else [waiting]:
            if part:
                submit(part)

    submit_waiting(playing)
    while in_flight:
        batch, pending, cost = in_flight.popleft()
        started = time.perf_counter()
        decisions = pending.result()
        share = (cost + time.perf_counter() - started) / len(batch)
        for played, decision in zip(batch, decisions, strict=True):
            played.take(decision, share)
        submit_waiting(batch)
    return [played.record() for played in playing]


@dataclass(frozen=True)
class RunSettings:
    """What a run plays (:meth:`plan`) and what its rows depend on (:meth:`identity`)."""

    scenarios: tuple[str, ...]
    methods: tuple[str, ...]
    episodes: int
    seed: int = 0
    simulation_frequency: int | None = None
    policy_frequency: int | None = None
    time_limit: float | None = None
    """Simulated seconds an episode may last (None: each scenario's own ``TIME_LIMIT``)."""
    lockstep: int = 1
    """Episodes a worker plays side by side, decided one batch message per decision step (not
    in the identity: the rows are the same whatever it is)."""

    def __post_init__(self) -> None:
        if self.episodes < 0:
            raise ValueError(f"--episodes must be >= 0, got {self.episodes}")
        if self.lockstep < 1:
            raise ValueError(f"--lockstep must be >= 1, got {self.lockstep}")
        if self.time_limit is not None and not (0 < self.time_limit < math.inf):
            raise ValueError(
                f"--time-limit must be a positive number of seconds, got {self.time_limit}"
            )
        sim = self.simulation_frequency or SIMULATION_FREQUENCY
        policy = self.policy_frequency or POLICY_FREQUENCY
        if sim <= 0 or policy <= 0 or sim % policy:
            raise ValueError(
                f"simulation frequency {sim} Hz must be a positive integer multiple of the"
                f" policy frequency {policy} Hz"
            )

    def env_config(self) -> dict:
        """highway-env config overrides of this run."""
        config = {}
        if self.simulation_frequency is not None:
            config["simulation_frequency"] = self.simulation_frequency
        if self.policy_frequency is not None:
            config["policy_frequency"] = self.policy_frequency
        if self.time_limit is not None:
            config["time_limit"] = float(self.time_limit)
        return config

    def identity(self) -> dict:
        """What a row depends on besides its key (effective frequencies: a changed default
        shows). A time limit is in it only when set, so that the runs stored before the option
        (every scenario at its own limit) keep their identity and still resume."""
        identity: dict = {
            "seed": self.seed,
            "simulation_frequency": self.simulation_frequency or SIMULATION_FREQUENCY,
            "policy_frequency": self.policy_frequency or POLICY_FREQUENCY,
        }
        if self.time_limit is not None:
            identity["time_limit"] = float(self.time_limit)
        return identity

    def plan(self) -> dict:
        """Which rows the run plays."""
        return {
            "scenarios": list(self.scenarios),
            "methods": list(self.methods),
            "episodes": self.episodes,
        }

    def tasks(self) -> list[Task]:
        """Every episode of the run, group by group (scenario, method), episodes in order."""
        return [
            Task(scenario, method, episode)
            for scenario in self.scenarios
            for method in self.methods
            for episode in range(self.episodes)
        ]


class HighwayPlayer:
    """The player of one worker: each scenario's envs made once, episodes decided by
    ``client``; one at a time (``player(task)``) or side by side (:meth:`side_by_side`)."""

    def __init__(self, settings: RunSettings, client: DecisionClient) -> None:
        self.settings = settings
        self.client = client
        self._envs: dict[str, list[ScenarioEnv]] = {}

    def envs(self, scenario: str, count: int) -> list[ScenarioEnv]:
        """``count`` envs of ``scenario`` (made on first need, then reused)."""
        made = self._envs.setdefault(scenario, [])
        while len(made) < count:
            made.append(make_scenario(scenario, self.settings.env_config()))
        return made[:count]

    def __call__(self, task: Task) -> list[EpisodeRecord]:
        (env,) = self.envs(task.scenario, 1)
        return [run_episode(env, self.client.decide, *task, self.settings.seed + task.episode)]

    def side_by_side(self, tasks: Sequence[Task]) -> list[list[EpisodeRecord]]:
        """The tasks (one scenario and method) played at once, each its one row."""
        scenario, method, _ = tasks[0]
        episodes = [(task.episode, self.settings.seed + task.episode) for task in tasks]
        envs = self.envs(scenario, len(tasks))
        records = run_side_by_side(envs, self.client, scenario, method, episodes)
        return [[record] for record in records]


def make_player(settings: RunSettings, client: DecisionClient) -> HighwayPlayer:
    """The player of one worker (see :class:`HighwayPlayer`)."""
    return HighwayPlayer(settings, client)
