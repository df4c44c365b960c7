"""Decisions -> SUMO commands, for the egos and for the "irrational" background drivers.

A controlled ego drives with speed mode 32 (no safe-speed, acceleration or right-of-way
checks) and lane-change mode 0 (no lane changes of its own; commanded ones happen regardless
of safety), so a decision has its consequences, crashes included. Its speed follows the
decision's ``target_accel`` over the decision period (``slowDown`` to ``v + a·period``, which
SUMO applies linearly); ``merge`` / ``lane_left`` / ``lane_right`` change to the decision's
``target_lane`` when the ego's edge has it. A released ego is driven by SUMO again.

An irrational driver (the paper's IVs) near a controlled ego (within ``reach`` m of it: the
vehicles the ego plays against) draws Accelerate or Decelerate uniformly at random at every
decision step and follows it for the period, keeping SUMO's safe-speed checks; away from egos
it drives like everybody else (random accelerations everywhere would bring the whole road to a
halt: the draw drifts downwards).
"""

from __future__ import annotations

import random

from qgdm_service.world.schema import DecisionMsg

from .network import NetworkModel
from .session import libsumo

EGO_SPEED_MODE = 32
EGO_LANE_CHANGE_MODE = 0
SUMO_SPEED_MODE = 31
"""SUMO's default speed mode: every safety check on."""
LANE_CHANGING = ("merge", "lane_left", "lane_right")


def take_control(ego_id: str) -> None:
    """From now on the ego does what the decisions say and nothing else."""
    libsumo.vehicle.setSpeedMode(ego_id, EGO_SPEED_MODE)
    libsumo.vehicle.setLaneChangeMode(ego_id, EGO_LANE_CHANGE_MODE)


def release(ego_id: str) -> None:
    """Give the ego back to SUMO's own car-following (its maneuver is done)."""
    libsumo.vehicle.setSpeedMode(ego_id, SUMO_SPEED_MODE)


def apply_decision(
    ego_id: str, decision: DecisionMsg, speed: float, period: float, model: NetworkModel
) -> None:
    """Command the ego's speed for the next ``period`` seconds and its lane change, if any."""
    target = max(speed + decision.target_accel * period, 0.0)
    libsumo.vehicle.slowDown(ego_id, target, period)
    if decision.maneuver in LANE_CHANGING:
        edge = libsumo.vehicle.getRoadID(ego_id)
        index = model.sumo_lane_index(edge, decision.target_lane)
        if index is not None and index != libsumo.vehicle.getLaneIndex(ego_id):
            libsumo.vehicle.changeLane(ego_id, index, period)


class IrrationalDrivers:
    """A seeded share of background vehicles whose acceleration is drawn at random."""

    def __init__(self, share: float, rng: random.Random, accel: float = 1.5, decel: float = 2.0):
        self.share = share
        self.rng = rng
        self.accel = accel
        self.decel = decel
        self.members: set[str] = set()

    def enrol(self, vehicle_ids: list[str]) -> None:
        """Decide, for each newly departed background vehicle, whether it is irrational."""
        for vid in vehicle_ids:
            if self.rng.random() < self.share:
                self.members.add(vid)

    def forget(self, vehicle_ids: list[str]) -> None:
        """Drop vehicles that left the network."""
        self.members.difference_update(vehicle_ids)

    def act(self, period: float, near: set[str]) -> None:
        """Members in ``near`` draw Accelerate / Decelerate for the next period (sorted: seeded)."""
        for vid in sorted(self.members & near):
            accel = self.accel if self.rng.random() < 0.5 else -self.decel
            speed = libsumo.vehicle.getSpeed(vid)
            libsumo.vehicle.slowDown(vid, max(speed + accel * period, 0.0), period)
