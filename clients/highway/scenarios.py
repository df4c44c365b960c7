"""The benchmark scenarios as highway-env subclasses, seeded by ``reset(seed=...)``.

Every scenario places its vehicles from documented ranges (the ``*_RANGE`` constants, repeated in
docs/results.md) with the env's seeded generator, so one seed gives one initial setup for every
method. Merge and roundabout IVs are :class:`RandomIV`; their accelerate / decelerate draws come
from a second generator derived from the same seed, drawn once per decision step for every IV,
so all methods face the same IV draws (common random numbers).

Episodes are advanced frame by frame through :meth:`ScenarioEnv.advance_frame` (road.act +
road.step), bypassing ``env.step``: no observation, reward or action-type overhead.
"""

from __future__ import annotations

import os
from typing import ClassVar

import numpy as np
from highway_env.envs.common.abstract import ConnectedLaneNeighboursMixin
from highway_env.envs.highway_env import HighwayEnv
from highway_env.envs.merge_env import MergeEnv
from highway_env.envs.roundabout_env import RoundaboutEnv
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.behavior import IDMVehicle

from qgdm_bench.highway.fast_vehicles import FastIDMVehicle
from qgdm_bench.highway.road import FastRoad, rebuilt
from qgdm_bench.highway.vehicles import (
    IV_MIN_SPEED,
    REGULAR_DRIVER_IDM,
    REGULAR_DRIVER_MOBIL,
    EgoVehicle,
    HighwayEgo,
    RandomIV,
    RegularDriver,
    RegularEgo,
)

SIMULATION_FREQUENCY = 10
"""Hz: default integration rate (highway-env's own default is 15)."""
POLICY_FREQUENCY = 2
"""Hz: default decision rate; SIMULATION_FREQUENCY must be an integer multiple of it."""

# --- merge geometry (highway-env MergeEnv road) -------------------------------------------
MERGE_ZONE_START = 230.0
"""m: x where the acceleration lane ("b", "c", 2) starts, beside the main road."""
MERGE_LANE_END = 309.0
"""m: x of the face of the obstacle that closes the acceleration lane (centre 310 m, 2 m long)."""
MERGE_SECTION_END = 370.0
"""m: x the merged ego must reach for success (MergeEnv's own end)."""
MERGE_MAIN_LANES = 2
MERGE_EGO_X_RANGE = (150.0, 190.0)
"""m: ego start x on the converging ramp ("k", "b", 0)."""
MERGE_EGO_SPEED_RANGE = (12.0, 18.0)
MERGE_IV_SPEED_RANGE = (12.0, 18.0)
MERGE_IV_OFFSET_RANGE = (-15.0, 15.0)
"""m: IV 1 starts where it would reach the merge zone start when the ego does, plus this."""
MERGE_IV_GAP_RANGE = (12.0, 25.0)
"""m: IV 2 (3 players) starts this far behind IV 1 on the same lane."""

# --- roundabout geometry (highway-env RoundaboutEnv road) ---------------------------------
RING_ORDER = ("se", "ex", "ee", "nx", "ne", "wx", "we", "sx")
"""Ring nodes in driving order; the ego enters at "se" from the south and leaves at "nx"."""
RING_LANE = 1
"""highway-env id of the outer ring lane (the right-most one, schema lane 0)."""
ROUNDABOUT_ENTRY_NODE = "se"
ROUNDABOUT_EXIT = ("nxs", "nxr")
ROUNDABOUT_EXIT_DISTANCE = 10.0
"""m: how far along the exit road the ego must get for success."""
ROUNDABOUT_EGO_LONG_RANGE = (85.0, 110.0)
"""m: ego start on the south approach ("ser", "ses", 0), 127.5 m long."""
ROUNDABOUT_EGO_SPEED_RANGE = (6.0, 10.0)
ROUNDABOUT_IV_SPEED_RANGE = (6.0, 10.0)
ROUNDABOUT_IV_OFFSET_RANGE = (-8.0, 8.0)
"""m: IV 1 starts (arc) where it would reach the ego's entry when the ego does, plus this."""
ROUNDABOUT_IV_GAP_RANGE = (10.0, 18.0)

