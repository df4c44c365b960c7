"""The scenarios by name, and the one way a world state becomes a scenario's game.

Adding a scenario: a module next to this one defining ``SCENARIO`` (how to place the vehicles,
who may play, the ego's actions), listed in :data:`SCENARIOS`, and its name in the wire
schema's ``SCENARIOS``.
"""

from __future__ import annotations

from ..frame import Frame
from ..models.idm import resolved_idm
from ..params import Params
from ..schema import WorldState
from ..vetting import ego_index
from . import highway, merge, roundabout
from .base import Columns, ScenarioGame, iv_actions

SCENARIOS = {s.name: s for s in (merge.SCENARIO, roundabout.SCENARIO, highway.SCENARIO)}
"""Every scenario's rules, by its wire name."""


def build_game(state: WorldState, params: Params, keep_speed: bool = False) -> ScenarioGame:
    """Players, feasible actions and frame of ``state``'s scenario (``keep_speed``: COR-MP)."""
    vehicles = state.vehicles
    ego = ego_index(state)  # WorldError unknown_ego
    scenario = SCENARIOS[state.scenario]
    desired = params.desired_speed or state.road.speed_limit
    cap = scenario.default_players if params.players is None else params.players
    columns = Columns.of(vehicles)
    placed = scenario.place(state, params, ego, columns)
    nearness = placed.nearness
    chosen = [i for i in placed.candidates if i != ego]
    if len(chosen) > 1:
        chosen.sort(key=lambda i: (nearness[i], vehicles[i].id))
        chosen = chosen[:cap]
    elif cap == 0:
        chosen = []
    players = {ego, *chosen}
    order = [ego, *chosen, *[i for i in placed.nearby if i not in players]]
    ids = tuple([vehicles[i].id for i in order])
    x, y, speed, length, width = placed.x, placed.y, columns.speed, columns.length, columns.width
    lane = columns.lane
    rows = [(x[i], y[i], speed[i], length[i], width[i], lane[i]) for i in order]
    for obstacle_id, row in placed.obstacles:
        ids = (*ids, obstacle_id)
        rows.append(row)
    frame = Frame.of(ids, rows, state.road.lane_width)
    idm = resolved_idm(params, desired)
    ego_actions = scenario.ego_actions(state, params, frame, idm, placed)
    idle = scenario.iv_idle or keep_speed
    iv = iv_actions(params.accel, params.decel, idle)
    actions = (ego_actions,) + (iv,) * len(chosen)
    iv_labels = tuple([a.label for a in iv])
    labels = (tuple([a.label for a in ego_actions]),) + (iv_labels,) * len(chosen)
    lanes = (scenario.ego_apriori(params), *[vehicles[i].lane for i in chosen])
    return ScenarioGame(
        state.scenario,
        ids[: 1 + len(chosen)],
        actions,
        frame,
        desired,
        placed.urgency,
        lanes,
        placed.entry,
        keep_speed and not scenario.iv_idle,
        state.road.lane_count,
        labels,
    )
