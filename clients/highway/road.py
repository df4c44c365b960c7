"""highway-env's Road with the same results and less work per frame.

Profiled on the highway scenarios, most of an episode is highway-env's own ``Road``:
``neighbour_vehicles`` projects every vehicle on the searched lane for every query (tens of
queries per frame: IDM, MOBIL), and ``step`` tests every pair of vehicles for a collision.
:class:`FastRoad` keeps highway-env's rules and does less of the same arithmetic:

* While :meth:`FastRoad.act` runs, no vehicle moves (``act`` only chooses steering and
  acceleration; ``step`` moves), so the projection of each vehicle on a searched lane is
  computed once per frame, with highway-env's own ``local_coordinates`` and ``on_lane`` (any
  lane geometry: straight, circular, sine), and every query applies highway-env's selection
  rule to those same numbers. Outside ``act`` (e.g. the observation) highway-env's own
  ``neighbour_vehicles`` answers.
* :meth:`FastRoad.step` skips the pairs that highway-env's own spherical pre-check would reject
  (their centres farther apart than half their diagonals plus ``speed * dt``), bounded with a
  margin in one vectorised distance computation; every other pair goes through highway-env's
  ``handle_collisions``, in highway-env's order.

* Its straight lanes along +x (every lane of the highway scenarios, the merge's main road) become
  :class:`XAxisLane`: world-to-lane coordinates without ``np.dot`` wherever the result is exact
  in any evaluation order (nearly always), highway-env's own code otherwise.
  :func:`closest_lane_index` is highway-env's closest-lane search without ``np.argmin`` on a
  list (the fast vehicles of qgdm_bench.highway.fast_vehicles use it).

Roads of fewer than ``FastRoad.MIN_VEHICLES`` vehicles (merge, roundabout) use highway-env's
neighbour search and collision checks unchanged. Both give bit-identical episodes
(tests/clients/test_fast_road.py compares them with highway-env's ``Road`` on real states and
whole episodes; tests/clients/test_fast_vehicles.py the lanes and lane search number by number).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache

import numpy as np
from highway_env.road.lane import StraightLane
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.objects import Landmark, RoadObject

PAIR_MARGIN = 1e-3
"""m: a pair is skipped only if it is this much farther apart than highway-env's pre-check
bound, far beyond any rounding difference between the two distance computations."""

LaneEntries = list[tuple[float, RoadObject]]
"""The entities on a searched lane as (longitudinal coordinate in its frame, entity), in
highway-env's iteration order (vehicles, then objects)."""


@cache
def _exact_precheck(kind: type[RoadObject]) -> bool:
    """Whether a ``kind`` collides by highway-env's RoadObject rules (so its pre-check holds)."""
    return (
        kind.handle_collisions is RoadObject.handle_collisions
        and kind._is_colliding is RoadObject._is_colliding
    )


def rebuilt(road: Road, kind: type[Road]) -> Road:
    """``road`` (network, vehicles, objects, generator, options) as a ``kind`` of Road."""
    if type(road) is kind:
        return road
    new = kind(
        network=road.network,
        vehicles=road.vehicles,
        road_objects=road.objects,
        np_random=road.np_random,
        record_history=road.record_history,
        neighbour_vehicles_connected_lanes=road.neighbour_vehicles_connected_lanes,
    )
    for entity in (*new.vehicles, *new.objects):
        entity.road = new
    return new