# --- highway ---------------------------------------------------------------------------------
HIGHWAY_LANES = 4
HIGHWAY_VEHICLES = 18
HIGHWAY_SECTION = 800.0
"""m: the ego succeeds when it has driven this far from its start."""
HIGHWAY_EGO_X = 200.0
HIGHWAY_EGO_SPEED_RANGE = (20.0, 25.0)
HIGHWAY_EGO_CRUISE = 27.0
"""m/s: the ego's IDM desired speed."""
HIGHWAY_WINDOW = (-60.0, 180.0)
"""m: traffic is placed (and kept, by recycling) in this window around the ego."""
HIGHWAY_RESPAWN = (150.0, 200.0)
"""m: a vehicle that falls behind the window reappears this far ahead of the ego."""
HIGHWAY_AHEAD_LIMIT = 250.0
"""m: a vehicle farther ahead than this reappears at the back of the window."""
HIGHWAY_RESPAWN_BEHIND = (-60.0, -40.0)
HIGHWAY_TRAFFIC_SPEED_RANGE = (16.0, 24.0)
HIGHWAY_MIN_GAP = 20.0

# --- highway as the QGDM paper set it up (Sec. V-C; docs/results.md gives every choice) -----
PAPER_SECTION = 4000.0
"""m: about the paper's mean episode time (176-250 s) times its mean speeds (21-22 m/s)."""
PAPER_TIME_LIMIT = 300.0
PAPER_VEHICLES = 16
PAPER_EGO_SPEED_RANGE = (22.0, 26.0)
PAPER_EGO_CRUISE = 26.0
"""m/s: the ego's IDM desired speed."""
PAPER_TRAFFIC_SPEED_RANGE = (22.0, 26.0)
"""m/s: initial and desired speeds of the traffic."""
PAPER_WINDOW = (-80.0, 240.0)
PAPER_RESPAWN = (200.0, 240.0)
PAPER_AHEAD_LIMIT = 320.0
PAPER_RESPAWN_BEHIND = (-80.0, -60.0)


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(*bounds))


class ScenarioEnv:
    """What the runner needs from any scenario (mixed into each highway-env subclass)."""

    SCENARIO = ""
    TIME_LIMIT = 30.0
    EGO_CRUISE = 20.0
    """m/s: the ego's IDM desired speed once its maneuver is over."""
    SPEED_LIMIT = 20.0
    """m/s: the speed limit sent in ``road.speed_limit``; also the IVs' top speed."""
    WORLD_PARAMS: ClassVar[dict] = {}
    """World-state params every decision request of the scenario carries."""
    ROAD: ClassVar[type[Road]] = FastRoad
    """The Road the episodes run on (FastRoad: highway-env's results, less work per frame)."""

    ego: EgoVehicle
    ivs: list[RandomIV]
    iv_rng: np.random.Generator

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update(
            {
                "simulation_frequency": SIMULATION_FREQUENCY,
                "policy_frequency": POLICY_FREQUENCY,
                "interacting_vehicles": 1,
                "time_limit": cls.TIME_LIMIT,
            }
        )
        return config

    def _make_road(self) -> None:
        """highway-env's road of the scenario, as a ROAD."""
        super()._make_road()
        self.road = rebuilt(self.road, self.ROAD)

    def _start_episode(self, ego: EgoVehicle) -> None:
        """Register the ego and derive the IV generator from the (seeded) env generator."""
        self.iv_rng = np.random.default_rng(int(self.np_random.integers(2**63)))
        self.ivs = []
        self.ego = ego
        ego.target_speed = self.EGO_CRUISE
        self.road.vehicles.append(ego)
        self.vehicle = ego

    def _add_iv(self, vehicle: RandomIV) -> None:
        vehicle.qgdm_id = f"iv{len(self.ivs) + 1}"
        vehicle.speed_range = (IV_MIN_SPEED, self.SPEED_LIMIT)
        self.ivs.append(vehicle)
        self.road.vehicles.append(vehicle)

    def draw_iv_actions(self) -> list[int]:
        """Draw accelerate (+1) or decelerate (-1) for every IV, uniformly (a decision step)."""
        draws = [int(x) for x in self.iv_rng.choice((1, -1), size=len(self.ivs))]
        for vehicle, draw in zip(self.ivs, draws, strict=True):
            vehicle.command = draw
        return draws

    @property
    def frames_per_decision(self) -> int:
        """Simulation frames between two decisions (validated integer ratio)."""
        sim, policy = self.config["simulation_frequency"], self.config["policy_frequency"]
        if sim % policy:
            raise ValueError(
                f"simulation_frequency {sim} must be an integer multiple of"
                f" policy_frequency {policy}"
            )
        return sim // policy

    def advance_frame(self) -> None:
        """One simulation frame: every vehicle acts, then dynamics and collision checks."""
        dt = 1.0 / self.config["simulation_frequency"]
        self.road.act()
        self.road.step(dt)
        self.time += dt
        self.steps += 1

    def maneuver_done(self) -> bool:
        """True once the method's maneuver is over; the ego then drives IDM."""
        raise NotImplementedError

    def completed(self) -> bool:
        """True when the ego has reached the scenario's goal."""
        raise NotImplementedError

    def _is_terminated(self) -> bool:
        return bool(self.ego.crashed or self.completed())

    def _is_truncated(self) -> bool:
        return bool(self.time >= self.config["time_limit"])

    def _reward(self, action) -> float:
        return 0.0

    def _rewards(self, action) -> dict[str, float]:
        return {}


