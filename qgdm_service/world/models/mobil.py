"""MOBIL (Kesting, Treiber, Helbing): whether a lane change pays, politely and safely."""

from __future__ import annotations

from ..frame import Frame
from ..params import IdmParams, Params
from .idm import follow_accel


def best_lane(
    frame: Frame, lanes: list[int], model: IdmParams, params: Params
) -> tuple[int, float]:
    """The ego's lane after MOBIL's choice among ``lanes`` (or its own) and its IDM there."""
    ego_lane = int(frame.lane[0])
    old_leader = frame.neighbour(0, ego_lane)
    own = follow_accel(frame, 0, old_leader, model)
    best, best_gain, best_accel = ego_lane, params.mobil_threshold, own
    for lane in lanes:
        gain, accel = incentive(frame, lane, old_leader, own, model, params)
        if gain is not None and gain > best_gain:
            best, best_gain, best_accel = lane, gain, accel
    return best, best_accel


def incentive(
    f: Frame,
    lane: int,
    old_leader: int | None,
    own: float,
    model: IdmParams,
    params: Params,
    who: int = 0,
) -> tuple[float | None, float]:
    """MOBIL incentive of moving frame vehicle ``who`` (the ego unless told) to ``lane`` (None
    if unsafe) and its new acceleration; ``old_leader`` and ``own``: its leader and IDM now."""
    new_leader = f.neighbour(who, lane)
    new_follower = f.neighbour(who, lane, ahead=False)
    new_own = follow_accel(f, who, new_leader, model)
    gain = new_own - own
    if new_follower is not None:
        before = follow_accel(f, new_follower, new_leader, model)
        after = follow_accel(f, new_follower, who, model)
        if after < -params.mobil_b_safe:
            return None, new_own
        gain += params.mobil_politeness * (after - before)
    old_follower = f.neighbour(who, int(f.lane[who]), ahead=False)
    if old_follower is not None:
        before = follow_accel(f, old_follower, who, model)
        after = follow_accel(f, old_follower, old_leader, model)
        gain += params.mobil_politeness * (after - before)
    if new_leader is not None and new_own < -params.mobil_b_safe:
        return None, new_own
    return gain, new_own


def moves_to(f: Frame, who: int, lane: int, model: IdmParams, params: Params) -> bool:
    """Whether MOBIL moves frame vehicle ``who`` to ``lane`` (a gain over the threshold, safe)."""
    old_leader = f.neighbour(who, int(f.lane[who]))
    own = follow_accel(f, who, old_leader, model)
    gain, _accel = incentive(f, lane, old_leader, own, model, params, who)
    return gain is not None and gain > params.mobil_threshold
