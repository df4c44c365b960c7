"""Scenario game builders (games/): who plays, with which (feasible) actions, in which frame."""

from __future__ import annotations

import pytest
from builders import game, world

from qgdm_service.world.games.merge import RAMP_END_ID
from qgdm_service.world.models.idm import idm_accel, resolved_idm
from qgdm_service.world.params import Params
from qgdm_service.world.schema import Vehicle, WorldState


def test_merge_players_are_the_lane_0_vehicles_nearest_the_ego():
    state = world(
        "merge",
        [
            Vehicle("ego", -1, 100.0, 15.0),
            Vehicle("far", 0, 300.0, 15.0),
            Vehicle("behind", 0, 85.0, 15.0),
            Vehicle("ahead", 0, 108.0, 15.0),
            Vehicle("ramp", -1, 70.0, 15.0),
            Vehicle("left", 1, 100.0, 15.0),
        ],
    )
    g = game(state)
    assert g.players == ("ego", "ahead", "behind")
    assert g.labels == (("Merge", "Decelerate"),) + (("Accelerate", "Decelerate"),) * 2
    assert g.frame.ids[-1] == RAMP_END_ID
    assert "far" not in g.frame.ids  # beyond the safety reach
    assert {"ramp", "left"} <= set(g.frame.ids)  # non-players still count for safety


def test_merge_relevance_window_uses_the_predicted_closest_distance():
    fast = Vehicle("fast", 0, 40.0, 35.0)  # 60 m behind, closes 20 m/s: level within 3 s
    slow = Vehicle("slow", 0, 40.0, 15.0)
    assert game(world("merge", [Vehicle("ego", -1, 100.0, 15.0), fast])).players == ("ego", "fast")
    assert game(world("merge", [Vehicle("ego", -1, 100.0, 15.0), slow])).players == ("ego",)


@pytest.mark.parametrize("count", [0, 1, 2, 3])
def test_the_number_of_ivs_is_configurable(count):
    vehicles = [Vehicle("ego", -1, 100.0, 15.0)] + [
        Vehicle(f"iv{i}", 0, 90.0 + 7.0 * i, 15.0) for i in range(4)
    ]
    g = game(world("merge", vehicles, {"players": count}))
    assert len(g.players) == 1 + count
    assert g.shape == (2,) + (2,) * count


def test_no_interacting_vehicle_gives_a_one_player_game():
    g = game(world("merge", [Vehicle("ego", -1, 100.0, 15.0), Vehicle("a", 0, 400.0, 15.0)]))
    assert g.players == ("ego",) and g.shape == (2,)


def test_merge_is_removed_once_the_acceleration_lane_has_ended():
    g = game(world("merge", [Vehicle("ego", -1, 100.0, 5.0)], merge_end_distance=0.0))
    assert g.labels == (("Decelerate",),)


def test_after_the_merge_the_ego_plays_accelerate_decelerate_on_its_lane():
    state = world("merge", [Vehicle("ego", 0, 100.0, 15.0), Vehicle("a", 0, 90.0, 15.0)])
    g = game(state)
    assert g.players == ("ego", "a")
    assert g.labels[0] == ("Accelerate", "Decelerate")
    assert RAMP_END_ID not in g.frame.ids


def roundabout(vehicles: list[Vehicle], params: dict | None = None) -> WorldState:
    return world("roundabout", vehicles, params, speed_limit=15.0)


def test_roundabout_players_are_circulating_vehicles_by_time_to_the_entry():
    state = roundabout(
        [
            Vehicle("ego", -1, 0.0, 5.0, conflict_distance=8.0),
            Vehicle("slow", 0, 0.0, 2.0, conflict_distance=10.0),  # 5 s away
            Vehicle("quick", 0, 0.0, 10.0, conflict_distance=20.0),  # 2 s away
            Vehicle("none", 0, 0.0, 10.0),  # approaches no conflict point
            Vehicle("queue", -1, 0.0, 5.0, conflict_distance=1.0),  # ahead on the approach
            Vehicle("remote", 1, 0.0, 10.0, conflict_distance=90.0),  # outside the window
        ]
    )
    g = game(state)
    assert g.players == ("ego", "quick", "slow")
    assert g.labels == (("Accelerate", "Decelerate"),) * 3
    assert "none" not in g.frame.ids and "queue" in g.frame.ids
    assert g.entry_distance == 8.0
    assert g.frame.x[0] == pytest.approx(-(8.0 + 2.5))  # entry point at x = 0


def test_roundabout_ego_inside_the_ring_plays_alone():
    state = roundabout(
        [Vehicle("ego", 0, 0.0, 5.0), Vehicle("a", 0, 0.0, 10.0, conflict_distance=5.0)]
    )
    g = game(state)
    assert g.players == ("ego",) and g.entry_distance is None


def highway(ego_lane: int, others: list[Vehicle], params: dict | None = None) -> WorldState:
    return world("highway", [Vehicle("ego", ego_lane, 100.0, 25.0), *others], params, lane_count=4)


def test_highway_player_is_the_nearest_vehicle_and_the_count_is_configurable():
    others = [Vehicle("near", 2, 95.0, 25.0), Vehicle("next", 0, 120.0, 25.0)]
    assert game(highway(1, others)).players == ("ego", "near")
    assert game(highway(1, others, {"players": 2})).players == ("ego", "near", "next")
    g = game(highway(1, others))
    assert g.labels == (
        ("Change-lane-left", "Change-lane-right", "Idle"),
        ("Accelerate", "Decelerate", "Idle"),
    )


@pytest.mark.parametrize(
    ("lane", "labels"),
    [
        (3, ("Change-lane-right", "Idle")),  # left-most lane: no lane to the left
        (0, ("Change-lane-left", "Idle")),  # right-most lane: no lane to the right
    ],
)
def test_highway_lane_changes_to_missing_lanes_are_removed(lane, labels):
    g = game(highway(lane, []))
    assert g.labels[0] == labels
    for action in g.actions[0]:
        assert 0 <= lane + action.lane_shift <= 3


def test_highway_ego_off_the_carriageway_can_join_it_or_idle():
    assert game(highway(-1, [])).labels[0] == ("Change-lane-left", "Idle")


def test_highway_on_a_single_lane_the_ego_can_only_idle():
    state = world("highway", [Vehicle("ego", 0, 0.0, 20.0)], lane_count=1)
    assert game(state).labels == (("Idle",),)


def test_highway_lateral_actions_carry_the_idm_acceleration_of_their_target_lane():
    slow_leader = Vehicle("lead", 1, 130.0, 15.0)
    g = game(highway(1, [slow_leader]))
    by_label = {a.label: a.accel for a in g.actions[0]}
    params = resolved_idm(Params(), 30.0)
    assert by_label["Change-lane-left"] == pytest.approx(idm_accel(25.0, None, 0.0, params))
    assert by_label["Idle"] < 0.0 < by_label["Change-lane-left"]


def test_cor_mp_extension_appends_keep_speed_to_the_ivs():
    state = world("merge", [Vehicle("ego", -1, 100.0, 15.0), Vehicle("a", 0, 95.0, 15.0)])
    g = game(state, keep_speed=True)
    assert g.extended and g.labels[1] == ("Accelerate", "Decelerate", "Idle")
    assert g.actions[1][-1].accel == 0.0