class MergeScenario(ScenarioEnv, ConnectedLaneNeighboursMixin, MergeEnv):
    """Ego on the on-ramp must merge left before the acceleration lane ends; IVs on lane 0."""

    SCENARIO = "merge"
    EGO_CRUISE = 20.0

    def _make_vehicles(self) -> None:
        rng = self.np_random
        ramp = self.road.network.get_lane(("k", "b", 0))
        ego_x = _uniform(rng, MERGE_EGO_X_RANGE)
        ego_long = ego_x - ramp.start[0]
        ego_speed = _uniform(rng, MERGE_EGO_SPEED_RANGE)
        ego = EgoVehicle(
            self.road, ramp.position(ego_long, 0.0), ramp.heading_at(ego_long), ego_speed
        )
        self._start_episode(ego)
        arrival = (MERGE_ZONE_START - ego_x) / ego_speed
        main_right = self.road.network.get_lane(("a", "b", MERGE_MAIN_LANES - 1))
        iv_x = None
        for _ in range(self.config["interacting_vehicles"]):
            speed = _uniform(rng, MERGE_IV_SPEED_RANGE)
            if iv_x is None:
                iv_x = MERGE_ZONE_START - speed * arrival + _uniform(rng, MERGE_IV_OFFSET_RANGE)
            else:
                iv_x -= _uniform(rng, MERGE_IV_GAP_RANGE)
            iv = RandomIV(self.road, main_right.position(iv_x, 0.0), 0.0, speed)
            self._add_iv(iv)

    def merged(self) -> bool:
        """The ego is on a main-road lane."""
        _from, _to, lane_id = self.ego.lane_index
        return (_from, _to) in (("b", "c"), ("c", "d")) and lane_id < MERGE_MAIN_LANES

    def maneuver_done(self) -> bool:
        return self.merged()

    def completed(self) -> bool:
        return self.merged() and self.ego.position[0] >= MERGE_SECTION_END


def _ring_lane_sequence(start_node: str) -> list[tuple[str, str]]:
    """The ring's edges in driving order starting at ``start_node``."""
    k = RING_ORDER.index(start_node)
    nodes = RING_ORDER[k:] + RING_ORDER[:k]
    return [(nodes[i], nodes[(i + 1) % len(nodes)]) for i in range(len(nodes))]


