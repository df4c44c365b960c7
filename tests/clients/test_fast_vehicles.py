"""The highway scenarios' fast vehicles and lanes against highway-env's own classes, on real
highway-env: the same numbers bit for bit, frame by frame, and the same episode rows."""

import itertools
import math

import msgspec
import numpy as np
import pytest
from highway_env.road.lane import StraightLane
from highway_env.road.road import Road
from highway_env.vehicle.behavior import IDMVehicle

from qgdm_bench.highway.episode import run_episode
from qgdm_bench.highway.fast_vehicles import FastControl, FastIDMVehicle, clip
from qgdm_bench.highway.road import FastRoad, XAxisLane, closest_lane_index
from qgdm_bench.highway.scenarios import make_scenario
from qgdm_bench.highway.vehicles import (
    EgoVehicle,
    HighwayEgo,
    RegularDriver,
    RegularDriverProfile,
    RegularEgo,
)
from qgdm_service.service.client import InProcessClient

TIMING = {"wall_s", "decision_ms", "decision_p50_ms", "decision_p99_ms"}
"""Row columns that measure this machine, not the episode."""


class HighwayEnvRegularDriver(RegularDriverProfile, IDMVehicle):
    """The paper's traffic on highway-env's own IDMVehicle."""


class HighwayEnvRegularEgo(RegularDriverProfile, EgoVehicle):
    """The paper's ego on highway-env's own controller and IDM."""


HIGHWAY_ENV_CLASSES = {
    "highway": (EgoVehicle, IDMVehicle),
    "highway-paper": (HighwayEnvRegularEgo, HighwayEnvRegularDriver),
}
"""Scenario -> (ego class, traffic class) of highway-env's own code."""


def _bits(x) -> tuple:
    """A number as its type and exact bits (NaN payloads aside)."""
    return (type(x).__name__, "nan" if x != x else float(x).hex())


SPECIALS = [0.0, -0.0, 1e-300, -1e-300, 0.5, -0.5, 1.0, -1.0, math.pi / 3, -math.pi / 3]
SPECIALS += [math.pi / 4, -math.pi / 4, 6.0, -6.0, 30.0, 31.0, math.inf, -math.inf, math.nan]


def test_clip_is_numpys_clip_bit_for_bit():
    rng = np.random.default_rng(0)
    values = SPECIALS + list(rng.normal(0.0, 3.0, 2000)) + list(rng.normal(0.0, 1e-3, 500))
    bounds = [(-1.0, 1.0), (-1, 1), (-math.pi / 4, math.pi / 4), (-6.0, 6.0), (0, 30), (0, 20)]
    bounds += [(-math.pi / 3, math.pi / 3), (-0.0, 0.0), (0.0, 0.0)]
    checked = 0
    for x, (low, high) in itertools.product(values, bounds):
        for number in (float(x), np.float64(x)):
            want, got = np.clip(number, low, high), clip(number, low, high)
            assert _bits(float(got)) == _bits(float(want)), (number, low, high)
            checked += 1
    assert checked > 40_000


def _highway_lanes() -> list[StraightLane]:
    env = make_scenario("highway")
    env.reset(seed=0)
    lanes = [lane for lanes in env.road.network.graph["0"].values() for lane in lanes]
    assert lanes and all(type(lane) is XAxisLane for lane in lanes)
    return lanes


def _as_highway_env_lane(lane: XAxisLane) -> StraightLane:
    return StraightLane(lane.start, lane.end, lane.width, lane.line_types, lane.forbidden)


def test_x_axis_lanes_compute_highway_envs_numbers():
    rng = np.random.default_rng(1)
    edges = [0.0, -0.0, 4.0, -4.0, 1e-320, -1e-320, math.inf, math.nan]
    checked = 0
    for lane in _highway_lanes():
        plain = _as_highway_env_lane(lane)
        start_x, start_y = lane.start.tolist()
        points = [(start_x + dx, start_y + dy) for dx in edges for dy in edges]
        points += [(-0.0, -0.0), (start_x, -0.0)]
        points += list(zip(rng.uniform(-10, 3000, 3000), rng.normal(start_y, 3, 3000), strict=True))
        for point in points:
            position = np.array(point, dtype=float)
            with np.errstate(invalid="ignore"):  # inf * 0 in highway-env's dot: NaN, as here
                got, want = lane.local_coordinates(position), plain.local_coordinates(position)
            assert [_bits(v) for v in got] == [_bits(v) for v in want], point
            if not all(map(math.isfinite, point)):
                continue
            assert lane.on_lane(position, margin=1) == plain.on_lane(position, margin=1)
            assert lane.on_lane(position) == plain.on_lane(position)
            for heading in (0.0, -0.0, 0.3, -2.9, np.float64(3.5)):
                got = lane.distance_with_heading(position, heading)
                assert _bits(float(got)) == _bits(
                    float(plain.distance_with_heading(position, heading))
                )
            checked += 1
    assert checked > 10_000


