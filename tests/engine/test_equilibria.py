"""Dominance, pure and mixed Nash equilibria against brute force, hand-solved games and theory."""

from __future__ import annotations

from itertools import combinations, product

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from qgdm_service.engine import (
    MixedEquilibrium,
    mixed_nash,
    pure_nash,
    regret,
    select_cg_ms,
    strictly_dominant,
)
from qgdm_service.engine.equilibria import cg_ms_joint

TIE = 1e-12  # the engine's tie tolerance for payoff differences


# --------------------------------------------------------------------------- brute-force oracles


def brute_dominant(u: np.ndarray, player: int) -> int | None:
    """The action of ``player`` that beats every other one by more than TIE at every profile."""
    k = u.shape[1 + player]
    for a in range(k):
        if all(
            u[(player, *profile)] - u[(player, *profile[:player], b, *profile[player + 1 :])] > TIE
            for profile in np.ndindex(*u.shape[1:])
            if profile[player] == a
            for b in range(k)
            if b != a
        ):
            return a
    return None


def brute_pure_nash(u: np.ndarray) -> list[tuple[int, ...]]:
    """Profiles where no player gains more than TIE by a unilateral deviation."""
    shape = u.shape[1:]
    found = []
    for profile in product(*(range(k) for k in shape)):
        stable = all(
            u[(i, *profile[:i], b, *profile[i + 1 :])] <= u[(i, *profile)] + TIE
            for i in range(len(shape))
            for b in range(shape[i])
        )
        if stable:
            found.append(profile)
    return found


def action_payoffs(u: np.ndarray, strategies: tuple[np.ndarray, ...], player: int) -> np.ndarray:
    """Expected payoff of each pure action of ``player`` against the others' mixtures."""
    values = np.zeros(u.shape[1 + player])
    for profile in np.ndindex(*u.shape[1:]):
        weight = np.prod(
            [s[a] for j, (s, a) in enumerate(zip(strategies, profile, strict=True)) if j != player]
        )
        values[profile[player]] += weight * u[(player, *profile)]
    return values


def brute_regret(u: np.ndarray, strategies: tuple[np.ndarray, ...]) -> float:
    """Largest gain of a unilateral deviation to a pure action, over all players."""
    return max(
        float(action_payoffs(u, strategies, i).max() - action_payoffs(u, strategies, i) @ s)
        for i, s in enumerate(strategies)
    )


def indifference_strategy(block: np.ndarray) -> np.ndarray | None:
    """Solve ``[M -1; 1 0] [s; v] = [0; 1]``: s makes the opponent indifferent on its support."""
    m = block.shape[0]
    system = np.block([[block, -np.ones((m, 1))], [np.ones((1, m)), np.zeros((1, 1))]])
    try:
        return np.linalg.solve(system, np.r_[np.zeros(m), 1.0])[:m]
    except np.linalg.LinAlgError:
        return None


