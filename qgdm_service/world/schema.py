"""The versioned wire schema: world-state in, decision (or error) out.

One simulator-agnostic snapshot carries highway-env and SUMO traffic alike. Conventions:

* lanes: ``0`` is the **right-most** lane of the main carriageway (of the ring, in a
  roundabout), counting leftwards; ``-1`` is a lane off the carriageway: the on-ramp /
  acceleration lane of a merge, or an approach (entry / exit) road of a roundabout;
* ``s`` (m): longitudinal position of the vehicle's centre. In ``merge`` and ``highway`` all
  vehicles share one frame along the main road (the ramp projected onto it), so gaps are
  differences of ``s``; in ``roundabout`` it is the position along the vehicle's own path and
  interactions go through ``conflict_distance``;
* ``d`` (m): lateral offset from the centre of its lane, positive to the left;
* ``heading`` (rad): relative to its lane's direction, positive to the left;
* ``conflict_distance`` (m): distance from the vehicle's front to the conflict point it is
  approaching (merge: the end of the acceleration lane for the ego, the merge zone for main-road
  vehicles; roundabout: the ego's entry point), ``null`` if it approaches none.

Field names are a contract; fields may be added, never renamed. Every message carries ``schema``.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import msgspec

WORLD_SCHEMA = "qgdm.world.v1"
DECISION_SCHEMA = "qgdm.decision.v1"
ERROR_SCHEMA = "qgdm.error.v1"

MAX_VEHICLES = 256
MAX_PAYLOAD_BYTES = 1 << 20

SCENARIOS = ("merge", "roundabout", "highway")
GAME_METHODS = ("qgdm-u", "qgdm-g", "cg-ms", "cg-epd", "cg-ne")
BASELINE_METHODS = ("cor-mp", "idm", "mobil", "idm-mobil")
METHODS = GAME_METHODS + BASELINE_METHODS
MANEUVERS = ("merge", "accelerate", "decelerate", "idle", "lane_left", "lane_right")

Scenario = Literal["merge", "roundabout", "highway"]
Maneuver = Literal["merge", "accelerate", "decelerate", "idle", "lane_left", "lane_right"]

# Finite, physically plausible ranges: a bound also rejects infinities.
Metres = Annotated[float, msgspec.Meta(ge=-1e6, le=1e6)]
Speed = Annotated[float, msgspec.Meta(ge=0.0, le=150.0)]
Accel = Annotated[float, msgspec.Meta(ge=-50.0, le=50.0)]
Angle = Annotated[float, msgspec.Meta(ge=-10.0, le=10.0)]
Size = Annotated[float, msgspec.Meta(gt=0.0, le=100.0)]
Id = Annotated[str, msgspec.Meta(min_length=1, max_length=128)]


class Vehicle(msgspec.Struct, forbid_unknown_fields=False):
    """One vehicle of the snapshot (see the module docstring for the frames)."""

    id: Id
    lane: Annotated[int, msgspec.Meta(ge=-1, le=15)]
    s: Metres
    speed: Speed
    d: Metres = 0.0
    accel: Accel = 0.0
    heading: Angle = 0.0
    length: Size = 5.0
    width: Size = 2.0
    conflict_distance: Metres | None = None


class Road(msgspec.Struct, forbid_unknown_fields=False):
    """The road facts a scenario needs."""

    lane_count: Annotated[int, msgspec.Meta(ge=1, le=16)]
    lane_width: Size = 4.0
    speed_limit: Annotated[float, msgspec.Meta(gt=0.0, le=150.0)] = 30.0
    merge_end_distance: Metres | None = None
    """Merge: distance from the ego's front to the end of the acceleration lane."""


class WorldState(msgspec.Struct, forbid_unknown_fields=False):
    """A snapshot of traffic around one ego vehicle: what the service decides on."""

    request_id: Annotated[str, msgspec.Meta(max_length=128)]
    time: Annotated[float, msgspec.Meta(ge=0.0, le=1e9)]
    scenario: Scenario
    method: str
    ego_id: Id
    vehicles: Annotated[list[Vehicle], msgspec.Meta(min_length=1, max_length=MAX_VEHICLES)]
    road: Road
    schema: str = WORLD_SCHEMA
    params: dict[str, Any] = msgspec.field(default_factory=dict)


class GameInfo(msgspec.Struct):
    """The game the decision was taken in: action labels per player and the payoff array."""

    actions: list[list[str]]
    payoffs: list[Any]


class DecisionMsg(msgspec.Struct, omit_defaults=False):
    """The service's answer for one world state."""

    request_id: str
    ego_id: str
    maneuver: Maneuver
    target_accel: float
    target_speed: float
    target_lane: int
    method: str
    step: str
    players: list[str]
    elapsed_us: float
    game: GameInfo | None = None
    dominant: int | None = None
    pure_ne: list[list[int]] = msgspec.field(default_factory=list)
    joint_probabilities: list[Any] | None = None
    expected_utility: list[float] | None = None
    leakage: float = 0.0
    fallback: bool = False
    schema: str = DECISION_SCHEMA


class ErrorMsg(msgspec.Struct):
    """A structured rejection: a stable ``code``, a readable ``message``, the JSON ``path``."""

    code: str
    message: str
    path: str = "$"
    request_id: str | None = None
    schema: str = ERROR_SCHEMA