class RoundaboutScenario(ScenarioEnv, ConnectedLaneNeighboursMixin, RoundaboutEnv):
    """Ego approaches the south entry, must enter, cross and leave north; IVs circulate."""

    SCENARIO = "roundabout"
    EGO_CRUISE = 10.0
    SPEED_LIMIT = 12.0

    def _make_vehicles(self) -> None:
        rng = self.np_random
        net = self.road.network
        approach = net.get_lane(("ser", "ses", 0))
        ego_long = _uniform(rng, ROUNDABOUT_EGO_LONG_RANGE)
        ego_speed = _uniform(rng, ROUNDABOUT_EGO_SPEED_RANGE)
        ego = EgoVehicle(
            self.road, approach.position(ego_long, 0.0), approach.heading_at(ego_long), ego_speed
        )
        ego.plan_route_to(ROUNDABOUT_EXIT[1])
        self._start_episode(ego)
        to_entry = approach.length - ego_long + net.get_lane(("ses", "se", 0)).length
        arrival = to_entry / ego_speed
        upstream = None
        for _ in range(self.config["interacting_vehicles"]):
            speed = _uniform(rng, ROUNDABOUT_IV_SPEED_RANGE)
            if upstream is None:
                upstream = speed * arrival + _uniform(rng, ROUNDABOUT_IV_OFFSET_RANGE)
            else:
                upstream += _uniform(rng, ROUNDABOUT_IV_GAP_RANGE)
            lane_index, longitudinal = self._ring_position_upstream(upstream)
            iv = RandomIV.make_on_lane(self.road, lane_index, longitudinal, speed)
            iv.plan_route_to("wxs")
            self._add_iv(iv)

    def _ring_position_upstream(self, distance: float) -> tuple[tuple[str, str, int], float]:
        """The outer-ring lane and longitudinal ``distance`` m upstream of the ego's entry."""
        net = self.road.network
        remaining = max(distance, 0.0)
        for _from, _to in reversed(_ring_lane_sequence(ROUNDABOUT_ENTRY_NODE)):
            lane = net.get_lane((_from, _to, RING_LANE))
            if remaining <= lane.length:
                return (_from, _to, RING_LANE), lane.length - remaining
            remaining -= lane.length
        raise ValueError(f"{distance} m is more than one ring upstream")

    def entered(self) -> bool:
        """The ego is on the ring (or past it)."""
        return self.ego.lane_index[0] not in ("ser", "ses")

    def maneuver_done(self) -> bool:
        return self.entered()

    def completed(self) -> bool:
        _from, _to, _ = self.ego.lane_index
        if (_from, _to) != ROUNDABOUT_EXIT:
            return False
        return self.ego.lane.local_coordinates(self.ego.position)[0] >= ROUNDABOUT_EXIT_DISTANCE


class HighwayScenario(ScenarioEnv, ConnectedLaneNeighboursMixin, HighwayEnv):
    """Four lanes of IDM + MOBIL traffic kept in a window around the ego."""

    SCENARIO = "highway"
    TIME_LIMIT = 80.0
    SPEED_LIMIT = 30.0
    EGO_CRUISE = HIGHWAY_EGO_CRUISE
    SECTION = HIGHWAY_SECTION
    VEHICLES = HIGHWAY_VEHICLES
    EGO_SPEED_RANGE = HIGHWAY_EGO_SPEED_RANGE
    TRAFFIC_SPEED_RANGE = HIGHWAY_TRAFFIC_SPEED_RANGE
    WINDOW = HIGHWAY_WINDOW
    RESPAWN = HIGHWAY_RESPAWN
    AHEAD_LIMIT = HIGHWAY_AHEAD_LIMIT
    RESPAWN_BEHIND = HIGHWAY_RESPAWN_BEHIND
    EGO_CLASS: type[EgoVehicle] = HighwayEgo
    TRAFFIC_CLASS: type[IDMVehicle] = FastIDMVehicle
    """highway-env's IDMVehicle, exact with less overhead per frame (fast_vehicles)."""
    VARIED_TRAFFIC = True
    """Traffic vehicles draw their IDM exponent (highway-env's ``randomize_behavior``)."""

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"lanes_count": HIGHWAY_LANES, "vehicles_count": cls.VEHICLES})
        return config

    def _create_road(self) -> None:
        self.road = self.ROAD(
            network=RoadNetwork.straight_road_network(
                self.config["lanes_count"],
                length=HIGHWAY_EGO_X + self.SECTION + 2000.0,
                speed_limit=30,
            ),
            np_random=self.np_random,
            neighbour_vehicles_connected_lanes=True,
        )

    def _create_vehicles(self) -> None:
        rng = self.np_random
        lanes = self.config["lanes_count"]
        ego_lane = int(rng.integers(lanes))
        lane = self.road.network.get_lane(("0", "1", ego_lane))
        ego = self.EGO_CLASS(
            self.road,
            lane.position(HIGHWAY_EGO_X, 0.0),
            0.0,
            _uniform(rng, self.EGO_SPEED_RANGE),
        )
        ego.longitudinal = "idm"
        self._start_episode(ego)
        self.start_x = HIGHWAY_EGO_X
        for k in range(self.config["vehicles_count"]):
            placed = self._place_traffic(self.WINDOW)
            if placed is not None:
                placed.qgdm_id = f"v{k + 1}"
                self.road.vehicles.append(placed)

    def _free(self, lane_id: int, x: float) -> bool:
        return all(
            v.lane_index[2] != lane_id or abs(v.position[0] - x) > HIGHWAY_MIN_GAP
            for v in self.road.vehicles
        )

    def _place_traffic(self, window: tuple[float, float]) -> IDMVehicle | None:
        """A new traffic vehicle at a free random spot of ``window`` (ten tries)."""
        rng = self.np_random
        for _ in range(10):
            lane_id = int(rng.integers(self.config["lanes_count"]))
            x = self.ego.position[0] + _uniform(rng, window)
            if self._free(lane_id, x):
                lane = self.road.network.get_lane(("0", "1", lane_id))
                speed = _uniform(rng, self.TRAFFIC_SPEED_RANGE)
                vehicle = self.TRAFFIC_CLASS(self.road, lane.position(x, 0.0), 0.0, speed)
                if self.VARIED_TRAFFIC:
                    vehicle.randomize_behavior()
                return vehicle
        return None

    def advance_frame(self) -> None:
        """A frame, then recycle traffic that left the window to its other end."""
        super().advance_frame()
        x = self.ego.position[0]
        rear, front = x + self.WINDOW[0], x + self.AHEAD_LIMIT
        for k, vehicle in enumerate(self.road.vehicles):
            if vehicle is self.ego or vehicle.crashed or rear <= vehicle.position[0] <= front:
                continue
            behind = vehicle.position[0] < rear
            fresh = self._place_traffic(self.RESPAWN if behind else self.RESPAWN_BEHIND)
            if fresh is not None:
                fresh.qgdm_id = vehicle.qgdm_id
                self.road.vehicles[k] = fresh

    def maneuver_done(self) -> bool:
        return False

    def completed(self) -> bool:
        return self.ego.position[0] - self.start_x >= self.SECTION