@pytest.mark.parametrize("name", ["highway", "merge-2p", "roundabout-2p"])
def test_closest_lane_is_highway_envs(name):
    env = make_scenario(name)
    env.reset(seed=0)
    network = env.road.network
    rng = np.random.default_rng(2)
    lanes = [lane for to_dict in network.graph.values() for ls in to_dict.values() for lane in ls]
    points = [lane.position(s, lat) for lane in lanes for s in (0.0, 7.5) for lat in (0.0, 2.0)]
    points += [np.array(p) for p in rng.uniform(-150, 900, (600, 2))]
    points += [np.array([np.nan, 0.0])]
    for position, heading in itertools.product(points, (None, 0.0, 1.2, np.float64(-3.0))):
        with np.errstate(invalid="ignore"):
            want = network.get_closest_lane_index(position, heading)
            assert closest_lane_index(network, position, heading) == want


def _frame_states(env) -> list:
    """Every vehicle's state, exactly, in road order."""
    return [
        (
            getattr(v, "qgdm_id", None),
            v.position.tobytes(),
            _bits(v.heading),
            _bits(v.speed),
            v.lane_index,
            v.target_lane_index,
            v.crashed,
            _bits(v.action["steering"]),
            _bits(v.action["acceleration"]),
            _bits(v.timer),
        )
        for v in env.road.vehicles
    ]


def _play(name: str, method: str, seed: int, highway_env: bool, time_limit: float | None):
    """The row and the per-frame states of one episode, on the scenario's classes or on
    highway-env's own (Road, IDMVehicle, the ego's highway-env controller)."""
    env = make_scenario(name, {"time_limit": time_limit} if time_limit else None)
    if highway_env:
        env.ROAD = Road
        env.EGO_CLASS, env.TRAFFIC_CLASS = HIGHWAY_ENV_CLASSES[name]
    frames = []
    advance = env.advance_frame

    def advance_and_record() -> None:
        advance()
        frames.append(_frame_states(env))

    env.advance_frame = advance_and_record
    record = run_episode(env, InProcessClient().decide, name, method, seed, seed)
    ego_class, traffic_class = HIGHWAY_ENV_CLASSES[name]
    traffic = {type(v) for v in env.road.vehicles if v is not env.ego}
    if highway_env:
        assert type(env.road) is Road and type(env.ego) is ego_class
        assert traffic == {traffic_class} and not isinstance(env.ego, FastControl)
    else:
        assert type(env.road) is FastRoad
        assert isinstance(env.ego, HighwayEgo)
        assert all(issubclass(kind, FastIDMVehicle) for kind in traffic)
    row = {k: v for k, v in msgspec.structs.asdict(record).items() if k not in TIMING}
    return row, frames


@pytest.mark.parametrize(
    ("name", "method", "seed", "time_limit"),
    [
        ("highway", "idm-mobil", 0, None),
        ("highway", "qgdm-g", 1, None),
        ("highway", "mobil", 2, 40.0),
        ("highway-paper", "idm-mobil", 0, 45.0),
        ("highway-paper", "qgdm-g", 3, 45.0),
    ],
)
def test_every_frame_is_highway_envs(name, method, seed, time_limit):
    row, frames = _play(name, method, seed, highway_env=False, time_limit=time_limit)
    want_row, want_frames = _play(name, method, seed, highway_env=True, time_limit=time_limit)
    assert len(frames) > 300 and sum(len(f) for f in frames) > 300 * 12
    for got, want in zip(frames, want_frames, strict=True):
        assert got == want
    assert row == want_row


def test_highway_traffic_is_fast():
    for name, traffic in (("highway", FastIDMVehicle), ("highway-paper", RegularDriver)):
        env = make_scenario(name)
        env.reset(seed=0)
        others = [v for v in env.road.vehicles if v is not env.ego]
        assert others and all(type(v) is traffic for v in others)
        assert isinstance(env.ego, HighwayEgo)
    assert issubclass(RegularEgo, HighwayEgo) and issubclass(RegularDriver, FastIDMVehicle)
