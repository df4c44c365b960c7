"""Lane changes as the front end executes them: the declared lateral profile, vehicles beside."""

from __future__ import annotations

import pytest
from builders import game, world

from qgdm_service.world.decide import decide
from qgdm_service.world.errors import WorldError
from qgdm_service.world.games.registry import build_game
from qgdm_service.world.params import parse_params
from qgdm_service.world.payoffs import payoff_array
from qgdm_service.world.schema import Vehicle

FAST = [[0.0, 0.0], [0.2, 0.22], [0.5, 0.56], [1.0, 0.86], [1.5, 0.96], [2.0, 1.0]]
"""Roughly highway-env's controller: half the lane after 0.45 s."""
LANE_LEFT = 0  # the highway ego's action index (then lane_right, idle)


def highway(other: Vehicle, params: dict | None = None):
    """A 3-lane highway, the ego in the middle lane at 20 m/s, and ``other``."""
    ego = Vehicle("ego", lane=1, s=100.0, speed=20.0)
    return world("highway", [ego, other], params, lane_count=3)


def ego_payoffs(state):
    params = parse_params(state.params)
    game = build_game(state, params)
    assert game.players == ("ego", "v1")
    return payoff_array(game, params)[0]


def ego_maneuvers(state) -> list[str]:
    return [a.maneuver for a in game(state).actions[0]]


@pytest.mark.parametrize("profile", [None, FAST])
def test_a_lane_change_into_a_vehicle_beside_is_not_offered(profile):
    params = {} if profile is None else {"lane_change_profile": profile}
    # Its centre 2.7 m ahead and faster: with a 2 s linear move the footprints would meet only
    # after 1 s, when it has pulled clear; highway-env's controller touches it within 0.3 s.
    beside = highway(Vehicle("v1", lane=2, s=102.7, speed=23.0), params)
    assert ego_maneuvers(beside) == ["lane_right", "idle"]
    # 12 m behind, 8 m/s faster: it comes beside the ego within the lane change.
    closing = highway(Vehicle("v1", lane=2, s=88.0, speed=28.0), params)
    assert ego_maneuvers(closing) == ["lane_right", "idle"]
    # 40 m behind, 3 m/s faster: not beside during the lane change, offered and not a collision.
    behind = highway(Vehicle("v1", lane=2, s=60.0, speed=23.0), params)
    assert ego_maneuvers(behind) == ["lane_left", "lane_right", "idle"]
    assert (ego_payoffs(behind)[LANE_LEFT] > 0.0).all()


def test_a_vehicle_of_the_lane_beyond_that_moves_into_the_target_lane_blocks_it():
    # Four lanes, the ego in lane 1, a car beside it in lane 3. Its MOBIL still sees the ego in
    # lane 1, so it may move into lane 2 in the same instant: when it heads there already, or
    # when MOBIL moves it (a slow leader ahead of it in lane 3). Otherwise lane 2 stays open.
    ego = Vehicle("ego", lane=1, s=100.0, speed=20.0)

    def lanes_left(*others: Vehicle) -> list[str]:
        return ego_maneuvers(world("highway", [ego, *others], lane_count=4))

    open_road = ["lane_left", "lane_right", "idle"]
    assert lanes_left(Vehicle("v1", lane=3, s=103.0, speed=20.0)) == open_road
    assert lanes_left(Vehicle("v1", lane=3, s=103.0, speed=20.0, heading=-0.05)) == [
        "lane_right",
        "idle",
    ]
    slow = Vehicle("v2", lane=3, s=125.0, speed=12.0)
    assert lanes_left(Vehicle("v1", lane=3, s=103.0, speed=20.0), slow) == ["lane_right", "idle"]
    # Heading away from lane 2, or 60 m ahead: no conflict.
    assert lanes_left(Vehicle("v1", lane=3, s=103.0, speed=20.0, heading=0.05)) == open_road
    assert lanes_left(Vehicle("v1", lane=3, s=160.0, speed=20.0, heading=-0.05)) == open_road


