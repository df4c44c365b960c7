"""The direct solve of a game with one logit QRE: the same point as the traced branch."""

from __future__ import annotations

import math

import numpy as np
import pygambit as gbt
import pytest
from pygambit import qre as gambit_qre

from qgdm_service.engine import GameError
from qgdm_service.engine.budget import UNLIMITED
from qgdm_service.engine.qre import (
    QRE_LAMBDA,
    _BinaryGame,
    _branch_point,
    _PairGame,
    _TripleGame,
    logit_qre,
)
from qgdm_service.engine.qre_unique import solve, unique_pair, unique_triple

DIRECT = {(2, 2, 2): unique_pair, (3, 2, 2, 2): unique_triple}


def traced(payoffs: np.ndarray, lam: float) -> list[list[float]]:
    """The principal branch's point at ``lam`` by continuation, always."""
    game = _BinaryGame(payoffs)
    return game.strategies(_branch_point(game, lam, UNLIMITED))


def gambit(payoffs: np.ndarray, lam: float) -> np.ndarray:
    """Gambit's principal-branch logit QRE at ``lam``, the players' strategies end to end."""
    game = gbt.Game.from_arrays(*payoffs)
    found = gambit_qre.logit_solve_lambda(game, lam=lam)[0]
    assert math.isclose(found.lam, lam, rel_tol=1e-6)
    return np.array([float(found.profile[s]) for p in game.players for s in p.strategies])


@pytest.mark.parametrize("players", [2, 3])
@pytest.mark.parametrize("lam", [1.0, 4.0, QRE_LAMBDA, 30.0])
def test_the_direct_point_is_the_traced_one(players, lam):
    rng = np.random.default_rng(1000 * players + int(lam))
    direct = 0
    for _ in range(60):
        u = rng.random((players, *[2] * players))
        found = DIRECT[u.shape](u, lam)
        if found is None:
            continue
        direct += 1
        np.testing.assert_allclose(found, traced(u, lam), atol=1e-10)
    assert direct >= 10  # the test is not vacuous: a good share of random games is direct


def test_several_qres_are_left_to_the_tracer():
    # A coordination game: one QRE at lambda 1, three at lambda 30.
    u = np.array([[[1.0, 0.0], [0.8, 0.8]], [[1.0, 0.8], [0.0, 0.8]]])
    assert unique_pair(u, 1.0) is not None
    assert unique_pair(u, 30.0) is None
    # Three players who all want to match: at lambda 30 both "all 0" and "all 1" are QREs.
    match = np.zeros((3, 2, 2, 2))
    for i in range(3):
        match[i, 0, 0, 0] = match[i, 1, 1, 1] = 1.0
    assert unique_triple(match, 1.0) is not None
    assert unique_triple(match, 30.0) is None


def test_matching_pennies_has_one_qre_at_any_lambda():
    u = np.array([[[1.0, 0.0], [0.0, 1.0]], [[0.0, 1.0], [1.0, 0.0]]])
    for lam in (1.0, QRE_LAMBDA, 100.0):
        found = unique_pair(u, lam)
        assert found is not None
        np.testing.assert_allclose(found, [[0.5, 0.5], [0.5, 0.5]], atol=1e-12)


# Games cg-qre met in roundabout episodes with three QREs at lambda 10, the principal branch
# ending at an asymmetric one: one player on action 1, the other mostly not (a tracer in a
# reduced plane was seen to land on the middle one).
ROAD = [
    [[[0.008097980445694309, 0.9136564299764368], [0.8309247155565578, 0.8309247155565578]], [[0.008090816868098469, 0.8340091157902132], [0.9371689101935646, 0.8562293446595163]]],  # noqa: E501
    [[[0.08415970650768058, 0.931640944480921], [0.8389994110359366, 0.8389994110359366]], [[0.08051192659131899, 0.8086164341440358], [0.9079236915067355, 0.8237346572297062]]],  # noqa: E501
    [[[0.0, 0.9037933591052262], [0.811013261626077, 0.811013261626077]], [[0.0, 0.7963665120793998], [0.9121689101935646, 0.8284515668817386]]],  # noqa: E501
]  # fmt: skip


@pytest.mark.parametrize("game", range(len(ROAD)))
def test_road_games_with_three_qres_follow_the_branch(game):
    u = np.array(ROAD[game])
    assert unique_pair(u, QRE_LAMBDA) is None
    got = np.concatenate(logit_qre(u, QRE_LAMBDA))
    np.testing.assert_allclose(got, gambit(u, QRE_LAMBDA), atol=1e-7)
    assert sorted([got[1], got[3]]) == [pytest.approx(0.3, abs=0.1), pytest.approx(1.0, abs=0.01)]


@pytest.mark.parametrize("size", [3, 4])
def test_solve_written_out_matches_numpy(size):
    rng = np.random.default_rng(8)
    for _ in range(200):
        a, b = rng.normal(size=(size, size)), rng.normal(size=size)
        np.testing.assert_allclose(solve(a.tolist(), b.tolist()), np.linalg.solve(a, b),
                                   rtol=1e-8, atol=1e-8)  # fmt: skip
    singular = np.ones((size, size)).tolist()
    with pytest.raises(np.linalg.LinAlgError):
        solve(singular, [1.0] * size)


@pytest.mark.parametrize("players", [2, 3])
def test_the_written_out_systems_are_the_generic_one(players):
    rng = np.random.default_rng(9 + players)
    written = {2: _PairGame, 3: _TripleGame}[players]
    for _ in range(100):
        u = rng.random((players, *[2] * players))
        y, lam = rng.normal(size=players).tolist(), 20.0 * rng.random()
        for got, want in zip(written(u).system(y, lam), _BinaryGame(u).system(y, lam), strict=True):
            np.testing.assert_allclose(got, want, atol=1e-13)


def test_a_game_that_is_not_finite_is_left_to_the_tracer():
    for shape, direct in ((2, unique_pair), (3, unique_triple)):
        u = np.full((shape, *[2] * shape), 0.5)
        u[(0,) * (shape + 1)] = math.nan
        assert direct(u, QRE_LAMBDA) is None
        with pytest.raises(GameError, match="principal branch"):
            logit_qre(u, QRE_LAMBDA)


@pytest.mark.parametrize("lam", [0.5, 3.0, QRE_LAMBDA, 30.0])
def test_the_compiled_uniqueness_test_answers_as_the_python_one_bit_for_bit(lam):
    """The ``fast`` extra's sweeps, contraction bound and Newton (``qre_kernels``): the same
    answer, proven or not, to the same bits, on random games (a third on a grid of quarters,
    some with gains too small to matter) and the all-NaN one."""
    pytest.importorskip("numba")
    from qgdm_service.engine import qre

    qre.load_compiled()
    assert qre._compiled, "numba is installed: the compiled loops load"
    rng = np.random.default_rng(17)
    games = [rng.random((3, 2, 2, 2)) for _ in range(400)]
    games += [np.round(rng.random((3, 2, 2, 2)) * 4) / 4 for _ in range(200)]
    games += [0.05 * rng.random((3, 2, 2, 2)) for _ in range(100)]
    games.append(np.full((3, 2, 2, 2), np.nan))
    answers = {True: [], False: []}
    for compiled in (True, False):
        kernels = qre._compiled if compiled else None
        for u in games:
            found = unique_triple(u, lam, kernels)
            answers[compiled].append(None if found is None else np.array(found).tobytes())
    assert answers[True] == answers[False]
    assert 0 < sum(a is not None for a in answers[True]) < len(games)
