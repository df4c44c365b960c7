"""The payoff pass of :mod:`.prediction` as compiled loops (numba, the ``fast`` extra), used
when numba is installed: every row's trajectory, then how safe every pair is.

Trajectories: a row holds its acceleration (a two-phase lane changer its entry acceleration
until half the move, then its own), its speed floored at 0, and moves sideways by its share of
the lane change at each sample; a roundabout's approach-road vehicle is on the ring (y = 0)
once its front passes x = 0.

Pairs: a pair is a row j (a player action's trajectory or another vehicle's) and a player row
i of the same game; a pass holds the pairs of its games side by side, a game's in C order over
``(rows, m)``. Per sample ``k`` after the first, a pair that overlaps laterally scores
``expm1(gap / -required)`` (minus the safety of docs/payoffs.md), where ``gap`` is the bumper gap
(0 if they passed through each other since the sample before) and
``required = v * headway + safe_gap + ttc_ref * closing`` with ``v`` the rear vehicle's speed;
the pair keeps its worst (largest) score, a row against itself scores -1. A lane changer
beside a vehicle of its target lane during the lane change scores 0, both ways between two
lane changers.

Why compiled: a game alone has a dozen rows and a few dozen pairs over a handful of samples, so
the same arithmetic in numpy costs some 50 calls whose overhead is most of the pass's time. The
numpy formulation (:mod:`.prediction`) is the reference: the loops do each of its operations in
its order on float64, without fused multiply-adds, and ``expm1`` stays numpy's own (its last
bits differ from the C library's), so every score is bit for bit the same, alone and in a batch
(``tests/world/test_kernels.py``).
"""

from __future__ import annotations

import numba
import numpy as np

from .models.idm import MAX_BRAKE

__all__ = ["pair_ratios", "pair_safety", "profile_safety", "traffic_accels", "trajectories"]

_RATIOS = (
    "Tuple((f8[:, ::1], b1[:, ::1], b1[::1]))"
    "(f8[:, :], f8[:, :], f8[:, :], f8[:], f8[:], f8[:], f8[:], i8[:, :], f8[:, :], i8)"
)
_SAFETY = "f8[::1](f8[:, :], b1[:, :], b1[:], i8[:, :])"
_PROFILES = numba.float64[:, ::1](
    numba.float64[::1],
    numba.types.Array(numba.int64, 3, "A", readonly=True),
    numba.types.Array(numba.int64, 2, "A", readonly=True),
    numba.int64,
)

_TRAFFIC = "f8[::1](f8[:, :], i8, f8[:], f8, f8, f8, f8)"
_READ_ONLY_ROWS = numba.types.Array(numba.float64, 2, "C", readonly=True)
_TRAJECTORIES = numba.types.Tuple([numba.float64[:, ::1]] * 3)(
    numba.float64[:, :], numba.float64[:, :], _READ_ONLY_ROWS, numba.int64[:, :], numba.boolean
)


@numba.njit(_TRAFFIC, cache=True)
def traffic_accels(columns, first, free, s0, headway, a, scale):
    """:func:`.models.idm.traffic_accels` of the frame ``columns`` (``x, y, speed, length,
    width, lane``, ``(6, N)``) from frame vehicle ``first`` on: ``free`` is each vehicle's
    ``1 - (speed / v0) ** delta`` (numpy's power), ``s0``, ``headway``, ``a`` the IDM's and
    ``scale`` its ``2 sqrt(a b)``. The same comparisons as Python's ``max`` and ``min`` there,
    so the same zeros."""
    x, v, length, lane = columns[0], columns[2], columns[3], columns[5]
    # By lane, then along the road, then frame order (stable sorts): a vehicle's leader is next.
    order = np.argsort(x, kind="mergesort")
    order = order[np.argsort(lane[order], kind="mergesort")]
    accel = np.zeros(x.shape[0] - first)
    for n in range(x.shape[0] - 1):
        i, j = order[n], order[n + 1]
        if lane[i] == lane[j] and i >= first:
            speed = v[i]
            gap = x[j] - x[i] - 0.5 * (length[j] + length[i])
            if gap < 0.1:
                gap = 0.1
            push = speed * (headway + (speed - v[j]) / scale)
            if push < 0.0:
                push = 0.0
            pressure = (s0 + push) / gap
            value = a * (free[i] - pressure * pressure)
            if value < -MAX_BRAKE:
                value = -MAX_BRAKE
            if value > 0.0:
                value = 0.0
            accel[i - first] = value
    return accel


