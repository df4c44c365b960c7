"""``highway``: the ego chooses a lane among the vehicles nearest to it.

It plays against the ``players`` vehicles nearest to it within ``window`` (the QGDM paper:
one), on its own lane or a neighbouring one. EV: 0 Change-lane-left, 1 Change-lane-right,
2 Idle, each with the IDM acceleration behind the target lane's leader; IV: 0 Accelerate,
1 Decelerate, 2 Idle. Lane changes to lanes that do not exist are removed, and so are lane
changes the road blocks (:func:`blocked`).
"""

from __future__ import annotations

import numpy as np

from ..frame import Frame
from ..models.idm import follow_accel
from ..models.kinematics import comes_beside, out_of_reach, speed_span
from ..models.mobil import moves_to
from ..params import IdmParams, Params, lane_change_phases
from ..schema import WorldState
from .base import Action, Columns, Placement, Scenario, action, lane_frame


def place(state: WorldState, params: Params, ego_index: int, v: Columns) -> Placement:
    """Road frame; candidates: vehicles within a lane of the ego, by Euclidean distance."""
    ego = state.vehicles[ego_index]
    x, y, dx, nearby = lane_frame(state, params, ego_index, v)
    near = [i for i in range(len(x)) if abs(v.lane[i] - ego.lane) <= 1.0]
    y_ego = y[ego_index]
    distance = np.hypot([dx[i] for i in near], [y[i] - y_ego for i in near]).tolist()
    nearness = dict(zip(near, distance, strict=True))
    candidates = [i for i in near if nearness[i] <= params.window]
    return Placement(x, y, nearby, candidates, nearness)


def ego_actions(
    state: WorldState, params: Params, frame: Frame, idm: IdmParams, placement: Placement
) -> tuple[Action, ...]:
    """The open lane changes (:func:`blocked`), then Idle, each following its target lane's
    leader."""
    ego_lane = int(frame.lane[0])
    moves = [
        (name, shift)
        for name, shift in (("lane_left", 1), ("lane_right", -1))
        if 0 <= ego_lane + shift < state.road.lane_count
    ]
    moves.append(("idle", 0))
    accels = [follow_accel(frame, 0, frame.neighbour(0, ego_lane + s), idm) for _, s in moves]
    # Until it has crossed, a lane changer also follows the leader of its own lane (as
    # highway-env's IDM does): the lane change gains nothing on that leader's risk.
    own = accels[-1]
    actions = [
        action(name, accel, shift, min(accel, own) if shift else None)
        for (name, shift), accel in zip(moves, accels, strict=True)
    ]
    return tuple(
        a for a in actions if not a.lane_shift or not blocked(state, frame, a, params, idm)
    )


def blocked(
    state: WorldState, frame: Frame, lane_change: Action, params: Params, idm: IdmParams
) -> bool:
    """Whether a vehicle is, or comes, beside the ego in its target lane while it moves there:
    a vehicle of that lane, or one of the lane beyond it that heads for the target lane already
    or that MOBIL moves into it in the same instant (each keeping its speed; the ego as its
    action says, until the lane change ends).

    Such a lane change is a collision whatever anyone else does. Scored only as one (payoff 0)
    it still won where every action scored 0 (a spawn behind a slow leader with a close
    follower), being the first action; removed, the ego keeps its lane and brakes. The lane
    beyond counts because a simulator's own lane-change rule (MOBIL) looks for the ego in the
    ego's old lane, where it still is until it is half across.
    """
    switch, end = lane_change_phases(params.lane_change_time, params.lane_change_profile)
    phases = ((switch, lane_change.entry_accel), (end - switch, lane_change.accel))
    target = frame.lane[0] + lane_change.lane_shift
    lanes = (target, target + lane_change.lane_shift)  # the target lane and the one beyond
    x, speed, length = frame.x, frame.speed, frame.length
    x0, v0, length0 = x[0], speed[0], length[0]
    span = speed_span(v0, phases)
    for j, lane in enumerate(frame.lane):
        if (
            lane in lanes  # most vehicles fail this: tested first
            and not out_of_reach(x[j] - x0, speed[j], span, reach := 0.5 * (length[j] + length0))
            and comes_beside(x[j] - x0, speed[j], v0, phases, reach)
            and (lane == target or _enters(state, frame, j, target, params, idm))
        ):
            return True
    return False


ENTERING_HEADING = 0.01
"""rad: a vehicle heading this much towards a neighbouring lane is moving into it."""


def _enters(
    state: WorldState, frame: Frame, j: int, lane: float, params: Params, idm: IdmParams
) -> bool:
    """Whether frame vehicle ``j`` of a neighbouring lane moves into ``lane``: it heads there
    (the world state's heading), or MOBIL moves it there."""
    towards = 1.0 if lane > frame.lane[j] else -1.0  # heading is positive to the left
    vehicle = next(v for v in state.vehicles if v.id == frame.ids[j])
    return vehicle.heading * towards > ENTERING_HEADING or moves_to(
        frame, j, int(lane), idm, params
    )


SCENARIO = Scenario(
    "highway", 1, place, ego_actions, ego_apriori=lambda params: params.apriori_lane, iv_idle=True
)
