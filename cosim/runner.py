"""One co-simulation run: background traffic, egos inserted over time, decisions at 1 Hz.

Every ``decision_period`` seconds the states of all controlled egos are sent in one batch
(``decide_many``) and the decisions applied (:mod:`.control`). An ego's trip:

1. inserted on the on-ramp (merge) or a random approach with a random exit (roundabout) at
   ``warmup + i · (duration - warmup) / egos``; SUMO drives it at first;
2. controlled from the start of the acceleration lane (merge) or ``control_distance`` m before
   its entry (roundabout) until it is on the main road / the ring, then released to SUMO;
3. ends as ``success`` (it reached its destination), ``collision`` (SUMO reported it in a
   collision, or it ran into the end of the acceleration lane: it stopped harder than any car
   can brake), ``stuck`` (standing still under control for ``stuck_time`` s) or ``timeout``
   (still travelling ``trip_timeout`` s after departure). A crashed / stuck ego is removed.

The run goes on past ``duration`` until every ego's trip has ended. One row per trip
(:class:`CosimTrip`, an evaluation :class:`EpisodeRecord` with co-simulation fields) and one
network summary per run (throughput, mean time loss and delay of all vehicles).
"""

from __future__ import annotations

import math
import random
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Protocol

from qgdm_service.evaluation.metrics import EpisodeRecord
from qgdm_service.world.schema import DecisionMsg, WorldState

from .control import IrrationalDrivers, apply_decision, release, take_control
from .network import ACCELERATION_LANE, NetworkModel
from .session import NETWORKS_DIR, SumoSession, libsumo
from .state import NO_DISTANCE, StateBuilder, observe_all

EMERGENCY_DECEL = 9.0
"""m/s²: no car brakes harder; a bigger speed drop at the lane's end is a crash into it."""
STILL_SPEED = 0.1
"""m/s: below this a vehicle is standing."""
HEADWAY_RANGE = 200.0


class DecisionClient(Protocol):
    """What the runner needs of a client: InProcessClient and QGDMClient both fit."""

    def decide_many(self, states: list[WorldState]) -> list[DecisionMsg]: ...


@dataclass(frozen=True)
class RunConfig:
    """Everything that defines one run (with the seed, it fixes the result)."""

    network: str = "merge"
    demand: str = "high"
    method: str = "qgdm-g"
    egos: int = 10
    duration: float = 600.0
    seed: int = 0
    warmup: float = 60.0
    step_length: float = 0.1
    decision_period: float = 1.0
    irrational_share: float = 0.2
    irrational_reach: float = 60.0
    control_distance: float = 50.0
    stuck_time: float = 60.0
    trip_timeout: float = 300.0
    view: float = 150.0
    params: dict = field(default_factory=dict)
    networks_dir: str = str(NETWORKS_DIR)


class CosimTrip(EpisodeRecord, forbid_unknown_fields=False):
    """One ego trip: the evaluation's episode row plus what the co-simulation adds."""

    network: str = ""
    demand: str = ""
    ego_id: str = ""
    route: str = ""
    depart: float = 0.0
    """Simulation time the ego entered the network, s."""
    time_loss: float = 0.0
    """SUMO's time lost against driving at the desired speed, s."""
    controlled_time: float = 0.0
    waiting_time: float = 0.0
    """Seconds standing still while controlled."""
    collision_with: str | None = None
    collision_kind: str | None = None
    """SUMO's collision type (collision = rear-end, frontal, side, junction) or lane_end."""
    collision_role: str | None = None
    """collider (the ego ran into the other) or victim (the other ran into the ego)."""
    collision_phase: str | None = None
    """When it crashed: approaching (SUMO drove), controlled (decisions) or released."""


@dataclass
class _Trip:
    index: int
    ego_id: str
    route: str
    insert_at: float
    phase: str = "scheduled"  # scheduled, pending, approaching, controlled, released, done
    depart: float = 0.0
    wall_start: float = 0.0
    wall_end: float = 0.0
    accel_sum: float = 0.0
    samples: int = 0
    speed: float = 0.0
    distance: float = 0.0
    time_loss: float = 0.0
    controlled_time: float = 0.0
    still_time: float = 0.0
    waiting_time: float = 0.0
    headways: list[float] = field(default_factory=list)
    decisions: int = 0
    steps: Counter = field(default_factory=Counter)
    maneuvers: Counter = field(default_factory=Counter)
    fallbacks: int = 0
    decision_s: float = 0.0
    outcome: str | None = None
    end: float = 0.0
    collision_with: str | None = None
    collision_kind: str | None = None
    collision_role: str | None = None
    collision_phase: str | None = None


