"""Where a game keeps its rows and pairs in the payoffs' prediction (:mod:`.prediction`): alone,
and end to end with the other games of a pass.

A game's rows are one per player action (player i's trajectory under action ``a``), then one
per other nearby vehicle; its pairs one per (row j, player row i), in C order over
``(rows, m)``, so the pairs of two player rows come first.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass(frozen=True, slots=True, eq=False)
class Layout:
    """Where a game of a given shape, among a given number of frame vehicles, keeps its rows
    and pairs."""

    source: np.ndarray  # each row's frame vehicle
    source_list: list[int]
    owner_list: list[int]  # each player row's player
    rows: np.ndarray  # (P, n): each profile's row per player (profiles in C order)
    pairs: np.ndarray  # (n_j, P, n_i): the pair (row of j, row of i) of each profile
    pair_row: np.ndarray  # each pair's row j
    pair_player: np.ndarray  # each pair's player row i
    players: np.ndarray  # the player rows
    selves: np.ndarray  # the pair of each player row with itself
    self_slice: slice  # the same, as a slice
    played: np.ndarray  # the pairs of two player rows (j, i)
    mirror: np.ndarray  # for each of those, the pair (i, j)


@lru_cache(maxsize=256)
def layout_of(shape: tuple[int, ...], count: int) -> Layout:
    """The rows and pairs of a game of ``shape`` among ``count`` frame vehicles (players
    first)."""
    n = len(shape)
    owner = np.repeat(np.arange(n), shape)
    source = np.concatenate((owner, np.arange(n, count)))
    m, r = len(owner), len(source)
    offsets = np.concatenate(([0], np.cumsum(shape)[:-1]))
    rows = np.indices(shape).reshape(n, -1).T + offsets
    pairs = rows.T[:, :, None] * m + rows[None, :, :]  # (n_j, P, n_i)
    pair_row, pair_player = np.divmod(np.arange(r * m), m)
    players = np.arange(m)
    mirror = pair_player[: m * m] * m + pair_row[: m * m]
    arrays = (rows, pairs, pair_row, pair_player, players, players * (m + 1), np.arange(m * m))
    for array in (source, *arrays, mirror):
        array.setflags(write=False)
    return Layout(
        source, source.tolist(), owner.tolist(), *arrays[:6], slice(0, m * m, m + 1), *arrays[6:],
        mirror,
    )  # fmt: skip


NUMBERED_BY = {
    "source": "vehicles",
    "pair_row": "rows",
    "pair_player": "rows",
    "players": "rows",
    "selves": "pairs",
    "played": "pairs",
    "mirror": "pairs",
}
"""Each layout array that numbers something, and what: frame vehicles, rows or pairs."""


@lru_cache(maxsize=256)
def end_to_end(keys: tuple[tuple[tuple[int, ...], int], ...]) -> dict[str, np.ndarray]:
    """The layout arrays of the games of ``keys`` (shape, frame vehicles) end to end, each game's
    numbers offset by the vehicles, rows or pairs of the games before it (a pass of games
    laid out alike, as a batch of one step often is, reuses them)."""
    layouts = [layout_of(*key) for key in keys]
    sizes = {
        "vehicles": [count for _shape, count in keys],
        "rows": [len(layout.source_list) for layout in layouts],
        "pairs": [layout.pair_row.size for layout in layouts],
    }
    starts = {k: list(itertools.accumulate(v[:-1], initial=0)) for k, v in sizes.items()}
    out = {}
    for part, numbered in NUMBERED_BY.items():
        parts = [getattr(layout, part) for layout in layouts]
        offsets = np.repeat(np.array(starts[numbered]), [p.size for p in parts])
        out[part] = np.concatenate(parts) + offsets
        out[part].setflags(write=False)
    return out