def test_a_braking_lane_changer_is_beside_the_car_it_cuts_in_front_of():
    # 5.2 m behind in the target lane (0.2 m bumper to bumper), a little slower: at constant
    # speeds it falls back, but the ego's lane change starts braking hard for its own leader.
    ego = Vehicle("ego", lane=1, s=200.0, speed=21.5)
    leader = Vehicle("v2", lane=1, s=214.0, speed=12.0)
    cut = world("highway", [ego, Vehicle("v1", lane=2, s=194.8, speed=20.8), leader], lane_count=3)
    assert "lane_left" not in ego_maneuvers(cut)
    free = world("highway", [ego, Vehicle("v1", lane=2, s=194.8, speed=20.8)], lane_count=3)
    assert "lane_left" in ego_maneuvers(free)


@pytest.mark.parametrize("method", ["qgdm-g", "qgdm-u", "cg-ms", "cg-epd", "cg-ne", "cor-mp"])
def test_with_no_safe_action_the_ego_keeps_its_lane_rather_than_cut_into_a_neighbour(method):
    # A spawn of the highway campaign (seed 149): a slow leader 19 m ahead, a follower 21 m
    # behind, a car beside in each neighbouring lane. Braking behind the leader is predicted
    # to be hit by the follower, so every action scored 0 and the first one, Change-lane-left
    # into the car beside, won the tie; it crashed 0.4 s later.
    vehicles = [
        Vehicle("ego", lane=1, s=200.0, speed=21.3),
        Vehicle("v1", lane=1, s=224.2, speed=17.7),
        Vehicle("v2", lane=1, s=174.3, speed=18.4),
        Vehicle("v3", lane=2, s=204.0, speed=19.6),
        Vehicle("v4", lane=0, s=197.0, speed=21.0),
    ]
    state = world("highway", vehicles, {"lane_change_profile": FAST}, method, lane_count=3)
    assert ego_maneuvers(state) == ["idle"]
    assert decide(state).maneuver == "idle"


def test_the_lane_change_follows_the_declared_profile():
    # A vehicle falling back behind the ego in the target lane: the sooner the ego is over,
    # the smaller the gap it is judged on.
    other = Vehicle("v1", lane=2, s=88.0, speed=16.0)
    default = ego_payoffs(highway(other))
    linear = ego_payoffs(highway(other, {"lane_change_profile": [[0.0, 0.0], [2.0, 1.0]]}))
    fast = ego_payoffs(highway(other, {"lane_change_profile": FAST}))
    assert linear == pytest.approx(default, abs=1e-12)  # 2 s at a constant rate, either way
    assert (fast[LANE_LEFT] < default[LANE_LEFT]).all()
    assert fast[2] == pytest.approx(default[2], abs=1e-12)  # idle moves no one sideways


@pytest.mark.parametrize(
    "profile, path",
    [
        ([[0.0, 0.0]], "$.params.lane_change_profile"),
        ([[0.0, 0.0], [1.0, 0.5]], "$.params.lane_change_profile"),  # never ends the move
        ([[0.1, 0.0], [1.0, 1.0]], "$.params.lane_change_profile"),  # starts late
        ([[0.0, 0.0], [1.0, 0.7], [0.5, 1.0]], "$.params.lane_change_profile"),  # back in time
        ([[0.0, 0.0], [1.0, 0.7], [1.5, 0.6], [2.0, 1.0]], "$.params.lane_change_profile"),
        ([[0.0, 0.0], [1.0, 2.0]], "$.params.lane_change_profile[1][1]"),
        ([[0.0, 0.0], [11.0, 1.0]], "$.params.lane_change_profile[1][0]"),
        ([[0.0, 0.0], [1.0, "a"]], "$.params.lane_change_profile[1][1]"),
    ],
)
def test_a_bad_profile_is_an_invalid_value_at_its_path(profile, path):
    with pytest.raises(WorldError) as raised:
        parse_params({"lane_change_profile": profile})
    assert (raised.value.code, raised.value.path) == ("invalid_value", path)