class HighwayPaperScenario(HighwayScenario):
    """The QGDM paper's highway (Sec. V-C): regular drivers all round, about 4 km per episode.

    Traffic is IDM + MOBIL with the regular driver's parameters, the ego's IDM too, and the
    world model is told the same (``WORLD_PARAMS``), so its prediction of the ego and its
    idm-mobil baseline drive as the traffic does.
    """

    TIME_LIMIT = PAPER_TIME_LIMIT
    EGO_CRUISE = PAPER_EGO_CRUISE
    SECTION = PAPER_SECTION
    VEHICLES = PAPER_VEHICLES
    EGO_SPEED_RANGE = PAPER_EGO_SPEED_RANGE
    TRAFFIC_SPEED_RANGE = PAPER_TRAFFIC_SPEED_RANGE
    WINDOW = PAPER_WINDOW
    RESPAWN = PAPER_RESPAWN
    AHEAD_LIMIT = PAPER_AHEAD_LIMIT
    RESPAWN_BEHIND = PAPER_RESPAWN_BEHIND
    EGO_CLASS = RegularEgo
    TRAFFIC_CLASS = RegularDriver
    VARIED_TRAFFIC = False
    WORLD_PARAMS: ClassVar[dict] = {
        "idm": {**REGULAR_DRIVER_IDM, "v0": PAPER_EGO_CRUISE},
        **REGULAR_DRIVER_MOBIL,
    }


SCENARIOS: dict[str, tuple[type[ScenarioEnv], int]] = {
    "merge-2p": (MergeScenario, 1),
    "merge-3p": (MergeScenario, 2),
    "roundabout-2p": (RoundaboutScenario, 1),
    "roundabout-3p": (RoundaboutScenario, 2),
    "highway": (HighwayScenario, 0),
    "highway-paper": (HighwayPaperScenario, 0),
}
"""Benchmark scenario name -> (env class, number of interacting vehicles)."""


def make_scenario(
    name: str, config: dict | None = None, render_mode: str | None = None
) -> ScenarioEnv:
    """Build the env of a benchmark scenario (reset it with a seed before use)."""
    if name not in SCENARIOS:
        raise ValueError(f"unknown scenario {name!r}; choose from {', '.join(SCENARIOS)}")
    cls, ivs = SCENARIOS[name]
    if render_mode == "rgb_array":  # SDL's offscreen video: no probing for a display (and noise)
        os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
    return cls(config={"interacting_vehicles": ivs, **(config or {})}, render_mode=render_mode)