def brute_bimatrix_equilibria(u: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """All equilibria of a non-degenerate bimatrix game by plain support enumeration."""
    a, b = u
    k0, k1 = a.shape
    found = []
    for m in range(1, min(k0, k1) + 1):
        for rows, cols in product(combinations(range(k0), m), combinations(range(k1), m)):
            y_s = indifference_strategy(a[np.ix_(rows, cols)])
            x_s = indifference_strategy(b[np.ix_(rows, cols)].T)
            if x_s is None or y_s is None or (x_s < -1e-12).any() or (y_s < -1e-12).any():
                continue
            x, y = np.zeros(k0), np.zeros(k1)
            x[list(rows)], y[list(cols)] = x_s, y_s
            if brute_regret(u, (x, y)) <= 1e-9:
                found.append((x, y))
    return found


def assert_is_equilibrium(u: np.ndarray, eq: MixedEquilibrium) -> None:
    for s, k in zip(eq.strategies, u.shape[1:], strict=True):
        assert s.shape == (k,)
        assert (s >= 0).all()
        assert s.sum() == pytest.approx(1.0, abs=1e-12)
    assert brute_regret(u, eq.strategies) <= 1e-9


def find(equilibria: list[MixedEquilibrium], *expected: list[float]) -> MixedEquilibrium:
    """The equilibrium whose strategies equal ``expected`` (to 1e-9); fails if there is none."""
    for eq in equilibria:
        if all(np.allclose(s, e, atol=1e-9) for s, e in zip(eq.strategies, expected, strict=True)):
            return eq
    raise AssertionError(
        f"{expected} not among {[[s.tolist() for s in e.strategies] for e in equilibria]}"
    )


# --------------------------------------------------------------------------- game generators


@st.composite
def integer_games(draw: st.DrawFn, max_players: int = 3, max_actions: int = 3) -> np.ndarray:
    """Small-integer payoffs: ties are exact, non-ties differ by at least 1."""
    shape = tuple(draw(st.lists(st.integers(1, max_actions), min_size=1, max_size=max_players)))
    return draw(arrays(np.float64, (len(shape), *shape), elements=st.integers(0, 4).map(float)))


@st.composite
def rounded_games(draw: st.DrawFn) -> np.ndarray:
    """Payoffs in [0, 1] rounded to 2 decimals: differences are 0 or at least 0.01."""
    shape = tuple(draw(st.lists(st.integers(1, 3), min_size=1, max_size=3)))
    cells = st.floats(0, 1).map(lambda x: round(x, 2))
    return draw(arrays(np.float64, (len(shape), *shape), elements=cells))


def generic_game(seed: int, shape: tuple[int, ...]) -> np.ndarray:
    """Uniform random payoffs: non-degenerate with probability 1."""
    return np.random.default_rng(seed).random((len(shape), *shape))


seeds = st.integers(0, 2**32 - 1)
games = st.one_of(integer_games(), rounded_games())


# --------------------------------------------------------------------------- dominance, pure NE


@settings(max_examples=300, deadline=None, derandomize=True)
@given(games, st.data())
def test_strictly_dominant_matches_brute_force(u: np.ndarray, data: st.DataObject) -> None:
    player = data.draw(st.integers(0, u.shape[0] - 1))
    assert strictly_dominant(u, player) == brute_dominant(u, player)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(games)
def test_pure_nash_matches_brute_force(u: np.ndarray) -> None:
    assert pure_nash(u) == brute_pure_nash(u)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    st.sampled_from([(5, 5, 3), (9, 9), (3, 3, 3, 3)]).flatmap(
        lambda shape: arrays(
            np.float64, (len(shape), *shape), elements=st.integers(0, 2).map(float)
        )
    )
)
def test_pure_nash_of_larger_games_matches_brute_force(u: np.ndarray) -> None:
    # Over 64 profiles the engine switches from Python floats to numpy masks.
    assert pure_nash(u) == brute_pure_nash(u)


def test_differences_within_tie_tolerance_are_ties() -> None:
    u = np.zeros((2, 2, 2))
    u[0, 0] = [1.0 + 1e-13, 1.0 + 1e-13]
    u[0, 1] = [1.0, 1.0]
    assert strictly_dominant(u, 0) is None
    assert (0, 0) in pure_nash(u) and (1, 0) in pure_nash(u)
    u[0, 0] = [1.0 + 1e-6, 1.0 + 1e-6]
    assert strictly_dominant(u, 0) == 0
    assert pure_nash(u) == [(0, 0), (0, 1)]


def test_single_action_is_dominant() -> None:
    assert strictly_dominant(np.zeros((2, 1, 3)), 0) == 0


def test_three_action_dominance_needs_every_margin_positive() -> None:
    u = np.zeros((2, 3, 2))
    u[0] = [[2, 2], [1, 3], [0, 0]]  # action 0 has the best worst case but not dominance
    assert strictly_dominant(u, 0) is None
    u[0] = [[2, 4], [1, 3], [0, 0]]
    assert strictly_dominant(u, 0) == 0


# --------------------------------------------------------------------------- mixed NE properties


