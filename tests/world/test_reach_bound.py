"""``out_of_reach``, the cheap test the highway's blocked lane changes run before
``comes_beside``: it may only rule out what ``comes_beside`` rules out too."""

from __future__ import annotations

import random

from qgdm_service.world.models.kinematics import comes_beside, out_of_reach, speed_span


def test_out_of_reach_never_contradicts_comes_beside():
    rng = random.Random(7)
    ruled_out = 0
    for _ in range(20_000):
        ego_speed, speed = rng.uniform(0.0, 40.0), rng.uniform(0.0, 40.0)
        switch = rng.uniform(0.0, 3.0)
        phases = ((switch, rng.uniform(-9.0, 3.0)), (rng.uniform(0.0, 3.0), rng.uniform(-9.0, 3.0)))
        ahead, reach = rng.uniform(-120.0, 120.0), rng.uniform(2.0, 10.0)
        if out_of_reach(ahead, speed, speed_span(ego_speed, phases), reach):
            ruled_out += 1
            assert not comes_beside(ahead, speed, ego_speed, phases, reach)
    assert 5_000 < ruled_out < 19_000  # the test rules out many, not all


def test_a_vehicle_at_the_edge_of_reach_is_left_to_the_exact_test():
    phases = ((1.0, 0.0), (1.0, 0.0))
    span = speed_span(20.0, phases)
    assert span == (2.0, 20.0, 20.0)
    assert not out_of_reach(5.0, 20.0, span, 5.0)  # same speed, exactly at reach
    assert out_of_reach(5.1, 20.0, span, 5.0)
    assert not out_of_reach(-30.0, 35.0, span, 5.0)  # 15 m/s faster: closes 30 m in 2 s
    assert comes_beside(-30.0, 35.0, 20.0, phases, 5.0)


def test_a_negative_duration_bounds_nothing():
    span = speed_span(20.0, ((-1.0, 0.0), (2.0, 1.0)))
    assert not out_of_reach(1e6, 20.0, span, 5.0)
