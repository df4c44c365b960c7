"""One pass of the payoffs' prediction (:mod:`.prediction`): the rows of its games gathered as
Python lists (one numpy array each, later), and where each game keeps its rows and pairs among
them (:mod:`.layout`) — a game alone broadcasts its pairs, several take them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .frame import Frame
from .games.base import ScenarioGame
from .layout import Layout, end_to_end, layout_of
from .models.idm import resolved_idm
from .params import IdmParams, Params

Traffic = Callable[[Frame, int, IdmParams], list[float]]
"""The accelerations of a frame's vehicles from a given one on, with an IDM."""

MIN_SAFE_GAP = 0.1
"""Floor of the safe gap, m (keeps the safety score defined at standstill with s0 = 0)."""


class Pass:
    """The rows of the games of one pass, as Python lists (one array each, later)."""

    __slots__ = (
        "accels",
        "alone",
        "constants",
        "entry",
        "frames",
        "games",
        "keys",
        "lateral",
        "layouts",
        "pair_count",
        "pair_rows",
        "player_count",
        "row_count",
        "row_shifts",
        "start_speed",
        "traffic",
        "two_phase",
    )  # fmt: skip

    def __init__(self, two_phase: bool, traffic: Traffic) -> None:
        self.two_phase = two_phase
        self.traffic = traffic
        """How the traffic's accelerations are computed (:func:`.models.idm.traffic_accels`, or
        the compiled loop)."""
        self.layouts: list[tuple[Layout, int, int]] = []
        """Each game's layout, its first pair and first player row in the pass."""
        self.frames: list[np.ndarray] = []
        self.accels: list[float] = []
        self.entry: list[float] = []
        self.lateral: list[float] = []
        self.start_speed: list[float] = []
        self.row_shifts: list[int] = []
        self.constants: list[tuple[float, float, float]] = []
        """Per game: safe headway, safe gap, ttc_ref."""
        self.keys: list[tuple[tuple[int, ...], int]] = []
        """Per game: its layout's shape and frame vehicle count."""
        self.games: list[tuple[int, int, int, int, bool]] = []
        """Per game: its first row, its rows, its player rows, its first pair and whether it is
        a roundabout's."""
        self.pair_count = 0
        self.player_count = 0
        self.row_count = 0
        self.pair_rows: tuple[np.ndarray, np.ndarray] | None = None
        """Several games: the row j and the player row i of every pair (``prepare_pairs``)."""
        self.alone = 0
        """One game: its number of player rows (its pairs are broadcast); several: 0."""

    def add(self, game: ScenarioGame, params: Params) -> None:
        """The rows of ``game``, scored with ``params``, after those already added."""
        f = game.frame
        key = (tuple(map(len, game.actions)), len(f.ids))
        layout = layout_of(*key)
        actions = [a for player in game.actions for a in player]
        m, count = len(actions), len(layout.source_list)
        self.layouts.append((layout, self.pair_count, self.player_count))
        ring = game.scenario == "roundabout"
        self.games.append((self.row_count, count, m, self.pair_count, ring))
        self.keys.append(key)
        self.pair_count += layout.pair_row.size
        self.player_count += m
        self.row_count += count
        self.alone = m if len(self.layouts) == 1 else 0
        speed = f.speed
        self.start_speed += [speed[k] for k in layout.source_list]
        # Traffic (everyone not playing) follows its leader: IDM acceleration from now on.
        others = self.traffic(f, len(game.actions), resolved_idm(params, game.desired_speed))
        self.accels += [a.accel for a in actions] + others
        if self.two_phase:
            self.entry += [a.accel if a.entry_accel is None else a.entry_accel for a in actions]
            self.entry += others
        shifts = [a.lane_shift for a in actions]
        self.row_shifts += shifts + [0] * (count - m)
        self.lateral += [shift * f.lane_width for shift in shifts] + [0.0] * (count - m)
        self.frames.append(f.columns)
        safe_gap = max(params.safe_gap, MIN_SAFE_GAP)
        self.constants.append((params.safe_headway, safe_gap, params.ttc_ref))

    @property
    def ring(self) -> list[bool]:
        """Per game, whether it is a roundabout's (whose approach road joins the ring)."""
        return [game[4] for game in self.games]

    def row_ring(self) -> np.ndarray:
        """Per row, whether it is of a roundabout's game."""
        return np.repeat(self.ring, [game[1] for game in self.games])

    def joined(self, part: str) -> np.ndarray:
        """Layout array ``part`` of every game, end to end, in the pass's numbers."""
        return end_to_end(tuple(self.keys))[part]

    def sides(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``values`` (rows last) of the row j and of the player row i of every pair: a game
        alone broadcasts them to ``(rows, m)``, several take them, one pair after the other."""
        if m := self.alone:
            return values[..., :, None], values[..., None, :m]
        assert self.pair_rows is not None, "prepare_pairs() first"
        row_j, row_i = self.pair_rows
        return values.take(row_j, axis=-1), values.take(row_i, axis=-1)

    def players(self, values: np.ndarray) -> np.ndarray:
        """``values`` (rows last) of every player row."""
        if self.alone:
            return values[..., : self.alone]
        return values.take(self.joined("players"), axis=-1)

    def pair_constants(self) -> Any:
        """Safe headway, safe gap and ttc_ref: floats if the games agree, else per pair."""
        if self.alone or all(c == self.constants[0] for c in self.constants):
            return self.constants[0]
        counts = [layout.pair_row.size for layout, *_ in self.layouts]
        return np.repeat(np.array(self.constants).T, counts, axis=1)

    def prepare_pairs(self) -> None:
        """Index every pair's rows for the numpy formulation (several games only: one alone
        broadcasts)."""
        if not self.alone:
            self.pair_rows = (self.joined("pair_row"), self.joined("pair_player"))

    def pair_index(self, part: str) -> Any:
        """Layout array ``part`` (pair numbers) of every game, in the pass's pair numbers."""
        if len(self.layouts) == 1:
            return getattr(self.layouts[0][0], part)
        return self.joined(part)

    def targets(self, lane: np.ndarray) -> Any:
        """The lane each player row moves to (its lane plus its lane change), NaN if it keeps
        its lane, of every pair's player row i (broadcast or taken as :meth:`sides`); ``lane``:
        each row's lane."""
        lanes = lane.tolist()
        target = np.array(
            [lanes[k] + shift if shift else math.nan for k, shift in enumerate(self.row_shifts)]
        )
        if self.alone:
            return target[: self.alone]
        assert self.pair_rows is not None, "prepare_pairs() first"
        return target.take(self.pair_rows[1])

    def mirror_zeros(self, safety: np.ndarray, beside: np.ndarray) -> None:
        """Zero the safety of a pair of two player rows (j, i) where (i, j) is ``beside`` (both
        ``(rows, m)`` for a game alone, one entry per pair for several)."""
        if m := self.alone:
            np.putmask(safety[:m], beside[:m].T, 0.0)
        else:
            played = self.joined("played")
            safety[played[beside.take(self.joined("mirror"))]] = 0.0