@settings(max_examples=80, deadline=None, derandomize=True)
@given(seed=seeds, k0=st.integers(1, 4), k1=st.integers(1, 4))
def test_two_player_equilibria_are_verified_and_odd_in_number(seed: int, k0: int, k1: int) -> None:
    u = generic_game(seed, (k0, k1))
    equilibria = mixed_nash(u)
    for eq in equilibria:
        assert_is_equilibrium(u, eq)
    # A non-degenerate bimatrix game has an odd number of equilibria: none may be missed.
    assert len(equilibria) % 2 == 1
    expected = brute_bimatrix_equilibria(u)
    assert len(equilibria) == len(expected)
    for x, y in expected:
        find(equilibria, x, y)
    for profile in brute_pure_nash(u):
        find(equilibria, np.eye(k0)[profile[0]], np.eye(k1)[profile[1]])


@settings(max_examples=80, deadline=None, derandomize=True)
@given(seed=seeds)
def test_three_player_binary_equilibria_are_verified_and_odd_in_number(seed: int) -> None:
    u = generic_game(seed, (2, 2, 2))
    equilibria = mixed_nash(u)
    for eq in equilibria:
        assert_is_equilibrium(u, eq)
    assert len(equilibria) % 2 == 1  # exact method on a generic game (Wilson's oddness)
    for profile in brute_pure_nash(u):
        find(equilibria, *(np.eye(2)[a] for a in profile))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(games)
def test_equilibria_of_tied_games_have_no_regret(u: np.ndarray) -> None:
    equilibria = mixed_nash(u)
    for eq in equilibria:
        assert_is_equilibrium(u, eq)
    assert len(equilibria) >= len(brute_pure_nash(u))


NUMERIC_CASES = [(1, (3, 3, 2)), (2, (3, 3, 2)), (3, (2, 2, 2, 2)), (4, (2, 2, 2, 2))]


@pytest.mark.parametrize(("seed", "shape"), NUMERIC_CASES)
def test_numeric_fallback_equilibria_have_no_regret(seed: int, shape: tuple[int, ...]) -> None:
    u = generic_game(seed, shape)
    for eq in mixed_nash(u):
        assert_is_equilibrium(u, eq)


@pytest.mark.parametrize(("seed", "shape"), NUMERIC_CASES)
def test_numeric_fallback_finds_an_equilibrium(seed: int, shape: tuple[int, ...]) -> None:
    # Nash: every finite game has one. Seed 2's only one mixes supports of sizes (2, 2, 1):
    # EV (0.0609, 0, 0.9391), IV1 (0, 0.4841, 0.5159), IV2 pure action 0.
    assert mixed_nash(generic_game(seed, shape)), "every finite game has an equilibrium"


@settings(max_examples=100, deadline=None, derandomize=True)
@given(
    coordination=st.booleans(),
    lows=st.lists(st.integers(0, 5), min_size=4, max_size=4),
    gaps=st.lists(st.integers(1, 5), min_size=4, max_size=4),
)
def test_two_strict_pure_equilibria_imply_the_interior_one(
    coordination: bool, lows: list[int], gaps: list[int]
) -> None:
    # Each equilibrium cell beats the EV's deviation (same column) and the IV's (same row).
    a = np.zeros((2, 2))
    b = np.zeros((2, 2))
    ne = [(0, 0), (1, 1)] if coordination else [(0, 1), (1, 0)]
    for j, (r, c) in enumerate(ne):
        a[1 - r, c], a[r, c] = lows[j], lows[j] + gaps[j]
        b[r, 1 - c], b[r, c] = lows[2 + j], lows[2 + j] + gaps[2 + j]
    u = np.stack([a, b])
    assert pure_nash(u) == ne
    # Indifference: q = P(IV plays 0) equalises the EV's rows, p = P(EV plays 0) the IV's columns.
    q = (a[1, 1] - a[0, 1]) / (a[0, 0] - a[1, 0] + a[1, 1] - a[0, 1])
    p = (b[1, 1] - b[1, 0]) / (b[0, 0] - b[0, 1] + b[1, 1] - b[1, 0])
    equilibria = mixed_nash(u)
    assert len(equilibria) == 3
    interior = find(equilibria, [p, 1 - p], [q, 1 - q])
    assert interior.support_size == 4


