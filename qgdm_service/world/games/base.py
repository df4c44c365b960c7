"""What every scenario's game is made of: actions, the game before payoffs, the placement.

A scenario module places the vehicles in a common frame and says who may play
(:class:`Placement`) and what the ego may do; :func:`.registry.build_game` does the rest the
same way for all: picks the players, builds the :class:`~..frame.Frame`, gives the IVs their
actions.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import msgspec

from ..frame import Frame, path_leader
from ..models.kinematics import stopping_at, stopping_decel
from ..params import IdmParams, Params
from ..schema import Vehicle, WorldState

LABELS = {
    "merge": "Merge",
    "accelerate": "Accelerate",
    "decelerate": "Decelerate",
    "idle": "Idle",
    "lane_left": "Change-lane-left",
    "lane_right": "Change-lane-right",
}
"""The QGDM paper's action label of each maneuver."""


class Action(msgspec.Struct, frozen=True):
    """One action of a player: its label, the maneuver it maps to, how it moves."""

    label: str
    maneuver: str
    accel: float
    """Longitudinal acceleration held over the horizon, m/s²."""
    lane_shift: int
    """Lanes moved to the left (negative: right) over the horizon."""
    entry_accel: float | None = None
    """Acceleration while still in the old lane (the first half of a lane change), m/s²;
    None: ``accel`` throughout. A lane changer follows both leaders until it has crossed."""


def action(
    maneuver: str, accel: float, lane_shift: int, entry_accel: float | None = None
) -> Action:
    """The :class:`Action` of ``maneuver``, with its label."""
    return Action(LABELS[maneuver], maneuver, accel, lane_shift, entry_accel)


class ScenarioGame(msgspec.Struct, frozen=True, eq=False):
    """A scenario's game before payoffs: players (ego first), their actions, the frame."""

    scenario: str
    players: tuple[str, ...]
    actions: tuple[tuple[Action, ...], ...]
    frame: Frame
    desired_speed: float
    urgency: float
    """How pressing the ego's objective is, in [0, 1] (end of ramp near, long wait)."""
    apriori_lanes: tuple[int | None, ...]
    entry_distance: float | None
    """Roundabout: the ego's distance to its entry point (its objective)."""
    extended: bool
    """True if IVs were given an extra 'keep speed' action (COR-MP's assumption), last."""
    lane_count: int
    """Lanes of the main road (the lanes a lane change may reach are 0 .. lane_count - 1)."""
    labels: tuple[tuple[str, ...], ...]
    """Each player's action labels (as ``actions``), the engine's game labels."""

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(player) for player in self.actions)


class Columns(msgspec.Struct, frozen=True, eq=False):
    """The world state's vehicles as Python-float columns (plain loops beat numpy here)."""

    s: tuple[float, ...]
    d: tuple[float, ...]
    speed: tuple[float, ...]
    length: tuple[float, ...]
    width: tuple[float, ...]
    lane: tuple[float, ...]
    conflict: tuple[float, ...]
    """``conflict_distance``, NaN where unknown."""

    @classmethod
    def of(cls, vehicles: list[Vehicle]) -> Columns:
        """The columns of ``vehicles``, in their order."""
        return cls(
            *zip(
                *[
                    (v.s, v.d, v.speed, v.length, v.width, v.lane,
                     math.nan if v.conflict_distance is None else v.conflict_distance)
                    for v in vehicles
                ],
                strict=True,
            )
        )  # fmt: skip


@dataclass(slots=True)
class Placement:
    """A scenario's frame coordinates and who may play (vehicle indices of the world state)."""

    x: list[float]
    y: list[float]
    nearby: list[int]
    """Vehicles close enough to matter for safety."""
    candidates: list[int]
    """Vehicles that may play, nearest (lowest ``nearness``) first once sorted."""
    nearness: dict[int, float]
    urgency: float = 0.0
    entry: float | None = None
    """Roundabout: the ego's distance to its entry point."""
    obstacles: list[tuple[str, tuple[float, ...]]] = field(default_factory=list)
    """Extra standing rows of the frame: id and ``x, y, speed, length, width, lane``."""


@dataclass(frozen=True, slots=True)
class Scenario:
    """A scenario's rules, as the registry needs them."""

    name: str
    default_players: int
    """Default upper bound on the number of IVs."""
    place: Callable[[WorldState, Params, int, Columns], Placement]
    ego_actions: Callable[[WorldState, Params, Frame, IdmParams, Placement], tuple[Action, ...]]
    ego_apriori: Callable[[Params], int | None]
    """The ego's a-priori lane (None: no preference)."""
    iv_idle: bool = False
    """IVs always have 'Idle' (else only when COR-MP's keep-speed assumption adds it)."""


def safety_reach(params: Params) -> float:
    """How far from the ego (m) a vehicle still counts for safety."""
    return 2.0 * params.window + 20.0


def lane_frame(
    state: WorldState, params: Params, ego_index: int, v: Columns
) -> tuple[list[float], list[float], list[float], list[int]]:
    """The lane scenarios' road frame: x along the road and y across it (m), every vehicle's
    offset along the road from the ego, and the vehicles near enough to count for safety."""
    width = state.road.lane_width
    x = list(v.s)
    y = [k * width + offset for k, offset in zip(v.lane, v.d, strict=True)]
    x_ego = x[ego_index]
    dx = [xi - x_ego for xi in x]
    reach = safety_reach(params)
    return x, y, dx, [i for i in range(len(x)) if abs(dx[i]) <= reach]


def decelerate(
    state: WorldState, params: Params, frame: Frame, idm: IdmParams, entry: float | None
) -> Action:
    """Decelerate: at least ``decel``, harder if that is what stops the ego behind the leader on
    its path (a queue, the end of the acceleration lane) or, in a roundabout, at its entry
    point (yielding)."""
    need = stopping_decel(frame, path_leader(frame, state.scenario), idm.s0)
    if entry is not None and entry > 0.0:
        need = max(need, stopping_at(frame.speed[0], entry))
    return action("decelerate", min(-params.decel, -need), 0)


@lru_cache(maxsize=64)
def iv_actions(accel: float, decel: float, idle: bool) -> tuple[Action, ...]:
    """An IV's actions: Accelerate, Decelerate, and 'Idle' (keep speed) if ``idle``."""
    actions = (action("accelerate", accel, 0), action("decelerate", -decel, 0))
    return (*actions, action("idle", 0.0, 0)) if idle else actions
