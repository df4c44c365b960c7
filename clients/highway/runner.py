"""Episode loop and the parallel, resumable benchmark run.

One episode (:func:`run_episode`): reset the scenario with the episode's seed; at every decision
step (policy frequency) draw the IVs' actions, and while the ego's maneuver is open observe the
world, ask the decider, apply the decision; then advance the simulation frame by frame. Ends:

* ``collision``: the ego crashed (into a vehicle or the obstacle closing the acceleration lane);
* ``success``: the ego reached the goal (merged and x >= 370 m; 10 m down the exit road;
  HIGHWAY_SECTION metres of highway) without collision;
* ``stuck``: the ego has been slower than STUCK_SPEED for STUCK_TIME seconds in a row;
* ``timeout``: the scenario's time limit passed first (also a failure: not a success).

Episode ``i`` of a run with seed ``S`` uses seed ``S + i`` in every scenario and for every
method: same initial setup and same IV draws (common random numbers).
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from statistics import fmean

from clients.highway.adapter import apply_decision, finish_maneuver
from clients.highway.observe import observe
from clients.highway.scenarios import (
    POLICY_FREQUENCY,
    SIMULATION_FREQUENCY,
    ScenarioEnv,
    make_scenario,
)
from qgdm_service.evaluation.metrics import EpisodeRecord
from qgdm_service.evaluation.store import ResultsStore
from qgdm_service.world.schema import DecisionMsg, WorldState

STUCK_SPEED = 0.5
"""m/s: slower than this counts as standing still."""
STUCK_TIME = 8.0
"""s: standing still this long in a row ends the episode as ``stuck``."""
HEADWAY_RANGE = 200.0
"""m: a leader farther away than this does not count for the headway metric."""

Decide = Callable[[WorldState], DecisionMsg]


def _headway(env: ScenarioEnv) -> float | None:
    """Bumper-to-bumper gap from the ego to its leader on its lane, if within HEADWAY_RANGE."""
    ego = env.ego
    front, _ = env.road.neighbour_vehicles(ego, ego.lane_index)
    if front is None:
        return None
    gap = ego.lane_distance_to(front) - 0.5 * (ego.LENGTH + front.LENGTH)
    return float(gap) if gap <= HEADWAY_RANGE else None


def run_episode(
    env: ScenarioEnv, decide: Decide, scenario: str, method: str, episode: int, seed: int
) -> EpisodeRecord:
    """Play one episode of ``env`` with ``method`` and return its record."""
    wall = time.perf_counter()
    env.reset(seed=seed)
    frames = env.frames_per_decision
    ego = env.ego
    steps: Counter[str] = Counter()
    maneuvers: Counter[str] = Counter()
    fallbacks = 0
    decision_s = 0.0
    speeds: list[float] = []
    accels: list[float] = []
    headways: list[float] = []
    still = 0.0
    dt = 1.0 / env.config["simulation_frequency"]
    outcome = None
    decision_step = 0
    while outcome is None:
        env.draw_iv_actions()
        if not env.maneuver_done():
            state = observe(env, method, f"{scenario}:{episode}:{decision_step}")
            started = time.perf_counter()
            decision = decide(state)
            decision_s += time.perf_counter() - started
            apply_decision(env, decision)
            steps[decision.step] += 1
            maneuvers[decision.maneuver] += 1
            fallbacks += decision.fallback
        elif ego.longitudinal != "idm":
            finish_maneuver(env)
        headway = _headway(env)
        if headway is not None:
            headways.append(headway)
        decision_step += 1
        for _ in range(frames):
            env.advance_frame()
            speeds.append(float(ego.speed))
            accels.append(float(ego.action["acceleration"]))
            still = still + dt if ego.speed < STUCK_SPEED else 0.0
            if ego.crashed:
                outcome = "collision"
            elif env.completed():
                outcome = "success"
            elif still >= STUCK_TIME:
                outcome = "stuck"
            elif env.time >= env.config["time_limit"] - 1e-9:
                outcome = "timeout"
            if outcome is not None:
                break
    decisions = sum(steps.values())
    return EpisodeRecord(
        scenario=scenario,
        method=method,
        episode=episode,
        seed=seed,
        outcome=outcome,
        duration=round(float(env.time), 6),
        decisions=decisions,
        mean_speed=fmean(speeds),
        mean_accel=fmean(accels),
        mean_headway=fmean(headways) if headways else None,
        steps=dict(steps),
        maneuvers=dict(maneuvers),
        fallbacks=fallbacks,
        decision_ms=1e3 * decision_s / decisions if decisions else 0.0,
        wall_s=time.perf_counter() - wall,
    )


@dataclass(frozen=True)
class RunSettings:
    """What a run does; ``connect`` empty and ``in_process`` True: decide in this process."""

    scenarios: tuple[str, ...]
    methods: tuple[str, ...]
    episodes: int
    seed: int = 0
    workers: int = 1
    in_process: bool = True
    connect: tuple[str, ...] = ()
    timeout: float = 0.5
    namespace: str = "qgdm"
    simulation_frequency: int | None = None
    policy_frequency: int | None = None

    def env_config(self) -> dict:
        """highway-env config overrides of this run."""
        config = {}
        if self.simulation_frequency is not None:
            config["simulation_frequency"] = self.simulation_frequency
        if self.policy_frequency is not None:
            config["policy_frequency"] = self.policy_frequency
        return config


def check_frequencies(settings: RunSettings) -> None:
    """ValueError unless the simulation frequency is an integer multiple of the policy's."""
    sim = settings.simulation_frequency or SIMULATION_FREQUENCY
    policy = settings.policy_frequency or POLICY_FREQUENCY
    if sim <= 0 or policy <= 0 or sim % policy:
        raise ValueError(
            f"simulation frequency {sim} Hz must be a positive integer multiple of the"
            f" policy frequency {policy} Hz"
        )