@settings(max_examples=100, deadline=None, derandomize=True)
@given(seed=seeds, shape=st.sampled_from([(2, 2), (3, 2), (2, 2, 2), (2, 3, 2)]))
def test_regret_matches_brute_force(seed: int, shape: tuple[int, ...]) -> None:
    u = generic_game(seed, shape)
    rng = np.random.default_rng(seed + 1)
    strategies = tuple(rng.dirichlet(np.ones(k)) for k in shape)
    assert regret(u, strategies) == pytest.approx(brute_regret(u, strategies), abs=1e-12)


# --------------------------------------------------------------------------- known games

PRISONERS_DILEMMA = np.array([[[3, 0], [5, 1]], [[3, 5], [0, 1]]], dtype=float)  # 0 C, 1 D
BATTLE_OF_THE_SEXES = np.array([[[2, 0], [0, 1]], [[1, 0], [0, 2]]], dtype=float)
MATCHING_PENNIES = np.array([[[1, -1], [-1, 1]], [[-1, 1], [1, -1]]], dtype=float)


def cyclic_pennies(alpha: float, beta: float, gamma: float, delta: float, eps: float, zeta: float):
    """3 players: 0 wants to match 1, 1 wants to match 2, 2 wants to mismatch 0.

    Player 0 gets alpha for (0, a1=0), beta for (1, a1=1); player 1 gets gamma for (0, a2=0),
    delta for (1, a2=1); player 2 gets eps for (0, a0=1), zeta for (1, a0=0); else 0.
    Indifference: P(a1=0) = beta/(alpha+beta), P(a2=0) = delta/(gamma+delta),
    P(a0=0) = eps/(eps+zeta). No pure NE (the cycle of best replies has odd parity) and no
    partially mixed NE (a pure player fixes the best reply of the one who copies it).
    """
    u = np.zeros((3, 2, 2, 2))
    for a0, a1, a2 in product((0, 1), repeat=3):
        u[0, a0, a1, a2] = (alpha if a1 == 0 else 0) if a0 == 0 else (beta if a1 == 1 else 0)
        u[1, a0, a1, a2] = (gamma if a2 == 0 else 0) if a1 == 0 else (delta if a2 == 1 else 0)
        u[2, a0, a1, a2] = (eps if a0 == 1 else 0) if a2 == 0 else (zeta if a0 == 0 else 0)
    return u


def test_prisoners_dilemma_defection_dominates() -> None:
    assert strictly_dominant(PRISONERS_DILEMMA, 0) == 1
    assert strictly_dominant(PRISONERS_DILEMMA, 1) == 1
    assert pure_nash(PRISONERS_DILEMMA) == [(1, 1)]
    equilibria = mixed_nash(PRISONERS_DILEMMA)
    assert len(equilibria) == 1
    find(equilibria, [0, 1], [0, 1])


def test_battle_of_the_sexes_has_two_pure_and_one_mixed_equilibrium() -> None:
    assert strictly_dominant(BATTLE_OF_THE_SEXES, 0) is None
    assert pure_nash(BATTLE_OF_THE_SEXES) == [(0, 0), (1, 1)]
    equilibria = mixed_nash(BATTLE_OF_THE_SEXES)
    assert len(equilibria) == 3
    find(equilibria, [1, 0], [1, 0])
    find(equilibria, [0, 1], [0, 1])
    # EV mixes 2/3 on action 0 (IV indifferent: 1 p = 2 (1-p)); IV mixes 1/3 (2 q = 1 - q).
    mixed = find(equilibria, [2 / 3, 1 / 3], [1 / 3, 2 / 3])
    assert mixed.support_size == 4
    np.testing.assert_allclose(mixed.joint(), np.outer([2 / 3, 1 / 3], [1 / 3, 2 / 3]))


def test_matching_pennies_has_the_unique_half_half_equilibrium() -> None:
    assert pure_nash(MATCHING_PENNIES) == []
    equilibria = mixed_nash(MATCHING_PENNIES)
    assert len(equilibria) == 1
    find(equilibria, [0.5, 0.5], [0.5, 0.5])


