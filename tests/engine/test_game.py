"""Game.create and Game.of_floats: what a valid game looks like, and a readable GameError for every
invalid one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from qgdm_service.engine import Game, GameError


def test_valid_game_keeps_payoffs_shape_and_labels() -> None:
    payoffs = np.arange(12, dtype=float).reshape(3, 2, 2, 1) / 12
    game = Game.create(payoffs, [["Merge", "Decelerate"], ["Accelerate", "Decelerate"], ["Idle"]])
    assert game.n_players == 3
    assert game.shape == (2, 2, 1)
    assert game.actions == (("Merge", "Decelerate"), ("Accelerate", "Decelerate"), ("Idle",))
    np.testing.assert_array_equal(game.payoffs, payoffs)


def test_labels_default_to_a0_a1_per_player() -> None:
    game = Game.create(np.zeros((2, 3, 2)))
    assert game.actions == (("a0", "a1", "a2"), ("a0", "a1"))


def test_payoffs_are_a_read_only_copy() -> None:
    source = np.zeros((2, 2, 2))
    game = Game.create(source)
    source[0, 0, 0] = 5.0
    assert game.payoffs[0, 0, 0] == 0.0
    with pytest.raises(ValueError):
        game.payoffs[0, 0, 0] = 1.0


def test_nested_lists_and_integers_are_accepted() -> None:
    game = Game.create([[[1, 0], [0, 1]], [[0, 1], [1, 0]]])
    assert game.payoffs.dtype == np.float64
    assert game.shape == (2, 2)


def test_one_player_game_is_valid() -> None:
    game = Game.create([[0.2, 0.9, 0.5]])
    assert game.n_players == 1
    assert game.shape == (3,)


@pytest.mark.parametrize(
    ("payoffs", "fragment"),
    [
        (np.zeros((2, 2)), "2 players"),  # 1 action axis for 2 players
        (np.zeros((2, 2, 2, 2)), "3 action axes for 2 players"),
        (np.zeros((3, 2, 2)), "2 action axes for 3 players"),
        (0.5, "expected shape"),
        ([0.1, 0.2], "expected shape"),
    ],
)
def test_wrong_shape_is_refused(payoffs: object, fragment: str) -> None:
    with pytest.raises(GameError, match="payoffs") as err:
        Game.create(payoffs)
    assert fragment in str(err.value)


def test_ragged_payoffs_are_refused() -> None:
    with pytest.raises(GameError, match="payoffs: not a rectangular array of numbers"):
        Game.create([[[1, 0], [0]], [[0, 1], [1, 0]]])


@pytest.mark.parametrize("cell", ["x", "0.5", None])
def test_non_numeric_payoffs_are_refused(cell: object) -> None:
    # A string that looks like a number is still not a number (a JSON typo must not pass).
    with pytest.raises(GameError, match="payoffs"):
        Game.create([[[cell, 0], [0, 1]], [[0, 1], [1, 0]]])


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_payoffs_are_refused(bad: float) -> None:
    payoffs = np.zeros((2, 2, 2))
    payoffs[1, 1, 0] = bad
    with pytest.raises(GameError, match="payoffs: contains NaN or infinity"):
        Game.create(payoffs)


def test_zero_players_is_refused() -> None:
    with pytest.raises(GameError, match=r"payoffs: a game needs at least one player \(n >= 1\)"):
        Game.create(np.zeros((0, 2)))


@pytest.mark.parametrize("shape", [(2, 0, 2), (2, 2, 0), (1, 0)])
def test_player_without_actions_is_refused(shape: tuple[int, ...]) -> None:
    with pytest.raises(GameError, match=r"payoffs: every player needs at least one action"):
        Game.create(np.zeros(shape))


def test_label_lists_must_match_player_count() -> None:
    with pytest.raises(GameError, match="actions: 1 label lists for 2 players"):
        Game.create(np.zeros((2, 2, 2)), [["a", "b"]])
    with pytest.raises(GameError, match="actions: 3 label lists for 2 players"):
        Game.create(np.zeros((2, 2, 2)), [["a", "b"], ["c", "d"], ["e", "f"]])


def test_labels_must_match_action_count_of_each_player() -> None:
    with pytest.raises(GameError, match=r"actions\[1\]: 3 labels for 2 actions of player 1"):
        Game.create(np.zeros((2, 2, 2)), [["a", "b"], ["c", "d", "e"]])
    with pytest.raises(GameError, match=r"actions\[0\]: 1 labels for 3 actions of player 0"):
        Game.create(np.zeros((2, 3, 2)), [["a"], ["c", "d"]])


def test_game_error_is_a_value_error() -> None:
    assert issubclass(GameError, ValueError)


def test_of_floats_keeps_a_contiguous_array_read_only_and_refuses_non_finite_payoffs() -> None:
    payoffs = np.arange(8, dtype=float).reshape(2, 2, 2) / 8
    labels = (("Merge", "Decelerate"), ("Accelerate", "Decelerate"))
    game = Game.of_floats(payoffs, labels)
    assert game.payoffs is payoffs and game.actions == labels
    view = np.arange(8, dtype=float).reshape(4, 2).T.reshape(2, 2, 2)  # not C-contiguous
    assert Game.of_floats(view, labels).payoffs.flags["C_CONTIGUOUS"]
    assert game.shape == Game.create(payoffs, labels).shape == (2, 2)
    with pytest.raises(ValueError):
        game.payoffs[0, 0, 0] = 1.0
    bad = payoffs.copy()
    bad[1, 0, 1] = math.nan
    with pytest.raises(GameError, match="payoffs: contains NaN or infinity"):
        Game.of_floats(bad, labels)
    bad[1, 0, 1] = -math.inf
    with pytest.raises(GameError, match="payoffs: contains NaN or infinity"):
        Game.of_floats(bad, labels)


def test_of_floats_refuses_non_finite_payoffs_of_a_large_game_too() -> None:
    """A game above SMALL_GAME entries is checked by numpy, not on Python floats."""
    large = np.zeros((2, 8, 9))
    labels = (tuple(f"a{j}" for j in range(8)), tuple(f"b{j}" for j in range(9)))
    assert Game.of_floats(large, labels).shape == (8, 9)
    large = large.copy()
    large[1, 7, 8] = math.inf
    with pytest.raises(GameError, match="payoffs: contains NaN or infinity"):
        Game.of_floats(large, labels)
