"""Constant-acceleration kinematics of the ego: fitting a merge gap, stopping behind a leader,
meeting a vehicle beside it."""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..frame import Frame
from ..params import IdmParams, Params
from .idm import MAX_BRAKE, follow_accel


def merge_accel(frame: Frame, params: Params, idm: IdmParams) -> float:
    """The merge's acceleration: it adapts the ego's speed to the gap in lane 0.

    IDM behind the lane-0 leader, and no faster than keeps the ego ``s0`` behind the point
    where that leader would stop if it braked with ``decel`` (its Decelerate), within the
    Accelerate / Decelerate range: a slow ego speeds up into a gap behind an IV, a fast one
    falls back behind it.
    """
    up, down = params.accel, -params.decel
    ahead = frame.neighbour(0, 0)
    accel = follow_accel(frame, 0, ahead, idm)
    if ahead is not None:
        h, v, v_lead = params.horizon, frame.speed[0], frame.speed[ahead]
        braking = max(params.decel, 1e-6)
        travel = (
            v_lead * v_lead / (2.0 * braking)
            if v_lead < braking * h
            else v_lead * h - 0.5 * braking * h * h
        )
        room = frame.gap(0, ahead) + travel - idm.s0
        if room >= 0.5 * v * h:  # reachable without stopping within the horizon
            accel = min(accel, 2.0 * (room - v * h) / (h * h))
        else:
            accel = min(accel, -v * v / (2.0 * max(room, 0.1)))
    return min(max(accel, down), up)


def stopping_decel(frame: Frame, ahead: int | None, s0: float) -> float:
    """Braking (m/s², >= 0) that ends the ego's closing on ``ahead`` ``s0`` behind it.

    Kinematic, the leader keeping its speed: ``dv² / (2 (gap - s0))``, at most MAX_BRAKE.
    """
    if ahead is None:
        return 0.0
    closing = frame.speed[0] - frame.speed[ahead]
    if closing <= 0.0:
        return 0.0
    return min(closing * closing / (2.0 * max(frame.gap(0, ahead) - s0, 0.1)), MAX_BRAKE)


def stopping_at(speed: float, distance: float) -> float:
    """Braking (m/s², at most MAX_BRAKE) that stops from ``speed`` within ``distance`` > 0."""
    return min(speed**2 / (2.0 * distance), MAX_BRAKE)


ROUNDING_MARGIN = 1e-6
"""m: what :func:`out_of_reach` adds to a reach, far above the rounding of its sums."""


def speed_span(speed: float, phases: Sequence[tuple[float, float]]) -> tuple[float, float, float]:
    """How long ``phases`` (``(duration, acceleration)`` each) last, and bounds on the slowest and
    fastest speed they take a vehicle from ``speed`` through (floored at 0); a negative
    duration gives an infinite length (no bound)."""
    total = slowest = fastest = 0.0
    for duration, a in phases:
        if duration < 0.0:
            return math.inf, 0.0, math.inf
        total += duration
        if a < 0.0:
            slowest += a * duration
        else:
            fastest += a * duration
    return total, max(speed + slowest, 0.0), speed + fastest


def out_of_reach(
    ahead: float, speed: float, span: tuple[float, float, float], reach: float
) -> bool:
    """Whether a vehicle ``ahead`` m in front of the ego (negative: behind), keeping ``speed``,
    cannot come within ``reach`` of it nor pass it while the ego's speed stays within ``span``
    (:func:`speed_span` of its phases): the distance moves by at most the largest relative
    speed times the time. A cheap test before :func:`comes_beside`, which then says the same."""
    total, slowest, fastest = span
    moves = total * max(abs(speed - slowest), abs(speed - fastest))
    return abs(ahead) - moves > reach + ROUNDING_MARGIN


def comes_beside(
    ahead: float,
    speed: float,
    ego_speed: float,
    phases: Sequence[tuple[float, float]],
    reach: float,
) -> bool:
    """Whether a vehicle ``ahead`` m in front of the ego (negative: behind), keeping ``speed``,
    comes within ``reach`` of it (centre to centre) or passes it, while the ego holds each
    ``(duration, acceleration)`` of ``phases`` in turn, its speed floored at 0.

    Between the ends of a phase and the moment both speeds are equal the distance is monotonic,
    so those points decide.
    """
    d, v, seen = ahead, ego_speed, [ahead]
    for duration, a in phases:
        moving = min(duration, v / -a) if a < 0.0 else duration
        if a != 0.0 and 0.0 < (level := (speed - v) / a) < moving:
            seen.append(d + (speed - v) * level - 0.5 * a * level * level)
        d += (speed - v) * moving - 0.5 * a * moving * moving
        v = max(v + a * moving, 0.0) if moving == duration else 0.0
        seen.append(d)
        if moving < duration:  # stopped for the rest of the phase
            d += speed * (duration - moving)
            seen.append(d)
    return min(map(abs, seen)) < reach or min(seen) < 0.0 < max(seen)
