"""The baselines the QGDM paper compares against, on the same frame as the games.

* ``cor-mp``: the ego alone maximises its own payoff (the same payoff model as the games),
  assuming every IV keeps its speed;
* ``idm``: longitudinal only, the Intelligent Driver Model behind the leader on the ego's path;
* ``mobil`` / ``idm-mobil``: MOBIL lane choice (in a merge: whether to merge into lane 0) with
  IDM longitudinal control. They are one model under the paper's two names (MOBIL in merges,
  IDM+MOBIL on highways); in a roundabout, with no lane to choose, both reduce to IDM.

The models themselves live in :mod:`.models` (the games' actions use the IDM too).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .frame import path_leader
from .games.base import ScenarioGame
from .models.idm import follow_accel, resolved_idm
from .models.mobil import best_lane
from .params import Params
from .payoffs import payoff_array
from .schema import GameInfo

IDLE_BAND = 0.1
"""|IDM acceleration| below this (m/s²) is reported as maneuver ``idle``."""


@dataclass(frozen=True, slots=True)
class Choice:
    """A baseline's decision: maneuver, longitudinal acceleration, lanes moved left."""

    maneuver: str
    accel: float
    lane_shift: int
    game: GameInfo | None = None
    """The game the baseline maximised over (cor-mp), as reported in the decision."""
    expected_utility: list[float] | None = None
    """cor-mp: the ego's utility of each of its actions."""


def cor_mp(payoffs: np.ndarray) -> tuple[int, list[float]]:
    """The ego's best action when every IV keeps its speed (its 'Idle' action, the last).

    ``payoffs`` are those of a game built with ``keep_speed=True``. Returns the action index
    and the ego's payoff of each of its actions; ties go to the lower index.
    """
    n = payoffs.shape[0]
    values = payoffs[0][(slice(None), *([-1] * (n - 1)))]
    return int(np.argmax(values)), values.tolist()


def cor_mp_choice(game: ScenarioGame, params: Params, payoffs: np.ndarray | None = None) -> Choice:
    """COR-MP on ``game`` (built with ``keep_speed=True``): its action and the game played;
    ``payoffs``: the game's, if already computed (``decide_many`` computes a batch's together)."""
    u = payoff_array(game, params) if payoffs is None else payoffs
    index, values = cor_mp(u)
    action = game.actions[0][index]
    return Choice(action.maneuver, action.accel, action.lane_shift, _played_game(game, u), values)


def _played_game(game: ScenarioGame, u: np.ndarray) -> GameInfo:
    """The scenario's game without the 'keep speed' action COR-MP added to the IVs."""
    if not game.extended:
        return GameInfo([list(a) for a in game.labels], u.tolist())
    n = len(game.shape)
    trimmed = u[(slice(None), slice(None), *([slice(0, -1)] * (n - 1)))]
    labels = [list(game.labels[0])] + [list(a[:-1]) for a in game.labels[1:]]
    return GameInfo(labels, trimmed.tolist())


def longitudinal(maneuver_accel: float) -> str:
    """The maneuver name of a purely longitudinal acceleration."""
    if maneuver_accel > IDLE_BAND:
        return "accelerate"
    if maneuver_accel < -IDLE_BAND:
        return "decelerate"
    return "idle"


def idm(game: ScenarioGame, params: Params) -> Choice:
    """IDM behind the leader on the ego's path; never changes lane."""
    ahead = path_leader(game.frame, game.scenario)
    a = follow_accel(game.frame, 0, ahead, resolved_idm(params, game.desired_speed))
    return Choice(longitudinal(a), a, 0)


def mobil(game: ScenarioGame, params: Params) -> Choice:
    """MOBIL lane choice (merge: into lane 0 only) with IDM longitudinal control."""
    if game.scenario == "roundabout":
        return idm(game, params)
    ego_lane = int(game.frame.lane[0])
    model = resolved_idm(params, game.desired_speed)
    candidates = [lane for lane in (ego_lane + 1, ego_lane - 1) if 0 <= lane < game.lane_count]
    lane, accel = best_lane(game.frame, candidates, model, params)
    if lane == ego_lane:
        return Choice(longitudinal(accel), accel, 0)
    shift = lane - ego_lane
    if game.scenario == "merge" and ego_lane < 0:
        name = "merge"
    else:
        name = "lane_left" if shift > 0 else "lane_right"
    return Choice(name, accel, shift)


BASELINES: dict[str, Callable[[ScenarioGame, Params], Choice]] = {
    "cor-mp": cor_mp_choice,
    "idm": idm,
    "mobil": mobil,
    "idm-mobil": mobil,
}
"""Each baseline method's rule, by its name in :mod:`.methods`."""
SCORED_BASELINES: dict[str, Callable[[ScenarioGame, Params, np.ndarray], Choice]] = {
    "cor-mp": cor_mp_choice,
}
"""The baselines that choose on the game's payoffs, by name: ``decide`` computes the payoffs
first (a batch's together, as the game methods') and passes them in."""