@dataclass
class RunResult:
    """The rows of a run and its network-level summary."""

    trips: list[CosimTrip]
    network: dict


def _schedule(config: RunConfig, rng: random.Random, routes: list[str]) -> list[_Trip]:
    span = max(config.duration - config.warmup, 0.0)
    interval = span / config.egos if config.egos else 0.0
    trips = []
    for i in range(config.egos):
        route = "onramp" if config.network == "merge" else rng.choice(routes)
        trips.append(_Trip(i, f"ego{i}", route, config.warmup + i * interval))
    return trips


def _read_statistics(path: Path) -> dict:
    """The all-vehicle trip statistics of SUMO's ``--statistic-output``."""
    root = ET.parse(path).getroot()
    stats = root.find("vehicleTripStatistics")
    safety = root.find("safety")
    out = {}
    if stats is not None:
        for key in ("count", "duration", "timeLoss", "departDelay", "waitingTime", "speed"):
            out[key] = float(stats.get(key, "nan"))
    if safety is not None:
        out["collisions"] = int(safety.get("collisions", "0"))
    return out


class Runner:
    """Runs one configuration against a decision client (one SUMO session, this process)."""

    def __init__(
        self,
        config: RunConfig,
        client: DecisionClient,
        progress: Callable[[str], None] | None = None,
        progress_every: float = 60.0,
    ) -> None:
        self.config = config
        self.client = client
        self.progress = progress
        self.progress_every = progress_every
        self.rng = random.Random(config.seed)
        self.irrational = IrrationalDrivers(config.irrational_share, self.rng)
        self.model: NetworkModel | None = None
        self.builder: StateBuilder | None = None
        self.trips: list[_Trip] = []
        self.by_id: dict[str, _Trip] = {}
        self.arrived_after_warmup = 0
        self.npc_collisions = 0
        self.decision_calls = 0
        self.decision_wall = 0.0

    def run(self) -> RunResult:
        """Simulate until every ego's trip has ended; the trip rows and network summary."""
        config = self.config
        wall_start = time.perf_counter()
        with tempfile.TemporaryDirectory(prefix="qgdm-cosim-") as tmp:
            stats_file = Path(tmp) / "statistics.xml"
            session = SumoSession(
                config.network,
                config.demand,
                config.seed,
                config.step_length,
                Path(config.networks_dir),
                (
                    "--statistic-output",
                    str(stats_file),
                    "--duration-log.statistics",
                    "true",
                    "--verbose",
                    "false",
                ),
            )
            with session:
                self._loop(session, wall_start)
                end_time = session.time
            statistics = _read_statistics(stats_file) if stats_file.exists() else {}
        wall = time.perf_counter() - wall_start
        simulated = end_time
        measured = max(simulated - config.warmup, 1e-9)
        network = {
            "network": config.network,
            "demand": config.demand,
            "method": config.method,
            "seed": config.seed,
            "egos": config.egos,
            "simulated_s": round(simulated, 3),
            "wall_s": wall,
            "real_time_factor": simulated / wall if wall > 0 else math.inf,
            "decisions": sum(t.decisions for t in self.trips),
            "decision_calls": self.decision_calls,
            "decision_wall_s": self.decision_wall,
            "decisions_per_wall_s": sum(t.decisions for t in self.trips) / wall if wall else 0.0,
            "throughput_veh_h": self.arrived_after_warmup * 3600.0 / measured,
            "npc_collisions": self.npc_collisions,
            "vehicles_arrived": statistics.get("count"),
            "mean_travel_time_s": statistics.get("duration"),
            "mean_time_loss_s": statistics.get("timeLoss"),
            "mean_depart_delay_s": statistics.get("departDelay"),
            "mean_waiting_time_s": statistics.get("waitingTime"),
            "mean_speed": statistics.get("speed"),
            "sumo_collisions": statistics.get("collisions"),
        }
        return RunResult([self._row(trip) for trip in self.trips], network)

    def _loop(self, session: SumoSession, wall_start: float) -> None:
        config = self.config
        self.model = NetworkModel.load(config.network)
        self.builder = StateBuilder(self.model, config.method, config.view, config.params)
        routes = sorted(libsumo.route.getIDList())
        self.trips = _schedule(config, self.rng, routes)
        self.by_id = {trip.ego_id: trip for trip in self.trips}
        per_decision = max(round(config.decision_period / config.step_length), 1)
        next_progress = self.progress_every
        step = 0
        hard_end = config.duration + config.trip_timeout + config.decision_period
        while True:
            now = session.time
            if now >= config.duration and all(t.phase == "done" for t in self.trips):
                break
            if now >= hard_end:
                for trip in self.trips:
                    if trip.phase != "done":
                        self._finish(trip, "timeout", now)
                break
            self._insert_due(now)
            if step % per_decision == 0:
                self._decide(now)
            session.step()
            step += 1
            self._after_step(session.time)
            if self.progress is not None and session.time >= next_progress:
                next_progress += self.progress_every
                self.progress(self._progress_line(session.time, wall_start))

    def _progress_line(self, now: float, wall_start: float) -> str:
        done = [t for t in self.trips if t.phase == "done"]
        outcomes = Counter(t.outcome for t in done)
        wall = time.perf_counter() - wall_start
        return (
            f"[{self.config.network} seed {self.config.seed}] "
            f"t={now:.0f}/{self.config.duration:.0f} s, egos done {len(done)}/{len(self.trips)} "
            f"(success {outcomes['success']}, collision {outcomes['collision']}, "
            f"stuck {outcomes['stuck']}, timeout {outcomes['timeout']}), "
            f"vehicles {libsumo.vehicle.getIDCount()}, {now / max(wall, 1e-9):.0f}x real time"
        )

    def _insert_due(self, now: float) -> None:
        for trip in self.trips:
            if trip.phase == "scheduled" and trip.insert_at <= now + 1e-9:
                libsumo.vehicle.add(
                    trip.ego_id, trip.route, typeID="ego", departLane="best", departSpeed="desired"
                )
                libsumo.vehicle.setLaneChangeMode(trip.ego_id, 0)
                trip.phase = "pending"

    def _controlled(self) -> list[_Trip]:
        return [trip for trip in self.trips if trip.phase == "controlled"]

    def _decide(self, now: float) -> None:
        controlled = self._controlled()
        if not controlled:
            return
        assert self.builder is not None and self.model is not None
        seen = observe_all()
        reach = self.config.irrational_reach
        near = {
            vid
            for vid, other in seen.items()
            if any(
                math.hypot(other.centre_x - seen[t.ego_id].centre_x,
                           other.centre_y - seen[t.ego_id].centre_y) <= reach
                for t in controlled
            )
        }  # fmt: skip
        self.irrational.act(self.config.decision_period, near)
        states = [self.builder.world_state(t.ego_id, seen, now, t.waiting_time) for t in controlled]
        started = time.perf_counter()
        decisions = self.client.decide_many(states)
        elapsed = time.perf_counter() - started
        self.decision_calls += 1
        self.decision_wall += elapsed
        share = elapsed / len(controlled)
        for trip, decision in zip(controlled, decisions, strict=True):
            trip.decisions += 1
            trip.decision_s += share
            trip.steps[decision.step] += 1
            trip.maneuvers[decision.maneuver] += 1
            trip.fallbacks += int(decision.fallback)
            leader = libsumo.vehicle.getLeader(trip.ego_id, HEADWAY_RANGE)
            if leader is not None and leader[0]:
                trip.headways.append(leader[1])
            apply_decision(
                trip.ego_id,
                decision,
                seen[trip.ego_id].speed,
                self.config.decision_period,
                self.model,
            )

    def _after_step(self, now: float) -> None:
        config = self.config
        departed = libsumo.simulation.getDepartedIDList()
        background = [vid for vid in departed if vid not in self.by_id]
        self.irrational.enrol(background)
        for vid in departed:
            trip = self.by_id.get(vid)
            if trip is not None:
                trip.phase = "approaching"
                trip.depart = now - config.step_length
                trip.wall_start = time.perf_counter()
        arrived = libsumo.simulation.getArrivedIDList()
        self.irrational.forget(arrived)
        if now > config.warmup:
            self.arrived_after_warmup += len(arrived)
        for vid in arrived:
            trip = self.by_id.get(vid)
            if trip is not None and trip.phase != "done":
                self._finish(trip, "success", now, remove=False)
        for collision in libsumo.simulation.getCollisions():
            pair = (collision.collider, collision.victim)
            egos = [self.by_id[v] for v in pair if v in self.by_id]
            if not egos:
                self.npc_collisions += 1
            for trip in egos:
                if trip.phase != "done":
                    collider = trip.ego_id == pair[0]
                    trip.collision_with = pair[1] if collider else pair[0]
                    trip.collision_kind = collision.type
                    trip.collision_role = "collider" if collider else "victim"
                    trip.collision_phase = trip.phase
                    self._finish(trip, "collision", now)
        for trip in self.trips:
            if trip.phase in ("approaching", "controlled", "released"):
                self._track(trip, now)

    def _track(self, trip: _Trip, now: float) -> None:
        config = self.config
        vehicle = libsumo.vehicle
        ego = trip.ego_id
        speed = vehicle.getSpeed(ego)
        lane = vehicle.getLaneID(ego)
        previous, trip.speed = trip.speed, speed
        trip.accel_sum += vehicle.getAcceleration(ego)
        trip.samples += 1
        trip.distance = vehicle.getDistance(ego)
        trip.time_loss = vehicle.getTimeLoss(ego)
        assert self.model is not None
        schema_lane = self.model.schema_lane.get(lane, -1)
        if trip.phase == "approaching" and self._control_starts(ego, lane, schema_lane):
            take_control(ego)
            trip.phase = "controlled"
        elif trip.phase == "controlled":
            trip.controlled_time += config.step_length
            if (
                lane == ACCELERATION_LANE
                and previous - speed > EMERGENCY_DECEL * config.step_length
            ):
                trip.collision_with, trip.collision_kind = "lane_end", "lane_end"
                trip.collision_role = "collider"
                trip.collision_phase = trip.phase
                self._finish(trip, "collision", now)
                return
            if schema_lane >= 0:
                release(ego)
                trip.phase = "released"
            elif speed < STILL_SPEED:
                trip.still_time += config.step_length
                trip.waiting_time += config.step_length
                if trip.still_time >= config.stuck_time - 1e-9:
                    self._finish(trip, "stuck", now)
                    return
            else:
                trip.still_time = 0.0
        if now - trip.depart >= config.trip_timeout - 1e-9:
            self._finish(trip, "timeout", now)

    def _control_starts(self, ego: str, lane: str, schema_lane: int) -> bool:
        if self.config.network == "merge":
            return lane == ACCELERATION_LANE
        if schema_lane >= 0:
            return False
        assert self.builder is not None
        route = libsumo.vehicle.getRoute(ego)
        index = libsumo.vehicle.getRouteIndex(ego)
        entry = self.builder.model.ring_entry.get(route[index]) if 0 <= index < len(route) else None
        if entry is None:
            return False
        distance = libsumo.vehicle.getDrivingDistance(ego, entry, 0.0)
        return NO_DISTANCE < distance <= self.config.control_distance

    def _finish(self, trip: _Trip, outcome: str, now: float, remove: bool = True) -> None:
        if remove and trip.ego_id in libsumo.vehicle.getIDList():
            libsumo.vehicle.remove(trip.ego_id)
        elif trip.phase in ("scheduled", "pending"):
            trip.depart = now
        trip.outcome = outcome
        trip.end = now
        trip.wall_end = time.perf_counter()
        trip.phase = "done"

    def _row(self, trip: _Trip) -> CosimTrip:
        config = self.config
        duration = max(trip.end - trip.depart, 0.0)
        samples = max(trip.samples, 1)
        wall = trip.wall_end - trip.wall_start if trip.wall_start else 0.0
        return CosimTrip(
            scenario="merge" if config.network == "merge" else "roundabout",
            method=config.method,
            episode=trip.index,
            seed=config.seed,
            outcome=trip.outcome or "timeout",
            duration=round(duration, 3),
            decisions=trip.decisions,
            mean_speed=trip.distance / duration if duration > 0 else 0.0,
            mean_accel=trip.accel_sum / samples,
            mean_headway=sum(trip.headways) / len(trip.headways) if trip.headways else None,
            steps=dict(sorted(trip.steps.items())),
            maneuvers=dict(sorted(trip.maneuvers.items())),
            fallbacks=trip.fallbacks,
            decision_ms=1000.0 * trip.decision_s / trip.decisions if trip.decisions else 0.0,
            wall_s=wall,
            network=config.network,
            demand=config.demand,
            ego_id=trip.ego_id,
            route=trip.route,
            depart=round(trip.depart, 3),
            time_loss=trip.time_loss,
            controlled_time=round(trip.controlled_time, 3),
            waiting_time=round(trip.waiting_time, 3),
            collision_with=trip.collision_with,
            collision_kind=trip.collision_kind,
            collision_role=trip.collision_role,
            collision_phase=trip.collision_phase,
        )


def config_dict(config: RunConfig) -> dict:
    """The run's settings as JSON-ready data."""
    return asdict(config)


def print_progress(line: str) -> None:
    """Progress on stderr (stdout stays for results)."""
    print(line, file=sys.stderr, flush=True)