class XAxisLane(StraightLane):
    """A highway-env StraightLane along +x (direction exactly (1, 0)), whose world-to-lane
    conversion skips numpy where the result is exact anyway.

    highway-env computes ``(delta . (1, 0), delta . (-0, 1))`` with ``np.dot`` (BLAS, possibly
    fused multiply-adds, any order). With ``delta = (dx, dy)`` finite, every product is exact
    (``dx * 1``, ``dy * 0``, ...), so each sum is exactly ``dx`` (resp. ``dy``) however it is
    evaluated, except for a sum of zeros with a negative zero among them: those (and non-finite
    or non-float64 positions) go through highway-env's own code. ``on_lane`` and
    ``distance_with_heading`` are highway-env's with Python's ``abs`` for ``np.abs`` (the same
    value).
    """

    _start_x: float
    _start_y: float

    @classmethod
    def adopt(cls, lane: StraightLane) -> None:
        """Make ``lane`` (a plain StraightLane along +x) an XAxisLane, in place."""
        lane.__class__ = cls
        lane._start_x, lane._start_y = float(lane.start[0]), float(lane.start[1])

    @staticmethod
    def fits(lane: object) -> bool:
        """Whether ``lane`` is a plain highway-env StraightLane along +x."""
        if type(lane) is not StraightLane:
            return False
        (ux, uy), (lx, ly) = lane.direction.tolist(), lane.direction_lateral.tolist()
        return ux == 1.0 and uy == 0.0 and lx == 0.0 and ly == 1.0

    def local_coordinates(self, position: np.ndarray) -> tuple[float, float]:
        """highway-env's (longitudinal, lateral) coordinates of ``position``, bit for bit."""
        if type(position) is np.ndarray and position.dtype.char == "d" and position.shape == (2,):
            x, y = position.tolist()
            dx, dy = x - self._start_x, y - self._start_y
            if (  # finite, and each either non-zero or a positive zero
                dx - dx == 0.0
                and dy - dy == 0.0
                and (dx or math.copysign(1.0, dx) > 0.0)
                and (dy or math.copysign(1.0, dy) > 0.0)
            ):
                return dx, dy
        return super().local_coordinates(position)

    def on_lane(
        self,
        position: np.ndarray,
        longitudinal: float | None = None,
        lateral: float | None = None,
        margin: float = 0,
    ) -> bool:
        """highway-env's AbstractLane.on_lane."""
        if longitudinal is None or lateral is None:
            longitudinal, lateral = self.local_coordinates(position)
        return (
            abs(lateral) <= self.width_at(longitudinal) / 2 + margin
            and -self.VEHICLE_LENGTH <= longitudinal < self.length + self.VEHICLE_LENGTH
        )

    def distance_with_heading(
        self, position: np.ndarray, heading: float | None, heading_weight: float = 1.0
    ) -> float:
        """highway-env's AbstractLane.distance_with_heading."""
        if heading is None:
            return self.distance(position)
        s, r = self.local_coordinates(position)
        angle = abs(self.local_angle(heading, s))
        return abs(r) + max(s - self.length, 0) + max(0 - s, 0) + heading_weight * angle


def closest_lane_index(network: RoadNetwork, position: np.ndarray, heading: float | None) -> tuple:
    """highway-env's RoadNetwork.get_closest_lane_index: the lane of least
    ``distance_with_heading``, the first one on a tie (and the first NaN, as ``np.argmin``)."""
    best_index, best = None, None
    for _from, to_dict in network.graph.items():
        for _to, lanes in to_dict.items():
            for _id, lane in enumerate(lanes):
                distance = lane.distance_with_heading(position, heading)
                if distance != distance:
                    return (_from, _to, _id)
                if best is None or distance < best:
                    best_index, best = (_from, _to, _id), distance
    if best_index is None:
        raise ValueError("attempt to get argmin of an empty sequence")
    return best_index


def adopt_x_axis_lanes(network: RoadNetwork) -> None:
    """Make every plain StraightLane along +x of ``network`` an :class:`XAxisLane`, in place."""
    for to_dict in network.graph.values():
        for lanes in to_dict.values():
            for lane in lanes:
                if XAxisLane.fits(lane):
                    XAxisLane.adopt(lane)


