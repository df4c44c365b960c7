"""The two vehicle behaviours the benchmark adds to highway-env: a commanded ego and a random IV.

Constants here are the documented behaviour of every scenario (docs/results.md repeats them).
The highway scenarios' vehicles (HighwayEgo, RegularEgo, RegularDriver) run highway-env's
controller and IDM through qgdm_bench.highway.fast_vehicles: the same numbers, less overhead.
"""

from __future__ import annotations

import numpy as np
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.kinematics import Vehicle

from qgdm_bench.highway.fast_vehicles import FastControl, FastIDMVehicle

IV_ACCELERATE = 2.0
"""m/s²: what an IV does while its drawn action is ``accelerate``."""
IV_DECELERATE = -2.0
"""m/s²: what an IV does while its drawn action is ``decelerate``."""
IV_MIN_SPEED = 2.0
"""m/s: an IV never drives slower (its top speed is the scenario's speed limit)."""

EGO_ACCEL_RANGE = (-6.0, 3.0)
"""m/s²: the ego's commanded acceleration is clipped to this range (comfort / braking limit)."""
SPEED_GAIN = 1.0 / 0.6
"""1/s: proportional gain of the ego's speed tracking (highway-env's ControlledVehicle.KP_A)."""
EGO_COLOR = (50, 200, 0)
IV_COLOR = (200, 200, 0)
"""RGB of the ego (green) and the IVs (yellow) in renderings; other traffic is blue, and a
crashed vehicle red."""
LANE_CHANGE_PROFILE = (
    (0.0, 0.0), (0.1, 0.1), (0.2, 0.22), (0.3, 0.35), (0.4, 0.46), (0.5, 0.56), (0.6, 0.65),
    (0.8, 0.78), (1.0, 0.86), (1.5, 0.96), (2.0, 1.0),
)  # fmt: skip
"""(s, share of the lane width): how highway-env's lateral controller (steering_control) moves
a vehicle into the next lane, measured at 10 Hz and 21 m/s: within 0.03 of a lane from 18 to
25 m/s, 0.06 from 15 to 30 m/s, at 10 and 15 Hz (0.99 at 2 s, taken as the end of the move).
Every world state sends it as ``params.lane_change_profile``."""


def _steer(vehicle: IDMVehicle) -> float:
    """Follow the road and steer towards the target lane (highway-env's lateral controller)."""
    vehicle.follow_road()
    limit = vehicle.MAX_STEERING_ANGLE
    return float(np.clip(vehicle.steering_control(vehicle.target_lane_index), -limit, limit))


REGULAR_DRIVER_IDM = {"a": 6.878, "b": 5.0, "T": 1.6, "s0": 1.0, "delta": 4.0}
"""The regular driver's IDM (Moghadam & Elkaim 2021, the QGDM paper's source for it: their
framework's published configuration; ``a`` is their vehicle's maximum acceleration)."""
REGULAR_DRIVER_MOBIL = {"mobil_politeness": 0.5, "mobil_threshold": 0.2, "mobil_b_safe": 4.0}
"""The regular driver's MOBIL: the world model's idm-mobil baseline's (the QGDM paper: other
road users are modelled with IDMxMOBIL), as world-state params."""


class RegularDriverProfile:
    """highway-env IDM / MOBIL constants of the regular driver (a mixin before IDMVehicle).

    highway-env measures IDM gaps centre to centre, hence ``DISTANCE_WANTED = s0 + LENGTH``.
    """

    COMFORT_ACC_MAX = REGULAR_DRIVER_IDM["a"]
    COMFORT_ACC_MIN = -REGULAR_DRIVER_IDM["b"]
    TIME_WANTED = REGULAR_DRIVER_IDM["T"]
    DISTANCE_WANTED = REGULAR_DRIVER_IDM["s0"] + Vehicle.LENGTH
    DELTA = REGULAR_DRIVER_IDM["delta"]
    POLITENESS = REGULAR_DRIVER_MOBIL["mobil_politeness"]
    LANE_CHANGE_MIN_ACC_GAIN = REGULAR_DRIVER_MOBIL["mobil_threshold"]
    LANE_CHANGE_MAX_BRAKING_IMPOSED = REGULAR_DRIVER_MOBIL["mobil_b_safe"]


