"""The common frame: named columns, bumper gaps and the one neighbour query."""

from __future__ import annotations

from qgdm_service.world.frame import Frame, path_leader


def frame(*rows: tuple[float, float]) -> Frame:
    """A frame of vehicles given as ``(x, lane)``, 4 m long, ego first."""
    table = [(x, 0.0, 10.0, 4.0, 2.0, lane) for x, lane in rows]
    return Frame.of(tuple(f"v{i}" for i in range(len(rows))), table, 4.0)


def test_columns_are_named_and_gaps_are_bumper_to_bumper():
    f = frame((0.0, 0), (20.0, 0))
    assert f.x == [0.0, 20.0] and f.lane == [0.0, 0.0] and f.speed == [10.0, 10.0]
    assert f.columns.shape == (6, 2)
    assert f.gap(0, 1) == 16.0


def test_neighbour_finds_the_nearest_ahead_and_behind_on_a_lane():
    f = frame((0.0, 0), (30.0, 0), (10.0, 0), (5.0, 1), (-8.0, 0), (-3.0, 1))
    assert f.neighbour(0, 0) == 2
    assert f.neighbour(0, 0, ahead=False) == 4
    assert f.neighbour(0, 1) == 3 and f.neighbour(0, 1, ahead=False) == 5
    assert f.neighbour(0, 2) is None


def test_a_roundabout_ego_follows_ring_vehicles_past_its_entry():
    # Ego on the approach (lane -1) at x = -10; a ring vehicle whose rear passed x = 0 is on
    # its path, one still before the entry is not.
    f = frame((-10.0, -1), (-1.0, 0), (6.0, 0))
    assert path_leader(f, "roundabout") == 2
    assert path_leader(f, "merge") is None