@pytest.mark.parametrize(
    ("weights", "expected"),
    [
        ((1, 1, 1, 1, 1, 1), ([1 / 2, 1 / 2], [1 / 2, 1 / 2], [1 / 2, 1 / 2])),
        ((1, 2, 3, 1, 1, 4), ([1 / 5, 4 / 5], [2 / 3, 1 / 3], [1 / 4, 3 / 4])),
        ((1, 2, 2, 1, 1, 4), ([1 / 5, 4 / 5], [2 / 3, 1 / 3], [1 / 3, 2 / 3])),
        ((3, 1, 1, 4, 2, 3), ([2 / 5, 3 / 5], [1 / 4, 3 / 4], [4 / 5, 1 / 5])),
    ],
)
def test_three_player_cyclic_pennies_interior_equilibrium(
    weights: tuple[float, ...], expected: tuple[list[float], ...]
) -> None:
    u = cyclic_pennies(*weights)
    assert pure_nash(u) == []
    equilibria = mixed_nash(u)
    assert len(equilibria) == 1
    eq = find(equilibria, *expected)
    assert eq.support_size == 6
    assert_is_equilibrium(u, eq)


def test_three_player_game_with_pure_and_interior_equilibria() -> None:
    # Pure coordination on all three: everyone gets 1 if all equal; (0,0,0), (1,1,1) are NE and
    # by symmetry (1/2, 1/2, 1/2) is one too (each player's two actions then pay 1/4).
    u = np.zeros((3, 2, 2, 2))
    u[:, 0, 0, 0] = 1.0
    u[:, 1, 1, 1] = 1.0
    equilibria = mixed_nash(u)
    find(equilibria, [1, 0], [1, 0], [1, 0])
    find(equilibria, [0, 1], [0, 1], [0, 1])
    find(equilibria, [0.5, 0.5], [0.5, 0.5], [0.5, 0.5])
    for eq in equilibria:
        assert_is_equilibrium(u, eq)


# --------------------------------------------------------------------------- CG-MS selection


def eq(*strategies: list[float]) -> MixedEquilibrium:
    return MixedEquilibrium(tuple(np.array(s, dtype=float) for s in strategies))


def test_cg_ms_prefers_the_largest_support_over_payoff() -> None:
    chosen = select_cg_ms(BATTLE_OF_THE_SEXES, mixed_nash(BATTLE_OF_THE_SEXES))
    np.testing.assert_allclose(chosen.strategies[0], [2 / 3, 1 / 3])
    np.testing.assert_allclose(chosen.strategies[1], [1 / 3, 2 / 3])


def test_cg_ms_equal_support_prefers_higher_ego_payoff() -> None:
    u = BATTLE_OF_THE_SEXES
    pure_00, pure_11 = eq([1, 0], [1, 0]), eq([0, 1], [0, 1])  # ego payoffs 2 and 1
    assert select_cg_ms(u, [pure_11, pure_00]) is pure_00
    assert select_cg_ms(u, [pure_00, pure_11]) is pure_00


def test_cg_ms_full_tie_takes_the_lexicographically_smallest() -> None:
    u = np.ones((2, 2, 2))  # every profile pays the same: only the strategy vectors differ
    first, second = eq([0, 1], [1, 0]), eq([1, 0], [0, 1])
    assert select_cg_ms(u, [second, first]) is first
    assert select_cg_ms(u, [first, second]) is first


def test_cg_ms_needs_an_equilibrium() -> None:
    with pytest.raises(ValueError, match="no equilibrium"):
        select_cg_ms(BATTLE_OF_THE_SEXES, [])


@settings(max_examples=300, deadline=None, derandomize=True)
@given(
    st.sampled_from([(2, 2), (2, 2, 2)]).flatmap(
        lambda shape: arrays(
            float,
            (len(shape), *shape),
            elements=st.sampled_from([0.0, 0.25, 0.5, 0.75, 1.0]) | st.floats(0, 1),
        )
    )
)
def test_fast_cg_ms_distribution_is_the_selected_equilibrium(u: np.ndarray) -> None:
    # The 2-action fast path must pick exactly what the general selection rule picks.
    expected = select_cg_ms(u, mixed_nash(u)).joint()
    np.testing.assert_allclose(cg_ms_joint(u), expected, atol=1e-12)
