"""highway-env's IDM vehicle with the same arithmetic and less Python/numpy overhead per frame.

Profiled on the highway scenarios, a large share of an episode is numpy's machinery applied to
single numbers: ``np.clip`` on scalars (seven calls per vehicle per frame in IDM and the
steering controller) and ``RoadObject.direction`` (a cosine, a sine and a new array at every
call, tens of calls per frame for the same heading). The classes here keep highway-env's
methods operation for operation and change only that overhead:

* :func:`clip` is numpy's clip for one number (a bound where ``x`` is beyond it, else ``x``,
  NaN kept), so it returns the value ``np.clip`` returns, bit for bit;
* :class:`FastControl` caches ``direction`` per heading object (the heading only changes in
  ``step``, which assigns a new number), returning a copy with the values numpy computed;
* its ``on_state_update`` finds the closest lane as highway-env does, without ``np.argmin``
  on a list (:func:`~qgdm_bench.highway.road.closest_lane_index`);
* its ``steering_control`` and ``acceleration`` are highway-env's with :func:`clip` in place
  of ``np.clip``; every other operation (numpy's arcsin, arctan, tan, power, dot) is unchanged.

Episodes driven by these classes are bit-identical to highway-env's own (frame by frame:
tests/clients/test_fast_vehicles.py).
"""

from __future__ import annotations

import numpy as np
from highway_env import utils
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.kinematics import Vehicle

from qgdm_bench.highway.road import closest_lane_index

IMMUTABLE_NUMBERS = (float, np.float64)
"""Heading types whose objects never change value (a cached direction stays right)."""
QUARTER_PI = np.pi / 4
"""rad: highway-env's bound on the steering controller's heading command."""


def clip(x: float, low: float, high: float) -> float:
    """``np.clip(x, low, high)`` for one number and bounds ``low <= high`` (not NaN): ``low``
    below it, ``high`` above it, else ``x`` itself (so a NaN stays NaN, and ``x`` equal to a
    bound, e.g. -0.0 against 0, is returned as numpy returns it)."""
    return low if low > x else high if high < x else x


class FastControl:
    """highway-env's vehicle direction, IDM acceleration and steering controller, less overhead
    (a mixin before a highway-env ControlledVehicle)."""

    _direction_of: float | None = None
    """The heading object the cached direction belongs to (an immutable number)."""
    _direction: np.ndarray

    @property
    def direction(self) -> np.ndarray:
        """highway-env's ``[cos(heading), sin(heading)]``, computed once per heading object."""
        heading = self.heading
        if heading is not self._direction_of:
            direction = np.array([np.cos(heading), np.sin(heading)])
            if type(heading) not in IMMUTABLE_NUMBERS:  # e.g. a 0-d array, changed in place
                return direction
            self._direction, self._direction_of = direction, heading
        return self._direction.copy()

    def on_state_update(self) -> None:
        """highway-env's Vehicle.on_state_update, its closest-lane search without numpy's
        argmin (:func:`closest_lane_index`, the same lane)."""
        if self.road:
            network = self.road.network
            self.lane_index = closest_lane_index(network, self.position, self.heading)
            self.lane = network.get_lane(self.lane_index)
            if self.road.record_history:
                self.history.appendleft(self.create_from(self))

    def steering_control(self, target_lane_index: tuple) -> float:
        """highway-env's ControlledVehicle.steering_control, operation for operation."""
        target_lane = self.road.network.get_lane(target_lane_index)
        lane_coords = target_lane.local_coordinates(self.position)
        lane_next_coords = lane_coords[0] + self.speed * self.TAU_PURSUIT
        lane_future_heading = target_lane.heading_at(lane_next_coords)
        lateral_speed_command = -self.KP_LATERAL * lane_coords[1]
        heading_command = np.arcsin(
            clip(lateral_speed_command / utils.not_zero(self.speed), -1.0, 1.0)
        )
        heading_ref = lane_future_heading + clip(heading_command, -QUARTER_PI, QUARTER_PI)
        heading_rate_command = self.KP_HEADING * utils.wrap_to_pi(heading_ref - self.heading)
        slip_angle = np.arcsin(
            clip(self.LENGTH / 2 / utils.not_zero(self.speed) * heading_rate_command, -1.0, 1.0)
        )
        steering_angle = np.arctan(2 * np.tan(slip_angle))
        steering_angle = clip(steering_angle, -self.MAX_STEERING_ANGLE, self.MAX_STEERING_ANGLE)
        return float(steering_angle)

    def acceleration(
        self,
        ego_vehicle: Vehicle | None,
        front_vehicle: Vehicle | None = None,
        rear_vehicle: Vehicle | None = None,
    ) -> float:
        """highway-env's IDMVehicle.acceleration (IDM), operation for operation."""
        if not ego_vehicle or not isinstance(ego_vehicle, Vehicle):
            return 0
        ego_target_speed = getattr(ego_vehicle, "target_speed", 0)
        if ego_vehicle.lane and ego_vehicle.lane.speed_limit is not None:
            ego_target_speed = clip(ego_target_speed, 0, ego_vehicle.lane.speed_limit)
        acceleration = self.COMFORT_ACC_MAX * (
            1
            - np.power(
                max(ego_vehicle.speed, 0) / abs(utils.not_zero(ego_target_speed)), self.DELTA
            )
        )
        if front_vehicle:
            d = ego_vehicle.lane_distance_to(front_vehicle)
            acceleration -= self.COMFORT_ACC_MAX * np.power(
                self.desired_gap(ego_vehicle, front_vehicle) / utils.not_zero(d), 2
            )
        return acceleration


class FastIDMVehicle(FastControl, IDMVehicle):
    """highway-env's IDM + MOBIL vehicle; its ``act`` is IDMVehicle's with :func:`clip`."""

    def act(self, action: dict | str | None = None) -> None:
        """highway-env's IDMVehicle.act: MOBIL, steering, then IDM on the current and target
        lane, clipped to ACC_MAX."""
        if self.crashed:
            return
        action = {}
        self.follow_road()
        if self.enable_lane_change:
            self.change_lane_policy()
        action["steering"] = clip(
            self.steering_control(self.target_lane_index),
            -self.MAX_STEERING_ANGLE,
            self.MAX_STEERING_ANGLE,
        )
        front_vehicle, rear_vehicle = self.road.neighbour_vehicles(self, self.lane_index)
        action["acceleration"] = self.acceleration(
            ego_vehicle=self, front_vehicle=front_vehicle, rear_vehicle=rear_vehicle
        )
        if self.lane_index != self.target_lane_index:
            front_vehicle, rear_vehicle = self.road.neighbour_vehicles(self, self.target_lane_index)
            target_idm_acceleration = self.acceleration(
                ego_vehicle=self, front_vehicle=front_vehicle, rear_vehicle=rear_vehicle
            )
            action["acceleration"] = min(action["acceleration"], target_idm_acceleration)
        action["acceleration"] = clip(action["acceleration"], -self.ACC_MAX, self.ACC_MAX)
        Vehicle.act(self, action)
