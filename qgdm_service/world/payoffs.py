"""COR-MP-style payoffs: every player's value of every joint profile, in [0, 1].

The QGDM paper (Sec. III-B) takes each player's utility from COR-MP; docs/payoffs.md writes
out this implementation of it.

Each profile is played out over a short horizon (:mod:`.prediction`, all profiles and, in a
batch, all games at once). Each player is then scored on safety (gap and time-to-collision to
every vehicle it overlaps laterally, worst case over the horizon; a lane change next to a
vehicle of the target lane is a collision), comfort, efficiency, objective and energy,
combined as
``u = S * (w_S + (1 - w_S) * V)`` with ``V`` the weighted mean of the other resources.
The formulas are written out in docs/payoffs.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .games.base import ScenarioGame
from .params import Params
from .prediction import Predicted, predict_many

LATERAL_COMFORT_SHARE = 0.4
"""Share of the comfort score a full lane change costs (the rest is for acceleration)."""


@dataclass(frozen=True, slots=True, eq=False)
class Resources:
    """Each resource per profile and player, shape ``(P, n)``, profiles in C order."""

    safety: np.ndarray
    comfort: np.ndarray
    efficiency: np.ndarray
    objective: np.ndarray
    energy: np.ndarray
    objective_weight: np.ndarray
    """The objective's weight (the ego's grows with urgency)."""
    value: np.ndarray
    """``V``: the weighted mean of comfort, efficiency, objective and energy."""


def _terms(game: ScenarioGame, params: Params, r: Predicted) -> list[tuple[float, ...]]:
    """Per player row of ``game``: comfort, efficiency, objective, energy, w_O and ``V``, from
    its predicted mean speed and progress."""
    lanes = game.frame.lane
    desired = game.desired_speed
    w = params.weights
    w_c, w_e, w_n, w_o = w.comfort, w.efficiency, w.energy, w.objective
    ego_w_o = w_o * (1.0 + params.urgency_gain * game.urgency)
    comfort_accel, energy_power = params.comfort_accel, params.energy_power
    long_share = 1.0 - LATERAL_COMFORT_SHARE
    entry = game.entry_distance
    apriori = game.apriori_lanes
    w_sum = w_c + w_e + w_n  # the denominator's first terms, in its order of summation
    flat = [a for player in game.actions for a in player]
    terms = []
    for i, action, speed, moved in zip(r.owners, flat, r.mean_speed, r.progress, strict=True):
        own_accel, shift = action.accel, action.lane_shift
        comfort = (
            1.0
            - long_share * min(abs(own_accel) / comfort_accel, 1.0)
            - LATERAL_COMFORT_SHARE * min(abs(shift), 1)
        )
        efficiency = 1.0 - min(abs(speed - desired) / desired, 1.0)
        energy = 1.0 - min(max(own_accel, 0.0) * speed / energy_power, 1.0)
        if i == 0 and entry is not None:  # roundabout ego: share of the way to its entry
            objective = min(moved / max(entry, 1e-3), 1.0)
        elif apriori[i] is None:
            objective = 1.0
        else:
            objective = float(lanes[i] + shift == apriori[i])
        weight_o = ego_w_o if i == 0 else w_o
        value = (w_c * comfort + w_e * efficiency + w_n * energy + weight_o * objective) / (
            w_sum + weight_o
        )
        terms.append((comfort, efficiency, objective, energy, weight_o, value))
    return terms


def resources(game: ScenarioGame, params: Params) -> Resources:
    """Every resource of every player in every profile (the terms of :func:`payoff_array`)."""
    (r,) = predict_many([(game, params)])
    per_row = np.array(_terms(game, params, r)).T  # (6, rows)
    return Resources(r.safety, *per_row[:, r.rows])


def payoff_array(game: ScenarioGame, params: Params) -> np.ndarray:
    """The game's payoffs, shape ``(n, k_0, ..., k_{n-1})``, every entry in [0, 1]."""
    (u,) = payoff_arrays([(game, params)])
    return u


