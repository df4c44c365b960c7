"""Strict dominance and pure Nash equilibria (steps 1 and 2 of the QGDM paper, Sec. III-C).

Both are exact on any game. Games with at most ``SMALL_GAME`` profiles (all the driving ones)
are checked on Python floats: for them numpy's per-call cost outweighs its speed.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from ..game import SMALL_GAME
from .common import TIE_TOL, profiles


def strictly_dominant(payoffs: np.ndarray, player: int = 0) -> int | None:
    """The action of ``player`` better than each other one, by more than ``TIE_TOL``, against
    every profile of the others, or ``None``. A player's only action is (vacuously) dominant."""
    u = payoffs[0] if player == 0 else np.moveaxis(payoffs[player], player, 0)
    k = u.shape[0]
    if k == 1:
        return 0
    return dominant_row(u.reshape(k, -1).tolist())


def dominant_row(rows: list[list[float]]) -> int | None:
    """:func:`strictly_dominant` of a player whose payoffs a solver already holds as Python
    lists, ``rows[a]``: the payoffs of its action ``a``, one per profile of the others."""
    if len(rows) == 1:
        return 0
    # A dominant action has the strictly largest worst case; check only that candidate.
    mins = list(map(min, rows))
    best = mins.index(max(mins))
    top = rows[best]
    tol = TIE_TOL
    for b, row in enumerate(rows):
        if b != best:
            for x, y in zip(top, row, strict=True):
                if not x - y > tol:
                    return None
    return best


def pure_nash(payoffs: np.ndarray) -> list[tuple[int, ...]]:
    """All pure Nash equilibria, in lexicographic order.

    Weak equilibria count: a deviation must gain more than ``TIE_TOL`` to break one.
    """
    n = payoffs.shape[0]
    shape = payoffs.shape[1:]
    if math.prod(shape) <= SMALL_GAME:
        return pure_nash_on_lists(payoffs.reshape(n, -1).tolist(), shape)
    mask = _best_response_mask(payoffs, 0)
    for i in range(1, n):
        mask &= _best_response_mask(payoffs, i)
    return [tuple(int(a) for a in row) for row in np.argwhere(mask)]


def _best_response_mask(payoffs: np.ndarray, player: int) -> np.ndarray:
    """Boolean array over profiles: is ``player``'s action a best response to the others'?"""
    u = payoffs[player]
    return u >= u.max(axis=player, keepdims=True) - TIE_TOL


@cache
def _deviation_groups(shape: tuple[int, ...]) -> tuple[tuple[tuple[int, ...], ...], ...]:
    """Per player, the flat indices of each set of profiles that differ only in its own action."""
    strides = [math.prod(shape[i + 1 :]) for i in range(len(shape))]
    out = []
    for i, k in enumerate(shape):
        bases = [
            sum(a * st for a, st in zip(prof, strides, strict=True))
            for prof in profiles(shape)
            if prof[i] == 0
        ]
        out.append(tuple(tuple(b + a * strides[i] for a in range(k)) for b in bases))
    return tuple(out)


def pure_nash_on_lists(flat: list[list[float]], shape: tuple[int, ...]) -> list[tuple[int, ...]]:
    """:func:`pure_nash` of a small game whose payoffs a solver already holds as Python lists,
    one flat list (C order) per player (the 2-action closed forms)."""
    ok = [True] * len(flat[0])
    for ui, groups in zip(flat, _deviation_groups(shape), strict=True):
        for group in groups:
            if len(group) == 2:
                a, b = group
                if ui[a] < ui[b] - TIE_TOL:
                    ok[a] = False
                elif ui[b] < ui[a] - TIE_TOL:
                    ok[b] = False
            else:
                top = max(ui[j] for j in group) - TIE_TOL
                for j in group:
                    if ui[j] < top:
                        ok[j] = False
    return [prof for prof, good in zip(profiles(shape), ok, strict=True) if good]
