"""FastRoad against highway-env's own Road, on real highway-env: same neighbours, same collision
checks, same episode rows."""

import msgspec
import numpy as np
import pytest
from highway_env.road.road import Road

from qgdm_bench.highway.episode import run_episode
from qgdm_bench.highway.road import PAIR_MARGIN, FastRoad
from qgdm_bench.highway.scenarios import SCENARIOS, make_scenario
from qgdm_service.service.client import InProcessClient

TIMING = {"wall_s", "decision_ms", "decision_p50_ms", "decision_p99_ms"}
"""Row columns that measure this machine, not the episode."""


class AlwaysFastRoad(FastRoad):
    """FastRoad's own code on every road, however few its vehicles (merge, roundabout)."""

    MIN_VEHICLES = 0


def _states(name: str, seed: int, frames: int, every: int):
    """The env of scenario ``name`` (on AlwaysFastRoad) every ``every`` frames of an episode
    driven without decisions (the ego holds its speed and lane)."""
    env = make_scenario(name)
    env.ROAD = AlwaysFastRoad
    env.reset(seed=seed)
    for frame in range(frames):
        if frame % every == 0:
            yield env
        env.advance_frame()


def _lane_indexes(road: Road, vehicle) -> set:
    lanes = {None, vehicle.lane_index, vehicle.target_lane_index}
    lanes.update(road.network.side_lanes(vehicle.lane_index))
    return lanes


def _pre_check_passes(vehicle, other, dt: float) -> bool:
    """highway-env's spherical pre-check (RoadObject._is_colliding) lets the pair through."""
    distance = np.linalg.norm(other.position - vehicle.position)
    return bool(distance <= (vehicle.diagonal + other.diagonal) / 2 + vehicle.speed * dt)


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_scenarios_run_on_fast_road(name):
    env = make_scenario(name)
    env.reset(seed=0)
    assert type(env.road) is FastRoad
    assert all(v.road is env.road for v in (*env.road.vehicles, *env.road.objects))


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_neighbours_are_highway_envs_on_real_states(name):
    queries = 0
    for seed in range(2):
        for env in _states(name, seed, frames=120, every=6):
            road = env.road
            expected = {
                (id(v), lane): Road.neighbour_vehicles(road, v, lane)
                for v in road.vehicles
                for lane in _lane_indexes(road, v)
            }
            with road.frame():
                for v in road.vehicles:
                    for lane in _lane_indexes(road, v):
                        front, rear = road.neighbour_vehicles(v, lane)
                        want_front, want_rear = expected[id(v), lane]
                        assert front is want_front and rear is want_rear
                        queries += 1
    assert queries > 200


@pytest.mark.parametrize("name", ["highway", "highway-paper", "merge-3p", "roundabout-3p"])
def test_collision_candidates_hold_every_pair_highway_env_checks(name):
    dt = 0.1
    checked = 0
    for seed in range(2):
        for env in _states(name, seed, frames=120, every=3):
            vehicles = env.road.vehicles
            near = env.road.collision_candidates(dt)
            for i, vehicle in enumerate(vehicles):
                for j in range(i + 1, len(vehicles)):
                    if _pre_check_passes(vehicle, vehicles[j], dt):
                        assert j in near[i]
                        checked += 1
                assert all(j > i for j in near[i])
    assert checked > 0


def test_collision_candidates_at_the_pre_check_bound():
    env = make_scenario("highway")
    env.ROAD = AlwaysFastRoad
    env.reset(seed=1)
    dt = 0.1
    first, second = env.road.vehicles[:2]
    bound = (first.diagonal + second.diagonal) / 2 + first.speed * dt
    cases = [  # (gap, highway-env checks the pair, FastRoad keeps it)
        (bound - 0.01, True, True),
        (bound + PAIR_MARGIN / 2, False, True),  # within the margin: kept, checked in vain
        (bound + 2 * PAIR_MARGIN, False, False),
    ]
    for gap, checked, kept in cases:
        second.position = first.position + np.array([gap, 0.0])
        assert _pre_check_passes(first, second, dt) == checked
        assert (1 in env.road.collision_candidates(dt)[0]) == kept


def _rows(name: str, road: type[Road], methods: list[str], episodes: range) -> list[dict]:
    env = make_scenario(name)
    env.ROAD = road
    client = InProcessClient()
    rows = []
    for method in methods:
        for episode in episodes:
            record = run_episode(env, client.decide, name, method, episode, episode)
            assert type(env.road) is road
            rows.append(
                {k: v for k, v in msgspec.structs.asdict(record).items() if k not in TIMING}
            )
    return rows


@pytest.mark.parametrize(
    ("name", "methods", "episodes"),
    [
        ("highway", ["qgdm-g"], range(2)),
        ("highway-paper", ["idm-mobil"], range(1)),
        ("merge-2p", ["qgdm-g", "cor-mp"], range(6)),
        ("merge-3p", ["qgdm-g", "mobil"], range(6)),
        ("roundabout-2p", ["qgdm-g", "idm"], range(6)),
        ("roundabout-3p", ["qgdm-g", "cg-ms"], range(6)),
    ],
)
def test_episode_rows_are_highway_envs(name, methods, episodes):
    fast = FastRoad if name.startswith("highway") else AlwaysFastRoad
    assert _rows(name, fast, methods, episodes) == _rows(name, Road, methods, episodes)
