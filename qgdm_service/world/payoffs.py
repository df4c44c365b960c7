"""COR-MP-style payoffs: every player's value of every joint profile, in [0, 1].

The QGDM paper (Sec. III-B) takes each player's utility from COR-MP; docs/payoffs.md writes
out this implementation of it.

Each profile is played out over a short horizon (all profiles at once, numpy): players hold
their action's acceleration (speed floored at 0; a lane changer its entry acceleration until
half the move) and lane change (the lateral profile the front end declares, else a linear move
over ``lane_change_time``); every other nearby vehicle keeps its lane and its speed, or brakes
for its leader (IDM, never speeding up). Each player is then scored on safety (gap and
time-to-collision to every vehicle it overlaps laterally, worst case over the horizon; a lane
change next to a vehicle of the target lane is a collision), comfort, efficiency, objective
and energy, combined as
``u = S * (w_S + (1 - w_S) * V)`` with ``V`` the weighted mean of the other resources.
The formulas are written out in docs/payoffs.md.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from .games.base import ScenarioGame
from .models.idm import resolved_idm, traffic_accels
from .params import Params

LATERAL_COMFORT_SHARE = 0.4
"""Share of the comfort score a full lane change costs (the rest is for acceleration)."""
MIN_SAFE_GAP = 0.1
"""Floor of the safe gap, m (keeps the safety score defined at standstill with s0 = 0)."""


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


@lru_cache(maxsize=256)
def _layout(shape: tuple[int, ...], count: int) -> tuple[Any, ...]:
    """Rows of a game of ``shape`` among ``count`` frame vehicles (players first).

    Returns each row's frame vehicle (``offset_i + a`` is player i's trajectory under its
    action ``a``, then one row per other vehicle), each player row's owner, each profile's
    row per player ``(P, n)`` (profiles in C order), for players j, i and each profile
    the flat index of the pair (row of j, row of i) in a ``(rows, m)`` array, ``(n, P, n)``,
    and ``source`` and ``owner`` as Python lists.
    """
    n = len(shape)
    owner = np.repeat(np.arange(n), shape)
    source = np.concatenate((owner, np.arange(n, count)))
    offsets = np.concatenate(([0], np.cumsum(shape)[:-1]))
    rows = np.indices(shape).reshape(n, -1).T + offsets
    pairs = rows.T[:, :, None] * len(owner) + rows[None, :, :]  # (n_j, P, n_i)
    for array in (source, owner, rows, pairs):
        array.setflags(write=False)
    return source, owner, rows, pairs, source.tolist(), owner.tolist()


@lru_cache(maxsize=64)
def _times(
    horizon: float,
    steps: int,
    lane_change_time: float,
    profile: tuple[tuple[float, float], ...] | None,
) -> tuple[Any, ...]:
    """Sample times ``0..horizon`` and the share of a lane change done at each, as columns
    ``(K+1, 1)``; the time spent in each phase of a lane change (entry: until half the lateral
    move, then the rest); and how many samples fall within the lane change."""
    t = np.linspace(0.0, horizon, steps + 1)
    if profile is None:
        share = np.minimum(t / lane_change_time, 1.0)
        switch, end = 0.5 * lane_change_time, lane_change_time
    else:
        at, done = np.array(profile).T
        share = np.interp(t, at, done)
        switch, end = _half_way(profile), profile[-1][0]
    times = tuple(
        a[:, None] for a in (t, share, np.minimum(t, switch), np.maximum(t - switch, 0.0))
    )
    for array in times:
        array.setflags(write=False)
    return (*times, int(np.count_nonzero(t <= end)))


def _half_way(profile: tuple[tuple[float, float], ...]) -> float:
    """When a lateral profile reaches half the lane (the vehicle is then in its new lane)."""
    for (t0, s0), (t1, s1) in itertools.pairwise(profile):
        if s1 >= 0.5:
            return t0 + (t1 - t0) * (0.5 - s0) / (s1 - s0)
    return profile[-1][0]  # unreachable: a valid profile ends at share 1


@dataclass(frozen=True, slots=True, eq=False)
class _Rows:
    """Safety per profile and player, the other resources per player-action row."""

    safety: np.ndarray  # (P, n): the only resource that depends on the others' actions
    rows: np.ndarray  # (P, n): row of each player's action in each profile
    terms: list[tuple[float, ...]]  # per row: comfort, efficiency, objective, energy, w_O, V


def _score_rows(game: ScenarioGame, params: Params) -> _Rows:
    """Predict one trajectory per player action and per other vehicle; score them."""
    f = game.frame
    layout = _layout(tuple(map(len, game.actions)), len(f.ids))
    source, _owner, rows, pairs, source_list, owner_list = layout
    m = len(owner_list)
    count = len(source_list)
    flat = [a for player in game.actions for a in player]
    columns = f.columns.take(source, axis=1)
    x0, y0, v0, length, _width, lane = columns
    # Per row, in Python floats (one numpy call for all): accelerations, lateral moves, ...
    speed = f.speed
    start_speed = [speed[k] for k in source_list]
    # Traffic (everyone not playing) follows its leader: IDM acceleration from now on.
    others = traffic_accels(f, len(game.actions), resolved_idm(params, game.desired_speed))
    accels = [a.accel for a in flat] + others
    lateral = [a.lane_shift * f.lane_width for a in flat] + [0.0] * (count - m)
    t, share, entry_time, rest_time, during = _times(
        params.horizon, params.steps, params.lane_change_time, params.lane_change_profile
    )
    # Time first, (K+1, R): reductions over time run along the fast axis.
    if any(a.entry_accel is not None for a in flat):
        # Two phases: the entry acceleration until half the lane change, then ``accel``.
        entry = [a.accel if a.entry_accel is None else a.entry_accel for a in flat] + others
        table = np.array(
            [_halves(entry), entry, _stop_times(start_speed, entry), _halves(accels), accels,
             _floors(accels), lateral]
        )  # fmt: skip
        x, v = _advance(x0, v0, table[0:2], table[2], entry_time)
        accel, floor, lateral_move = table[4:7]
        stop = np.where(accel < 0.0, v / floor, np.inf)
        x, v = _advance(x, v, table[3:5], stop, rest_time)
    else:
        table = np.array([_halves(accels), accels, _stop_times(start_speed, accels), lateral])
        x, v = _advance(x0, v0, table[0:2], table[2], t)
        lateral_move = table[3]
    y = y0 + share * lateral_move
    if game.scenario == "roundabout":  # an approach-road vehicle is on the ring past x = 0
        np.putmask(y, (lane < 0.0) & (x + 0.5 * length >= 0.0), 0.0)
    # Half the summed lengths and widths of each (row, player row) pair, (2, R, m).
    half = 0.5 * (columns[3:5, :, None] + columns[3:5, None, :m])
    dx = x[:, :, None] - x[:, None, :m]  # (K+1, R, m): row j ahead of player row i if > 0
    distance = np.abs(dx)
    crossed = dx[1:] * dx[:-1] < 0.0  # (K, R, m): they passed each other between two samples
    safety = _pair_safety(dx, distance, crossed, y, v, half, m, params)  # (R, m)
    shifts = [a.lane_shift for a in flat]
    if any(shifts):
        beside = _alongside(distance[:during], crossed[: during - 1], lane, shifts, half[0])
        np.putmask(safety, beside, 0.0)
        np.putmask(safety[:m], beside[:m].T, 0.0)  # both ways between lane changers
    # Player i's safety in a profile: worst of its row against traffic and the others' rows
    # (a row against itself scores 1; rows of one player never meet in a profile).
    between = safety.take(pairs).min(axis=0)
    if count > m:
        between = np.minimum(between, safety[m:].min(axis=0).take(rows))

    # The other resources depend on a player's own action only: a few floats per row.
    mean_speed = (v[1:, :m].sum(axis=0) / (len(t) - 1)).tolist()
    progress = (x[-1, :m] - x[0, :m]).tolist()
    lanes = lane[:m].tolist()
    desired = game.desired_speed
    w = params.weights
    w_c, w_e, w_n, w_o = w.comfort, w.efficiency, w.energy, w.objective
    ego_w_o = w_o * (1.0 + params.urgency_gain * game.urgency)
    comfort_accel, energy_power = params.comfort_accel, params.energy_power
    long_share = 1.0 - LATERAL_COMFORT_SHARE
    entry = game.entry_distance
    apriori = game.apriori_lanes
    w_sum = w_c + w_e + w_n  # the denominator's first terms, in its order of summation
    terms = []
    for i, action, speed, moved, lane_now in zip(
        owner_list, flat, mean_speed, progress, lanes, strict=True
    ):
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
            objective = float(lane_now + shift == apriori[i])
        weight_o = ego_w_o if i == 0 else w_o
        value = (w_c * comfort + w_e * efficiency + w_n * energy + weight_o * objective) / (
            w_sum + weight_o
        )
        terms.append((comfort, efficiency, objective, energy, weight_o, value))
    return _Rows(between, rows, terms)


def _halves(accels: list[float]) -> list[float]:
    """Half of each acceleration (the ``a / 2`` of ``x0 + t (v0 + a t / 2)``)."""
    return [0.5 * a for a in accels]


def _floors(accels: list[float]) -> list[float]:
    """The braking rate each stopping time divides by (never 0)."""
    return [max(-a, 1e-12) for a in accels]


def _stop_times(speeds: list[float], accels: list[float]) -> list[float]:
    """When each row, braking from ``speeds`` with ``accels``, stops (inf: never)."""
    return [
        v / max(-a, 1e-12) if a < 0.0 else math.inf for v, a in zip(speeds, accels, strict=True)
    ]


def _advance(
    x0: np.ndarray, v0: np.ndarray, rates: np.ndarray, stop: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Position and speed after holding an acceleration for ``t`` from ``(x0, v0)`` (speed >= 0);
    ``rates`` is half the acceleration and the acceleration, ``(2, R)``, ``stop`` the time each
    row would stop braking. Both rates in one product: ``v0 + a t / 2`` and ``v0 + a t``."""
    te = np.minimum(t, stop)  # time spent moving
    speeds = rates[:, None, :] * te
    speeds += v0
    return x0 + te * speeds[0], np.maximum(speeds[1], 0.0)