def payoff_arrays(items: Sequence[tuple[ScenarioGame, Params]]) -> list[np.ndarray]:
    """:func:`payoff_array` of each ``(game, params)``, computed together: the games sampled
    alike share each numpy pass (a batch's egos), every payoff as if computed alone."""
    predicted = predict_many(items)
    if len(items) == 1:
        ((game, params),), (r,) = items, predicted
        w_s = params.weights.safety
        kept = np.array([w_s + (1.0 - w_s) * term[-1] for term in _terms(game, params, r)])
        return [_payoffs(game, r, kept)]
    kept = _kept_many(items, predicted)
    out, start = [], 0
    for r, (game, _params) in zip(predicted, items, strict=True):
        out.append(_payoffs(game, r, kept[start : start + len(r.owners)]))
        start += len(r.owners)
    return out


def _payoffs(game: ScenarioGame, r: Predicted, kept: np.ndarray) -> np.ndarray:
    """``u = S * kept``, per player and profile, shaped ``(n, k_0, ..., k_{n-1})``."""
    u = r.safety * kept.take(r.rows)
    return u.T.reshape((len(game.actions), *map(len, game.actions)))


def _kept_many(
    items: Sequence[tuple[ScenarioGame, Params]], predicted: list[Predicted]
) -> np.ndarray:
    """``w_S + (1 - w_S) V`` of every player row of every game, end to end: :func:`_terms`'s
    arithmetic on arrays, operation for operation (so bit for bit its floats), for many games
    at once."""
    own_accel: list[float] = []
    shift: list[int] = []
    speed: list[float] = []
    moved: list[float] = []
    weight_o: list[float] = []
    fixed: list[float] = []  # the objective where it is fixed, NaN where it is a share
    divisor: list[float] = []
    per_game: list[tuple[float, ...]] = []
    counts: list[int] = []
    for (game, params), r in zip(items, predicted, strict=True):
        actions = [a for player in game.actions for a in player]
        own_accel += [a.accel for a in actions]
        shift += [a.lane_shift for a in actions]
        speed += r.mean_speed
        moved += r.progress
        w = params.weights
        w_o = w.objective
        ego_w_o = w_o * (1.0 + params.urgency_gain * game.urgency)
        lanes, apriori, entry = game.frame.lane, game.apriori_lanes, game.entry_distance
        weight_o += [ego_w_o if i == 0 else w_o for i in r.owners]
        for i, action in zip(r.owners, actions, strict=True):
            if i == 0 and entry is not None:  # roundabout ego: share of the way to its entry
                fixed.append(math.nan)
                divisor.append(max(entry, 1e-3))
            else:
                lane = apriori[i]
                fixed.append(1.0 if lane is None else float(lanes[i] + action.lane_shift == lane))
                divisor.append(1.0)
        per_game.append(
            (params.comfort_accel, game.desired_speed, params.energy_power, w.comfort,
             w.efficiency, w.energy, w.comfort + w.efficiency + w.energy, w.safety)
        )  # fmt: skip
        counts.append(len(actions))
    constants = np.repeat(np.array(per_game).T, counts, axis=1)
    comfort_accel, desired, energy_power, w_c, w_e, w_n, w_sum, w_s = constants
    accel, lateral, speeds, progress, weight_row, fixed_row, divisor_row = np.array(
        [own_accel, shift, speed, moved, weight_o, fixed, divisor]
    )
    long_share = 1.0 - LATERAL_COMFORT_SHARE
    comfort = (
        1.0
        - long_share * np.minimum(np.abs(accel) / comfort_accel, 1.0)
        - LATERAL_COMFORT_SHARE * np.minimum(np.abs(lateral), 1.0)
    )
    efficiency = 1.0 - np.minimum(np.abs(speeds - desired) / desired, 1.0)
    energy = 1.0 - np.minimum(np.maximum(accel, 0.0) * speeds / energy_power, 1.0)
    share = np.minimum(progress / divisor_row, 1.0)
    objective = np.where(np.isnan(fixed_row), share, fixed_row)
    value = (w_c * comfort + w_e * efficiency + w_n * energy + weight_row * objective) / (
        w_sum + weight_row
    )
    return w_s + (1.0 - w_s) * value
