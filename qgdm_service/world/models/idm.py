"""The Intelligent Driver Model (Treiber et al.): how a vehicle follows its leader.

Used by the highway ego's actions, by the traffic that does not play (it may brake for its
leader, never speed up), and by the ``idm`` / ``mobil`` baselines.
"""

from __future__ import annotations

import itertools
import math
from functools import lru_cache

import msgspec
import numpy as np

from ..frame import Frame
from ..params import IdmParams, Params

MAX_BRAKE = 9.0
"""Physical braking limit, m/s²: the IDM's acceleration is floored here."""


def idm_accel(v: float, gap: float | None, dv: float, p: IdmParams) -> float:
    """IDM acceleration at speed ``v``, bumper gap ``gap`` (None: free road), closing ``dv``."""
    free = 1.0 - (v / p.v0) ** p.delta
    if gap is None:
        return max(p.a * free, -MAX_BRAKE)
    s_star = p.s0 + max(0.0, v * p.T + v * dv / (2.0 * math.sqrt(p.a * p.b)))
    return max(p.a * (free - (s_star / max(gap, 0.1)) ** 2), -MAX_BRAKE)


def follow_accel(frame: Frame, index: int, ahead: int | None, idm: IdmParams) -> float:
    """IDM acceleration of frame vehicle ``index`` behind frame vehicle ``ahead`` (or free)."""
    v = frame.speed[index]
    if ahead is None:
        return idm_accel(v, None, 0.0, idm)
    return idm_accel(v, frame.gap(index, ahead), v - frame.speed[ahead], idm)


def traffic_accels(frame: Frame, first: int, idm: IdmParams) -> list[float]:
    """Acceleration of every frame vehicle from ``first`` on: it keeps its speed unless the
    IDM behind its leader now (the nearest frame vehicle ahead on its lane) says brake.

    Never faster than now (a queue is not assumed to clear); standing obstacles stay.
    """
    x, v, length = frame.x, frame.speed, frame.length
    # By lane, then along the road, then frame order: a vehicle's leader comes next.
    order = sorted(zip(frame.lane, x, range(len(x)), strict=True))
    s0, headway, a, v0 = idm.s0, idm.T, idm.a, idm.v0
    scale = 2.0 * math.sqrt(a * idm.b)
    followers, ratios, pressures = [], [], []
    for (lane_i, x_i, i), (lane_j, x_j, j) in itertools.pairwise(order):
        if lane_i == lane_j and i >= first:
            speed = v[i]
            gap = max(x_j - x_i - 0.5 * (length[j] + length[i]), 0.1)
            pressure = (s0 + max(speed * (headway + (speed - v[j]) / scale), 0.0)) / gap
            followers.append(i)
            ratios.append(speed / v0)
            pressures.append(pressure * pressure)
    accel = [0.0] * (len(x) - first)
    if followers:
        # numpy's power, as the IDM on arrays always had (its last bit can differ from math's).
        free = (1.0 - np.array(ratios) ** idm.delta).tolist()
        for i, f, p in zip(followers, free, pressures, strict=True):
            # At most 0: a standing obstacle (the end of the acceleration lane) stays put.
            accel[i - first] = min(max(a * (f - p), -MAX_BRAKE), 0.0)
    return accel


def resolved_idm(params: Params, desired_speed: float) -> IdmParams:
    """``params.idm`` with ``v0`` filled in (the desired speed unless given)."""
    return params.idm if params.idm.v0 is not None else _with_v0(params.idm, desired_speed)


@lru_cache(maxsize=256)
def _with_v0(idm: IdmParams, v0: float) -> IdmParams:
    return msgspec.structs.replace(idm, v0=v0)