def _pair_safety(
    dx: np.ndarray,
    distance: np.ndarray,
    crossed: np.ndarray,
    y: np.ndarray,
    v: np.ndarray,
    half: np.ndarray,
    m: int,
    params: Params,
) -> np.ndarray:
    """Worst pair score over the horizon of every row against each player row ``(R, m)``.

    ``dx``: each row's position minus each player row's, per sample, ``distance`` its absolute
    value; ``crossed``: whether they
    passed each other between two samples; ``half``: half the summed lengths and widths of each
    pair. Vehicles not overlapping laterally score 1, and so does a row against itself.
    """
    overlap = np.abs(y[:, :, None] - y[:, None, :m]) < half[1]
    later = dx[1:]
    gap = np.maximum(distance[1:] - half[0], 0.0)
    # Passing through each other between two samples is a collision too.
    np.putmask(gap, crossed & overlap[:-1], 0.0)
    v_j = v[1:, :, None]
    v_i = v[1:, None, :m]
    closing = np.maximum((v_i - v_j) * np.sign(later), 0.0)  # > 0: they approach each other
    # The headway is the rear vehicle's: pulling away from a stopped follower costs nothing.
    # ``-required``, so that the score is ``-expm1(gap / -required)`` with one negation less.
    negative = np.where(later > 0.0, v_i, v_j) * -params.safe_headway
    negative -= max(params.safe_gap, MIN_SAFE_GAP)
    negative -= params.ttc_ref * closing
    worst = np.where(overlap[1:], np.expm1(gap / negative), -1.0).max(axis=0)
    worst.reshape(-1)[: m * m : m + 1] = -1.0  # each player row against itself
    return np.negative(worst, out=worst)


