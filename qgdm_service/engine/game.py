"""The normal-form game: players, labelled actions and one payoff array.

Player 0 is always the ego vehicle. ``payoffs[i][a_0]...[a_{n-1}]`` is player i's payoff for the
joint profile ``(a_0, ..., a_{n-1})``; the array has shape ``(n, k_0, ..., k_{n-1})``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

SMALL_GAME = 64
"""Games with at most this many profiles (all the driving ones) are solved on Python floats:
for them numpy's per-call cost outweighs its speed."""


class GameError(ValueError):
    """A game (or a solver option) that cannot be solved; the message names the problem."""


@dataclass(frozen=True, slots=True, eq=False)
class Game:
    """An n-player normal-form game with labelled actions (player 0 = ego)."""

    payoffs: np.ndarray
    actions: tuple[tuple[str, ...], ...]

    @classmethod
    def create(
        cls,
        payoffs: object,
        actions: Sequence[Sequence[str]] | None = None,
    ) -> Game:
        """Validate and build a game; labels default to ``"a0", "a1", ...`` per player."""
        try:
            raw = np.asarray(payoffs)
            if raw.dtype.kind not in "iuf":  # strings, booleans, None, ragged lists
                raise ValueError(f"entries of type {raw.dtype}")
            u = np.array(raw, dtype=float)
        except (TypeError, ValueError) as exc:
            raise GameError(f"payoffs: not a rectangular array of numbers ({exc})") from None
        if u.ndim < 2:
            raise GameError(
                f"payoffs: expected shape (n, k_0, ..., k_(n-1)) with n >= 1, got {u.shape}"
            )
        n = u.shape[0]
        if n < 1:
            raise GameError("payoffs: a game needs at least one player (n >= 1)")
        if u.ndim != n + 1:
            raise GameError(
                f"payoffs: shape {u.shape} has {u.ndim - 1} action axes for {n} players;"
                f" expected (n, k_0, ..., k_(n-1)) = ({n}, ...{n} axes)"
            )
        if any(k < 1 for k in u.shape[1:]):
            raise GameError(
                f"payoffs: every player needs at least one action (k_i >= 1), got {u.shape}"
            )
        if not np.isfinite(u).all():
            raise GameError("payoffs: contains NaN or infinity")
        shape = u.shape[1:]
        if actions is None:
            labels = tuple(tuple(f"a{j}" for j in range(k)) for k in shape)
        else:
            labels = tuple(tuple(str(a) for a in player) for player in actions)
            if len(labels) != n:
                raise GameError(f"actions: {len(labels)} label lists for {n} players")
            for i, (player, k) in enumerate(zip(labels, shape, strict=True)):
                if len(player) != k:
                    raise GameError(
                        f"actions[{i}]: {len(player)} labels for {k} actions of player {i}"
                    )
        u.setflags(write=False)
        return cls(u, labels)

    @classmethod
    def of_floats(cls, payoffs: np.ndarray, actions: tuple[tuple[str, ...], ...]) -> Game:
        """A game from a float array already shaped ``(n, k_0, ..., k_{n-1})`` and one label
        tuple per player to match, as a caller that builds both itself holds them (``decide``):
        only finiteness is checked, the rest holds by construction. The array is made
        read-only, copied only if it is not C-contiguous (as :meth:`create` leaves it)."""
        u = np.ascontiguousarray(payoffs)
        # A small array is checked faster on Python floats than by numpy's isfinite + all.
        if not (
            all(map(math.isfinite, u.ravel().tolist()))
            if u.size <= SMALL_GAME
            else np.isfinite(u).all()
        ):
            raise GameError("payoffs: contains NaN or infinity")
        u.setflags(write=False)
        return cls(u, actions)

    @property
    def n_players(self) -> int:
        return self.payoffs.shape[0]

    @property
    def shape(self) -> tuple[int, ...]:
        """Number of actions per player, ``(k_0, ..., k_{n-1})``."""
        return self.payoffs.shape[1:]
