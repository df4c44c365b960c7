"""Where every player action and every nearby vehicle goes over the horizon, and how safe each
pair of them is: the part of the payoffs (:mod:`.payoffs`) that needs numpy, for many games at
once.

Players hold their action's acceleration (speed floored at 0; a lane changer its entry
acceleration until half the move) and lane change (the lateral profile the front end declares,
else a linear move over ``lane_change_time``); every other nearby vehicle keeps its lane and its
speed, or brakes for its leader (IDM, never speeding up). A pair (a row j, a player row i) is
scored on its gap and time-to-collision while they overlap laterally, worst case over the
horizon; a lane change next to a vehicle of the target lane is a collision. docs/payoffs.md
writes the formulas out.

Games whose parameters sample time alike share each numpy call (a batch's egos): their rows go
side by side through the same elementwise arithmetic and reductions along time, so every value
is bit for bit the one the game alone gets (a game alone broadcasts its pairs instead of taking
them: the same values, fewer calls).

With numba installed (the ``fast`` extra) the trajectories and the pairs' scores come from the
compiled loops of :mod:`.kernels` instead, to the same bits (``tests/world/test_kernels.py``):
a game alone has too few rows and pairs for numpy's cost per call to pay off.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from types import ModuleType
from typing import Any

import numpy as np

from ..engine.compiled import import_compiled
from .frame import Frame
from .games.base import ScenarioGame
from .models.idm import traffic_accels
from .params import IdmParams, Params, lane_change_phases
from .passes import Pass

_compiled: ModuleType | bool | None = None
"""The compiled loops (:mod:`.kernels`) once loaded, False without numba, None: not
looked for yet."""


def load_compiled() -> float:
    """Load the compiled loops (:mod:`.kernels`) if numba is installed and this process has
    not yet; the seconds it took, 0 once done. Importing numba and the kernels' cache takes
    about half a second and 130 MB (compiling them, on a machine's first run, a second or two):
    only a process that computes payoffs pays it, once, and it is no request's own cost
    (:func:`.decide.decide`)."""
    global _compiled
    if _compiled is not None:
        return 0.0
    _compiled, seconds = import_compiled(".kernels", __package__)  # False: no numba
    return seconds


@lru_cache(maxsize=64)
def _times(
    horizon: float,
    steps: int,
    lane_change_time: float,
    profile: tuple[tuple[float, float], ...] | None,
) -> tuple[Any, ...]:
    """Sample times ``0..horizon`` and the share of a lane change done at each, as columns
    ``(K+1, 1)``; the time spent in each phase of a lane change (entry: until half the lateral
    move, then the rest); the same four as rows ``(4, K+1)`` (the compiled trajectories'); and
    how many samples fall within the lane change."""
    t = np.linspace(0.0, horizon, steps + 1)
    if profile is None:
        share = np.minimum(t / lane_change_time, 1.0)
    else:
        at, done = np.array(profile).T
        share = np.interp(t, at, done)
    switch, end = lane_change_phases(lane_change_time, profile)
    rows = np.array([t, share, np.minimum(t, switch), np.maximum(t - switch, 0.0)])
    times = (*(row[:, None] for row in rows), rows)
    for array in times:
        array.setflags(write=False)
    return (*times, int(np.count_nonzero(t <= end)))


@dataclass(frozen=True, slots=True, eq=False)
class Predicted:
    """One game's prediction: safety per profile and player, and per player-action row what
    the other resources need."""

    safety: np.ndarray  # (P, n): the only resource that depends on the others' actions
    rows: np.ndarray  # (P, n): row of each player's action in each profile
    owners: list[int]  # per player row: its player
    mean_speed: list[float]  # per player row: mean speed over the samples after the first
    progress: list[float]  # per player row: distance covered over the horizon


PASS_ELEMENTS = 8192
"""At most this many (pair, sample) entries per pass: beyond, each array of the pass outgrows
the CPU's fast caches and a pass costs more per game than two smaller ones."""


def predict_many(items: Sequence[tuple[ScenarioGame, Params]]) -> list[Predicted]:
    """The prediction of each ``(game, params)``, in order: one :func:`_predict_pass` per set of
    games sampled alike, of at most ``PASS_ELEMENTS`` entries."""
    if len(items) == 1:
        return _predict_pass(list(items), _two_phase(items[0][0]))
    passes: dict[tuple[Any, ...], list[list[int]]] = {}
    filled: dict[tuple[Any, ...], int] = {}
    for index, (game, params) in enumerate(items):
        key = (
            params.horizon,
            params.steps,
            params.lane_change_time,
            params.lane_change_profile,
            _two_phase(game),
        )
        m, n = sum(map(len, game.actions)), len(game.actions)
        entries = m * (m + len(game.frame.ids) - n) * (params.steps + 1)
        chunks = passes.setdefault(key, [[]])
        if chunks[-1] and filled[key] + entries > PASS_ELEMENTS:
            chunks.append([])
            filled[key] = 0
        chunks[-1].append(index)
        filled[key] = filled.get(key, 0) + entries
    scored: dict[int, Predicted] = {}
    for key, chunks in passes.items():
        for chunk in chunks:
            rows = _predict_pass([items[i] for i in chunk], key[-1])
            scored.update(zip(chunk, rows, strict=True))
    return [scored[i] for i in range(len(items))]


def _two_phase(game: ScenarioGame) -> bool:
    """Whether any action of ``game`` has an entry acceleration (a two-phase lane change)."""
    return any(a.entry_accel is not None for player in game.actions for a in player)


def _predict_pass(items: list[tuple[ScenarioGame, Params]], two_phase: bool) -> list[Predicted]:
    """Predict one trajectory per player action and per other vehicle of every game; score
    them. The games share their sample times (and ``two_phase``: whether actions have an entry
    acceleration), so their rows go side by side through the same arithmetic, elementwise or
    reduced along time: each value is bit for bit the one its game scored alone gets."""
    params = items[0][1]
    t, share, entry_time, rest_time, samples, during = _times(
        params.horizon, params.steps, params.lane_change_time, params.lane_change_profile
    )
    if _compiled is None:
        load_compiled()
    g = Pass(two_phase, _fastest_traffic if _compiled else traffic_accels)
    for game, game_params in items:
        g.add(game, game_params)
    if len(items) == 1:
        columns = g.frames[0].take(g.layouts[0][0].source, axis=1)
    else:
        columns = np.concatenate(g.frames, axis=1).take(g.joined("source"), axis=1)
    # Player i's safety in a profile: worst of its row against traffic and the others' rows
    # (a row against itself scores 1; rows of one player never meet in a profile).
    if _compiled:
        x, y, v, between = _compiled_pass(columns, g, samples, during)
    else:
        x, y, v = _numpy_trajectories(columns, g, t, share, entry_time, rest_time)
        between = _between(_numpy_safety(x, y, v, columns, during, g), g)

    # What the other resources need: they depend on a player's own action only.
    speeds = (g.players(v[1:]).sum(axis=0) / (len(t) - 1)).tolist()
    moved = (g.players(x[-1]) - g.players(x[0])).tolist()
    return [
        Predicted(b, layout.rows, layout.owner_list, speeds[p : p + len(layout.owner_list)],
                  moved[p : p + len(layout.owner_list)])
        for b, (layout, _pair, p) in zip(between, g.layouts, strict=True)
    ]  # fmt: skip


def _numpy_trajectories(
    columns: np.ndarray,
    g: Pass,
    t: np.ndarray,
    share: np.ndarray,
    entry_time: np.ndarray,
    rest_time: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every row's position, lateral position and speed per sample, ``(K + 1, rows)``, in numpy
    calls (time first: reductions over time run along the fast axis)."""
    x0, y0, v0, length, _width, lane = columns
    accels, entry, start_speed = g.accels, g.entry, g.start_speed
    if g.two_phase:
        # Two phases: the entry acceleration until half the lane change, then ``accel``.
        table = np.array(
            [_halves(entry), entry, _stop_times(start_speed, entry), _halves(accels), accels,
             _floors(accels), g.lateral]
        )  # fmt: skip
        x, v = _advance(x0, v0, table[0:2], table[2], entry_time)
        accel, floor, lateral_move = table[4:7]
        stop = np.where(accel < 0.0, v / floor, np.inf)
        x, v = _advance(x, v, table[3:5], stop, rest_time)
    else:
        table = np.array([_halves(accels), accels, _stop_times(start_speed, accels), g.lateral])
        x, v = _advance(x0, v0, table[0:2], table[2], t)
        lateral_move = table[3]
    y = y0 + share * lateral_move
    if any(g.ring):  # a roundabout's approach-road vehicle is on the ring past x = 0
        on_ring = (lane < 0.0) & (x + 0.5 * length >= 0.0)
        if not all(g.ring):
            on_ring &= g.row_ring()
        np.putmask(y, on_ring, 0.0)
    return x, y, v


def _compiled_pass(
    columns: np.ndarray, g: Pass, samples: np.ndarray, during: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[np.ndarray]]:
    """The trajectories (``x``, ``y``, ``v``) and each game's players' safety per profile
    (:func:`_between`) from the compiled loops of :mod:`.kernels`."""
    assert isinstance(_compiled, ModuleType), "load_compiled() first"
    games = np.array(g.games, dtype=np.int64)
    entry = g.entry if g.two_phase else g.accels
    motion = np.array([g.accels, entry, g.lateral, g.row_shifts])
    x, y, v = _compiled.trajectories(columns, motion, samples, games, g.two_phase)
    constants = np.array(g.constants, dtype=np.float64)
    _x0, _y0, _v0, length, width, lane = columns
    ratio, overlap, beside = _compiled.pair_ratios(
        x, y, v, length, width, lane, motion[3], games, constants, during
    )
    safety = _compiled.pair_safety(np.expm1(ratio), overlap, beside, games)
    if m := g.alone:
        layout = g.layouts[0][0]
        return x, y, v, [_compiled.profile_safety(safety, layout.pairs, layout.rows, m)]
    return x, y, v, _between(safety, g)


COMPILED_TRAFFIC_FROM = 2
"""Frames with at least this many vehicles of traffic (not playing) brake them in the compiled
loop, others in the Python loop, which costs less there. Measured on the examples' frames: the
Python loop 1.4-1.6 µs with one vehicle of traffic or none, 4.4 with two that follow one
another (its numpy power call), 9.3 with ten; the compiled call 3.1-3.4 µs whatever the frame.
The two agree bit for bit."""


def _fastest_traffic(frame: Frame, first: int, idm: IdmParams) -> list[float]:
    """The traffic's accelerations from whichever loop costs less for this frame."""
    if len(frame.ids) - first < COMPILED_TRAFFIC_FROM:
        return traffic_accels(frame, first, idm)
    return _compiled_traffic(frame, first, idm)


def _compiled_traffic(frame: Frame, first: int, idm: IdmParams) -> list[float]:
    """:func:`.models.idm.traffic_accels` from the compiled loop (numpy's power first, on every
    frame vehicle: an elementwise function, so each value is the one it gets alone)."""
    assert isinstance(_compiled, ModuleType), "load_compiled() first"
    free = 1.0 - (frame.columns[2] / idm.v0) ** idm.delta
    scale = 2.0 * math.sqrt(idm.a * idm.b)
    accels = _compiled.traffic_accels(frame.columns, first, free, idm.s0, idm.T, idm.a, scale)
    return accels.tolist()


def _numpy_safety(
    x: np.ndarray, y: np.ndarray, v: np.ndarray, columns: np.ndarray, during: int, g: Pass
) -> np.ndarray:
    """Every pair's safety in numpy calls: ``(rows, m)`` for a game alone (its pairs
    broadcast), else one per pair (taken)."""
    # Every pair (row j, player row i) of a game: j's position minus i's, > 0 if j is ahead.
    g.prepare_pairs()
    x_j, x_i = g.sides(x)
    dx = x_j - x_i
    distance = np.abs(dx)
    crossed = dx[1:] * dx[:-1] < 0.0  # (K, pairs): they passed each other between two samples
    size_j, size_i = g.sides(columns[3:5])
    half = 0.5 * (size_j + size_i)  # half the summed lengths and widths
    worst = _pair_worst(dx, distance, crossed, g.sides(y), g.sides(v[1:]), half, g)
    worst.reshape(-1)[
        g.pair_index("self_slice" if g.alone else "selves")
    ] = -1.0  # a row against itself scores 1
    safety = np.negative(worst, out=worst)
    if any(g.row_shifts):
        lane = columns[5]
        lane_j, _lane_i = g.sides(lane)
        beside = _alongside(
            distance[:during], crossed[: during - 1], lane_j, g.targets(lane), half[0]
        )
        np.putmask(safety, beside, 0.0)
        g.mirror_zeros(safety, beside)  # both ways between lane changers
    return safety


def _between(safety: np.ndarray, g: Pass) -> list[np.ndarray]:
    """Per game, ``(P, n)``: each player's worst pair safety in each profile (``safety``: per
    pair, ``(rows, m)`` for a game alone); games laid out alike are reduced together."""
    if m := g.alone:
        layout = g.layouts[0][0]
        worst = safety.take(layout.pairs).min(axis=0)  # safety: (rows, m)
        if len(layout.source_list) > m:
            worst = np.minimum(worst, safety[m:].min(axis=0).take(layout.rows))
        return [worst]
    alike: dict[tuple[tuple[int, ...], int], list[int]] = {}
    for index, key in enumerate(g.keys):
        alike.setdefault(key, []).append(index)
    out: list[np.ndarray] = [safety] * len(g.keys)
    for indices in alike.values():
        layout = g.layouts[indices[0]][0]
        m, size = len(layout.owner_list), layout.pair_row.size
        starts = np.array([g.layouts[i][1] for i in indices])
        blocks = safety.take(starts[:, None] + np.arange(size))
        worst = blocks.take(layout.pairs, axis=1).min(axis=1)  # (games, P, n)
        if len(layout.source_list) > m:
            traffic = blocks.reshape(len(indices), -1, m)[:, m:].min(axis=1)
            worst = np.minimum(worst, traffic.take(layout.rows, axis=1))
        for i, w in zip(indices, worst, strict=True):
            out[i] = w
    return out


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


def _pair_worst(
    dx: np.ndarray,
    distance: np.ndarray,
    crossed: np.ndarray,
    y: tuple[np.ndarray, np.ndarray],
    v: tuple[np.ndarray, np.ndarray],
    half: np.ndarray,
    g: Pass,
) -> np.ndarray:
    """Minus the worst score over the horizon of every pair (row j, player row i).

    ``dx``: j's position minus i's, per sample, ``distance`` its absolute value; ``crossed``:
    whether they passed each other between two samples; ``y``: the lateral positions of j and
    i, per sample, ``v`` their speeds after the first sample; ``half``: half the summed lengths
    and widths. Vehicles not overlapping laterally score 1 (-1 here).
    """
    headway, safe_gap, ttc_ref = g.pair_constants()
    y_j, y_i = y
    v_j, v_i = v
    overlap = np.abs(y_j - y_i) < half[1]
    later = dx[1:]
    gap = np.maximum(distance[1:] - half[0], 0.0)
    # Passing through each other between two samples is a collision too.
    np.putmask(gap, crossed & overlap[:-1], 0.0)
    closing = np.maximum((v_i - v_j) * np.sign(later), 0.0)  # > 0: they approach each other
    # The headway is the rear vehicle's: pulling away from a stopped follower costs nothing.
    # ``-required``, so that the score is ``-expm1(gap / -required)`` with one negation less.
    negative = np.where(later > 0.0, v_i, v_j) * -headway
    negative -= safe_gap
    negative -= ttc_ref * closing
    return np.where(overlap[1:], np.expm1(gap / negative), -1.0).max(axis=0)


def _alongside(
    distance: np.ndarray,
    crossed: np.ndarray,
    lane_j: np.ndarray,
    target_i: np.ndarray,
    half_length: np.ndarray,
) -> np.ndarray:
    """Which rows j each lane changer (player row i) is beside in its target lane during the
    lane change: rows starting in its target lane (``lane_j == target_i``; NaN: no lane
    change) whose lengths overlap its own at a sample (``distance``, the samples within the
    lane change) or that pass it between two (``crossed``). Such a pair scores 0, both ways.

    However fast the front end moves a vehicle sideways, and however it turns it, a lane
    change next to a vehicle of the target lane is a collision.
    """
    beside = distance < half_length
    beside[:-1] |= crossed  # one reduction over the samples for both
    beside = beside.any(axis=0)
    beside &= lane_j == target_i
    return beside