def _alongside(
    distance: np.ndarray,
    crossed: np.ndarray,
    lane: np.ndarray,
    shifts: list[int],
    half_length: np.ndarray,
) -> np.ndarray:
    """Which rows each lane changer (player row) is beside in its target lane during the lane
    change, ``(R, m)``: rows starting in its target lane whose lengths overlap its own at a
    sample (``distance``, the samples within the lane change) or that pass it between two
    (``crossed``). Such a pair scores 0, both ways.

    However fast the front end moves a vehicle sideways, and however it turns it, a lane
    change next to a vehicle of the target lane is a collision.
    """
    lanes = lane.tolist()
    target = [lanes[i] + shift if shift else math.nan for i, shift in enumerate(shifts)]
    beside = distance < half_length
    beside[:-1] |= crossed  # one reduction over the samples for both
    beside = beside.any(axis=0)
    beside &= lane[:, None] == target  # NaN: a row that keeps its lane is beside nobody
    return beside


def resources(game: ScenarioGame, params: Params) -> Resources:
    """Every resource of every player in every profile (the terms of :func:`payoff_array`)."""
    r = _score_rows(game, params)
    per_row = np.array(r.terms).T  # (6, rows)
    return Resources(r.safety, *per_row[:, r.rows])


def payoff_array(game: ScenarioGame, params: Params) -> np.ndarray:
    """The game's payoffs, shape ``(n, k_0, ..., k_{n-1})``, every entry in [0, 1]."""
    r = _score_rows(game, params)
    w_s = params.weights.safety
    kept = np.array([w_s + (1.0 - w_s) * term[-1] for term in r.terms])
    u = r.safety * kept.take(r.rows)
    return u.T.reshape((len(game.actions), *(len(a) for a in game.actions)))