class FastRoad(Road):
    """A highway-env :class:`Road` whose neighbour search and collision checks cost less."""

    MIN_VEHICLES = 8
    """Vehicles from which the shared projections and the pair bound pay for themselves (merge
    and roundabout, with 2-3 vehicles, run highway-env's own code: the same results either way)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        if self.network is not None:
            adopt_x_axis_lanes(self.network)
        self._frame_lanes: dict[tuple, LaneEntries] | None = None
        """Per searched lane index, the entities on it; only while :meth:`act` runs."""

    def act(self) -> None:
        """Every vehicle chooses its action, the lane projections shared within the frame."""
        if len(self.vehicles) < self.MIN_VEHICLES:
            super().act()
            return
        with self.frame():
            super().act()

    @contextmanager
    def frame(self) -> Iterator[None]:
        """Within it, neighbour searches share each lane's projections: no vehicle may move."""
        self._frame_lanes = {}
        try:
            yield
        finally:
            self._frame_lanes = None

    def neighbour_vehicles(
        self, vehicle: RoadObject, lane_index: tuple | None = None
    ) -> tuple[RoadObject | None, RoadObject | None]:
        """highway-env's preceding and following vehicle of ``vehicle`` on ``lane_index``."""
        if self._frame_lanes is None:
            return super().neighbour_vehicles(vehicle, lane_index)
        lane_index = lane_index or vehicle.lane_index
        if not lane_index:
            return None, None
        entries = self._frame_lanes.get(lane_index)
        if entries is None:
            entries = self._frame_lanes[lane_index] = self._lane_entries(lane_index)
        s = self.network.get_lane(lane_index).local_coordinates(vehicle.position)[0]
        s_front = s_rear = None
        v_front = v_rear = None
        for s_v, v in entries:  # highway-env's rule: ties go to the last front, first rear
            if v is vehicle:
                continue
            if s <= s_v and (s_front is None or s_v <= s_front):
                s_front = s_v
                v_front = v
            if s_v < s and (s_rear is None or s_v > s_rear):
                s_rear = s_v
                v_rear = v
        return v_front, v_rear

    def _lane_entries(self, lane_index: tuple) -> LaneEntries:
        """Each entity on the lane ``lane_index`` (or, with connected lanes, on the first of
        its connected lanes it is on) with its coordinate, as highway-env's search finds it."""
        lane = self.network.get_lane(lane_index)
        lanes_offsets: list[tuple] = [(lane, 0)]
        if self.neighbour_vehicles_connected_lanes:  # highway-env's list, in its order
            _from, _to, _id = lane_index
            for next_lanes in self.network.graph.get(_to, {}).values():
                if _id < len(next_lanes):
                    lanes_offsets.append((next_lanes[_id], lane.length))
                elif next_lanes:
                    lanes_offsets.append((next_lanes[0], lane.length))
            for to_dict in self.network.graph.values():
                if _from in to_dict:
                    prev_lanes = to_dict[_from]
                    if _id < len(prev_lanes):
                        prev_lane = prev_lanes[_id]
                    elif prev_lanes:
                        prev_lane = prev_lanes[0]
                    else:
                        continue
                    lanes_offsets.append((prev_lane, -prev_lane.length))
        entries: LaneEntries = []
        for v in self.vehicles + self.objects:
            if isinstance(v, Landmark):
                continue
            for search_lane, offset in lanes_offsets:
                s_v, lat_v = search_lane.local_coordinates(v.position)
                if search_lane.on_lane(v.position, s_v, lat_v, margin=1):
                    entries.append((s_v + offset, v))
                    break
        return entries

    def step(self, dt: float) -> None:
        """Move every entity, then highway-env's collision checks on the pairs that can touch."""
        if len(self.vehicles) < self.MIN_VEHICLES:
            super().step(dt)
            return
        for vehicle in self.vehicles:
            vehicle.step(dt)
        near = self.collision_candidates(dt)
        for i, vehicle in enumerate(self.vehicles):
            for j in near[i]:
                vehicle.handle_collisions(self.vehicles[j], dt)
            for other in self.objects:
                vehicle.handle_collisions(other, dt)

    def collision_candidates(self, dt: float) -> list[list[int]]:
        """For each vehicle i, the j > i whose pair highway-env's pre-check may not reject.

        highway-env rejects a pair when ``|p_j - p_i| > (diag_i + diag_j) / 2 + speed_i * dt``;
        a pair is dropped here only when its distance exceeds that bound (with ``|speed_i|``)
        by PAIR_MARGIN, and only if both collide by highway-env's RoadObject rules.
        """
        vehicles = self.vehicles
        count = len(vehicles)
        positions = np.array([v.position for v in vehicles], dtype=float)
        half_diagonal = np.array([v.diagonal / 2 for v in vehicles], dtype=float)
        reach = np.array([abs(v.speed) * dt for v in vehicles], dtype=float)
        offsets = positions[:, None, :] - positions[None, :, :]
        distance = np.sqrt((offsets**2).sum(axis=-1))
        bound = half_diagonal[:, None] + half_diagonal[None, :] + reach[:, None] + PAIR_MARGIN
        near = distance <= bound
        exact = np.array([_exact_precheck(type(v)) for v in vehicles])
        if not exact.all():
            near |= ~(exact[:, None] & exact[None, :])
        pairs: list[list[int]] = [[] for _ in range(count)]
        for i, j in zip(*np.nonzero(np.triu(near, 1)), strict=True):
            pairs[i].append(int(j))
        return pairs