class RegularDriver(RegularDriverProfile, FastIDMVehicle):
    """Traffic of the paper's highway: IDM + MOBIL with the regular driver's parameters
    (highway-env's IDMVehicle, exact with less overhead: FastIDMVehicle)."""


class EgoVehicle(IDMVehicle):
    """The ego: lane from ``target_lane_index``, speed either commanded or from IDM.

    ``longitudinal == "command"``: track ``command_speed`` with a P controller limited to
    ``±accel_authority`` and EGO_ACCEL_RANGE (and never below standstill). ``"idm"``:
    highway-env's IDM towards ``target_speed``. The ego never changes lane on its own (MOBIL off).
    """

    def __init__(self, road, position, heading: float = 0, speed: float = 0, **kwargs) -> None:
        super().__init__(road, position, heading, speed, enable_lane_change=False, **kwargs)
        self.longitudinal = "command"
        self.command_speed = speed
        self.accel_authority = EGO_ACCEL_RANGE[1]
        self.qgdm_id = "ego"

    @property
    def color(self) -> tuple[int, int, int] | None:
        """How highway-env's viewer draws it (None: its default, red once crashed)."""
        return None if self.crashed else EGO_COLOR

    def act(self, action: dict | str | None = None) -> None:
        """Steer to the target lane; accelerate per the longitudinal mode."""
        if self.crashed:
            return
        steering = _steer(self)
        if self.longitudinal == "idm":
            front, rear = self.road.neighbour_vehicles(self, self.lane_index)
            accel = self.acceleration(self, front, rear)
            if self.lane_index != self.target_lane_index:
                front, rear = self.road.neighbour_vehicles(self, self.target_lane_index)
                accel = min(accel, self.acceleration(self, front, rear))
        else:
            accel = SPEED_GAIN * (self.command_speed - self.speed)
            accel = max(min(accel, self.accel_authority), -self.accel_authority)
        accel = float(np.clip(accel, *EGO_ACCEL_RANGE))
        Vehicle.act(self, {"steering": steering, "acceleration": accel})

    def step(self, dt: float) -> None:
        """Integrate; a braking ego stops at 0 m/s instead of reversing."""
        if self.speed + self.action["acceleration"] * dt < 0.0:
            self.action["acceleration"] = -self.speed / dt
        super().step(dt)


class RandomIV(IDMVehicle):
    """An "irrational" interacting vehicle: it accelerates or decelerates as drawn, lane kept.

    Its speed stays in ``speed_range`` (it holds its speed at a bound).
    ``command`` (+1 accelerate, -1 decelerate) is set by the scenario at every decision step
    from the episode's IV random generator. Towards the ego the IV is blind; it still follows
    another IV ahead of it with IDM so that IVs do not rear-end each other.
    """

    def __init__(self, road, position, heading: float = 0, speed: float = 0, **kwargs) -> None:
        super().__init__(road, position, heading, speed, enable_lane_change=False, **kwargs)
        self.command = 1
        self.qgdm_id = "iv"
        self.speed_range = (IV_MIN_SPEED, 20.0)

    @property
    def color(self) -> tuple[int, int, int] | None:
        """How highway-env's viewer draws it (None: its default, red once crashed)."""
        return None if self.crashed else IV_COLOR

    def act(self, action: dict | str | None = None) -> None:
        """Apply the drawn acceleration, held at the speed band's edges."""
        if self.crashed:
            return
        steering = _steer(self)
        low, high = self.speed_range
        accel = IV_ACCELERATE if self.command > 0 else IV_DECELERATE
        if (accel > 0 and self.speed >= high) or (accel < 0 and self.speed <= low):
            accel = 0.0
        front, _ = self.road.neighbour_vehicles(self, self.lane_index)
        if isinstance(front, RandomIV):
            self.target_speed = high
            accel = min(accel, self.acceleration(self, front))
        Vehicle.act(self, {"steering": steering, "acceleration": float(accel)})


class HighwayEgo(FastControl, EgoVehicle):
    """The ego of the highway scenarios: EgoVehicle, its steering and IDM exact with less
    overhead (FastControl)."""


class RegularEgo(RegularDriverProfile, HighwayEgo):
    """The ego of the paper's highway: its IDM is the regular driver's."""