@numba.njit(_TRAJECTORIES, cache=True)
def trajectories(columns, motion, samples, games, two_phase):
    """Every row's position, lateral position and speed per sample, ``(K + 1, rows)`` each.

    ``columns``: the rows' ``x, y, speed, length, width, lane`` at the start, ``(6, rows)``;
    ``motion``: per row its acceleration, entry acceleration and lateral move (m) (and its lane
    change, unused here), ``(4, rows)``; ``samples``: per sample its time, the share of a lane
    change done, and the time spent in each phase of a lane change, ``(4, K + 1)`` (without
    ``two_phase``, the acceleration is held the whole time); ``games``: per game, its first row
    and rows (then its player rows, first pair and whether it is a roundabout's).
    """
    count, rows = samples.shape[1], columns.shape[1]
    x = np.empty((count, rows))
    y = np.empty((count, rows))
    v = np.empty((count, rows))
    ring = np.zeros(rows, dtype=np.bool_)
    for game in range(games.shape[0]):
        ring[games[game, 0] : games[game, 0] + games[game, 1]] = games[game, 4] != 0
    for r in range(rows):
        x0, y0, v0, length, lane = (
            columns[0, r],
            columns[1, r],
            columns[2, r],
            columns[3, r],
            columns[5, r],
        )
        accel, entry, lateral = motion[0, r], motion[1, r], motion[2, r]
        first = entry if two_phase else accel
        # When the first phase's braking stops the row (inf: never), as _stop_times says.
        stop = v0 / (-first if -first > 1e-12 else 1e-12) if first < 0.0 else np.inf
        half, rest_half = 0.5 * first, 0.5 * accel
        floor = -accel if -accel > 1e-12 else 1e-12
        for k in range(count):
            held = samples[2, k] if two_phase else samples[0, k]
            te = held if held <= stop else stop
            xk = x0 + te * (half * te + v0)
            vk = first * te + v0
            vk = vk if vk >= 0.0 else 0.0
            if two_phase:
                after = vk / floor if accel < 0.0 else np.inf
                held = samples[3, k]
                te = held if held <= after else after
                xk = xk + te * (rest_half * te + vk)
                vk = accel * te + vk
                vk = vk if vk >= 0.0 else 0.0
            yk = y0 + samples[1, k] * lateral
            if ring[r] and lane < 0.0 and xk + 0.5 * length >= 0.0:
                yk = 0.0
            x[k, r], y[k, r], v[k, r] = xk, yk, vk
    return x, y, v