def _make_client(settings: RunSettings):
    """The decision client of a worker: in-process, or Zenoh to a running ``qgdm serve``."""
    from qgdm_service.service.client import InProcessClient, QGDMClient

    if settings.in_process:
        return InProcessClient()
    return QGDMClient(
        connect=list(settings.connect), timeout=settings.timeout, namespace=settings.namespace
    )


_worker: dict = {}


def _init_worker(settings: RunSettings) -> None:
    _worker["settings"] = settings
    _worker["client"] = _make_client(settings)
    _worker["envs"] = {}


class EpisodeError(RuntimeError):
    """An episode could not be played (e.g. the service rejected a world state)."""


def _play(task: tuple[str, str, int]) -> EpisodeRecord:
    """Play one (scenario, method, episode) task in this worker."""
    scenario, method, episode = task
    settings: RunSettings = _worker["settings"]
    envs = _worker["envs"]
    try:
        if scenario not in envs:
            envs[scenario] = make_scenario(scenario, settings.env_config())
        client = _worker["client"]
        return run_episode(envs[scenario], client.decide, scenario, method, episode,
                           settings.seed + episode)  # fmt: skip
    except Exception as exc:
        raise EpisodeError(f"{scenario} / {method} / episode {episode}: {exc}") from None


def pending_tasks(settings: RunSettings, done: set[tuple[str, str, int]]) -> list[tuple]:
    """Tasks not yet in the store, episode-major so a partial run covers every group."""
    return [
        (scenario, method, episode)
        for episode in range(settings.episodes)
        for scenario in settings.scenarios
        for method in settings.methods
        if (scenario, method, episode) not in done
    ]


def run(
    settings: RunSettings, store: ResultsStore, progress: Callable[[str], None] | None = None
) -> int:
    """Play every pending episode of ``settings`` into ``store``; return how many were played."""
    check_frequencies(settings)
    tasks = pending_tasks(settings, store.done())
    store.write_run(
        {
            "scenarios": list(settings.scenarios),
            "methods": list(settings.methods),
            "episodes": settings.episodes,
            "seed": settings.seed,
            "simulation_frequency": settings.simulation_frequency,
            "policy_frequency": settings.policy_frequency,
        }
    )
    say = progress or (lambda _line: None)
    total = len(tasks)
    say(f"{total} episode(s) to play, {len(store.done())} already stored")
    if not total:
        return 0
    started = time.perf_counter()
    workers = max(1, min(settings.workers, total))
    if workers == 1:
        _init_worker(settings)
        try:
            results = map(_play, tasks)
            _collect(results, store, total, started, say)
        finally:
            _worker["client"].close()
            _worker.clear()
    else:
        context = multiprocessing.get_context("spawn")
        with context.Pool(workers, initializer=_init_worker, initargs=(settings,)) as pool:
            _collect(pool.imap_unordered(_play, tasks, chunksize=1), store, total, started, say)
    return total


def _collect(results, store: ResultsStore, total: int, started: float, say) -> None:
    """Store each finished episode at once and report progress about every 2 s."""
    last = 0.0
    outcomes: Counter[str] = Counter()
    for k, record in enumerate(results, 1):
        store.append(record)
        outcomes[record.outcome] += 1
        now = time.perf_counter()
        if now - last >= 2.0 or k == total:
            last = now
            rate = k / (now - started)
            tally = " ".join(f"{name}={count}" for name, count in sorted(outcomes.items()))
            say(f"[{k}/{total}] {rate:.2f} episodes/s  {tally}")


def print_progress(line: str) -> None:
    """Progress lines go to stderr (stdout stays for results)."""
    print(line, file=sys.stderr, flush=True)


__all__: Sequence[str] = ("EpisodeError", "RunSettings", "pending_tasks", "run", "run_episode")