@numba.njit(_RATIOS, cache=True)
def pair_ratios(x, y, v, length, width, lane, shift, games, constants, during):
    """Per pair and sample after the first: ``gap / -required`` and whether the two overlap
    laterally, ``(K, pairs)``; per pair, whether i is beside j in its target lane during its
    lane change.

    ``x``, ``y``, ``v``: positions and speeds, ``(K + 1, rows)``; ``length``, ``width``,
    ``lane``: per row; ``shift``: per row, the lanes a player row moves (0: none);
    ``games``: per game, its first row, rows, player rows and first pair; ``constants``: per
    game, the safe headway, safe gap and ttc_ref; ``during``: the samples within a lane change.
    """
    samples = x.shape[0]
    last = games.shape[0] - 1
    count = games[last, 3] + games[last, 1] * games[last, 2]
    ratio = np.empty((samples - 1, count))
    overlap = np.empty((samples - 1, count), dtype=np.bool_)
    beside = np.zeros(count, dtype=np.bool_)
    for game in range(games.shape[0]):
        first, rows, m, pair = games[game, 0], games[game, 1], games[game, 2], games[game, 3]
        negative_headway = -constants[game, 0]
        safe_gap, ttc_ref = constants[game, 1], constants[game, 2]
        for row in range(rows):
            j = first + row
            for player in range(m):
                i = first + player
                p = pair + row * m + player
                half_length = 0.5 * (length[j] + length[i])
                half_width = 0.5 * (width[j] + width[i])
                # i's target lane is lane[i] + shift[i] (as Pass.targets says)
                changing = shift[i] != 0.0 and lane[j] == lane[i] + shift[i]
                near = False
                before = x[0, j] - x[0, i]
                was_overlapping = abs(y[0, j] - y[0, i]) < half_width
                if changing and abs(before) < half_length:
                    near = True
                for k in range(1, samples):
                    dx = x[k, j] - x[k, i]
                    distance = abs(dx)
                    crossed = dx * before < 0.0
                    # within the lane change: side by side at sample k, or passed since k - 1
                    if changing and k < during and (distance < half_length or crossed):
                        near = True
                    overlapping = abs(y[k, j] - y[k, i]) < half_width
                    gap = distance - half_length
                    if gap < 0.0:
                        gap = 0.0
                    if crossed and was_overlapping:
                        gap = 0.0
                    v_i, v_j = v[k, i], v[k, j]
                    sign = 1.0 if dx > 0.0 else (-1.0 if dx < 0.0 else 0.0)
                    closing = (v_i - v_j) * sign
                    if not closing > 0.0:
                        closing = 0.0
                    negative = (v_i if dx > 0.0 else v_j) * negative_headway
                    negative -= safe_gap
                    negative -= ttc_ref * closing
                    ratio[k - 1, p] = gap / negative
                    overlap[k - 1, p] = overlapping
                    before, was_overlapping = dx, overlapping
                beside[p] = near
    return ratio, overlap, beside


@numba.njit(_SAFETY, cache=True)
def pair_safety(scores, overlap, beside, games):
    """Per pair, its safety: minus its worst score (``scores``: ``expm1`` of
    :func:`pair_ratios`'s, counted where the pair overlaps, else -1), 1 for a row against
    itself, 0 where a lane changer is beside the other (both ways between two player rows)."""
    samples, count = scores.shape
    safety = np.empty(count)
    for game in range(games.shape[0]):
        rows, m, pair = games[game, 1], games[game, 2], games[game, 3]
        for row in range(rows):
            for player in range(m):
                p = pair + row * m + player
                if row == player:
                    safety[p] = 1.0
                    continue
                worst = -1.0 if not overlap[0, p] else scores[0, p]
                for k in range(1, samples):
                    score = scores[k, p] if overlap[k, p] else -1.0
                    if score > worst:
                        worst = score
                safety[p] = 0.0 if beside[p] else -worst
        for row in range(m):
            for player in range(m):
                if beside[pair + player * m + row]:
                    safety[pair + row * m + player] = 0.0
    return safety


@numba.njit(_PROFILES, cache=True)
def profile_safety(safety, pairs, rows, m):
    """A game alone: each player's safety in each profile, ``(P, n)``, the worst of its pairs
    with the other players' rows of the profile (``pairs``, ``(n, P, n)``) and with every
    other vehicle (the rows past the ``m`` player rows); ``safety``: per pair, ``(rows, m)``
    in C order; ``rows``: each profile's row per player."""
    n, profiles = pairs.shape[0], pairs.shape[1]
    others = safety.shape[0] // m - m
    worst = np.empty((profiles, n))
    for p in range(profiles):
        for i in range(n):
            w = safety[pairs[0, p, i]]
            for j in range(1, n):
                s = safety[pairs[j, p, i]]
                if s < w:
                    w = s
            if others:
                column = rows[p, i]
                for row in range(m, m + others):
                    s = safety[row * m + column]
                    if s < w:
                        w = s
            worst[p, i] = w
    return worst
