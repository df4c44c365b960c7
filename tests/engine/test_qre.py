"""The logit QRE of cg-qre: a fixed point of the logit response, Gambit's principal branch; with
numba, 2x2x2 games traced by a compiled loop to the same bits."""

from __future__ import annotations

import math

import numpy as np
import pygambit as gbt
import pytest
from pygambit import qre as gambit_qre

from qgdm_service.engine import Game, GameError, qre, solve
from qgdm_service.engine.budget import UNLIMITED, Budget, BudgetExceeded
from qgdm_service.engine.qre import QRE_LAMBDA, logit_qre, qre_joint

SHAPES = [(2, 2), (2, 2, 2), (3, 3), (3, 2), (2, 3, 2), (2, 2, 2, 2)]


def gambit(payoffs: np.ndarray, lam: float) -> list[np.ndarray]:
    """Gambit's principal-branch logit QRE at ``lam``, one array per player."""
    game = gbt.Game.from_arrays(*payoffs)
    found = gambit_qre.logit_solve_lambda(game, lam=lam)[0]
    assert math.isclose(found.lam, lam, rel_tol=1e-6)
    return [np.array([float(found.profile[s]) for s in p.strategies]) for p in game.players]


def expected_payoffs(payoffs: np.ndarray, sigma: list[np.ndarray], i: int) -> np.ndarray:
    """Player i's expected payoff of each of its actions against the others' strategies."""
    v = np.moveaxis(payoffs[i], i, 0)
    for j in reversed(range(len(sigma))):
        if j != i:
            v = v @ sigma[j]
    return v


@pytest.mark.parametrize("shape", SHAPES, ids=lambda s: "x".join(map(str, s)))
def test_matches_gambits_principal_branch(shape):
    rng = np.random.default_rng(sum(shape) * 101 + len(shape))
    for lam in (0.5, 3.0, QRE_LAMBDA, 30.0):
        for _ in range(6):
            u = rng.random((len(shape), *shape))
            for got, want in zip(logit_qre(u, lam), gambit(u, lam), strict=True):
                np.testing.assert_allclose(got, want, atol=1e-7)


def test_each_player_plays_the_logit_response_to_the_others():
    rng = np.random.default_rng(7)
    u = rng.random((3, 2, 3, 2))
    sigma = logit_qre(u, 10.0)
    for i, s in enumerate(sigma):
        e = np.exp(10.0 * expected_payoffs(u, sigma, i))
        np.testing.assert_allclose(s, e / e.sum(), atol=1e-10)
        assert s.sum() == pytest.approx(1.0, abs=1e-12)


def test_follows_the_principal_branch_round_a_fold():
    # A coordination game: at high lambda three QREs coexist; the branch from the uniform
    # profile leads to the risk-dominant equilibrium (1, 1), not to the payoff-dominant (0, 0).
    u = np.array([[[1.0, 0.0], [0.8, 0.8]], [[1.0, 0.8], [0.0, 0.8]]])
    sigma = logit_qre(u, 30.0)
    assert sigma[0][1] > 0.99 and sigma[1][1] > 0.99
    for got, want in zip(sigma, gambit(u, 30.0), strict=True):
        np.testing.assert_allclose(got, want, atol=1e-7)


# A 4-player game whose principal branch bends like an S between lambda 8 and 12: a tracer taking
# long steps there (one of 4.0 did) lands on the far sheet and answers 0.26 away at lambda 12.
S_FOLD = [[[[[0.928, 0.186], [0.763, 0.164]], [[0.122, 0.148], [0.854, 0.464]]], [[[0.864, 0.155], [0.887, 0.385]], [[0.936, 0.253], [0.734, 0.041]]]], [[[[0.747, 0.916], [0.872, 0.556]], [[0.446, 0.532], [0.786, 0.987]]], [[[0.208, 0.975], [0.718, 0.391]], [[0.975, 0.427], [0.808, 0.735]]]], [[[[0.182, 0.587], [0.195, 0.611]], [[0.049, 0.125], [0.963, 0.596]]], [[[0.678, 0.642], [0.359, 0.715]], [[0.371, 0.839], [0.034, 0.392]]]], [[[[0.466, 0.068], [0.908, 0.974]], [[0.645, 0.467], [0.233, 0.458]]], [[[0.548, 0.115], [0.62, 0.764]], [[0.0, 0.963], [0.962, 0.882]]]]]  # fmt: skip  # noqa: E501


@pytest.mark.parametrize("lam", [8.0, 12.0, 30.0])
def test_does_not_cross_an_s_shaped_fold(lam):
    u = np.array(S_FOLD)
    for got, want in zip(logit_qre(u, lam), gambit(u, lam), strict=True):
        np.testing.assert_allclose(got, want, atol=1e-7)


# Four roundabout-3p games of real episodes (one 2x2, three 2x2x2) on which steps of 1.0 along
# the branch jumped a fold onto another QRE, up to 0.52 away from Gambit's answer.
ROAD_FOLDS = [[[[[0.13223297962212216, 0.13223297962212216], [0.7299121284946577, 0.7299121284946577]], [[0.28176491274641186, 0.6543533169997833], [0.28176491274641186, 0.580317893740602]]], [[[0.12516262420248386, 0.12516262420248386], [0.10364660725071763, 0.6274150834500682]], [[0.6820727719151323, 0.6820727719151323], [0.10364660725071763, 0.5493306936426063]]], [[[0.7671609615126911, 0.7817038447234779], [0.10995422840122111, 0.7801957425084042]], [[0.2829512776823774, 0.7817038447234779], [0.10995422840122111, 0.7801957425084042]]]], [[[[0.2898542185932288, 0.2898542185932288], [0.8092182675526766, 0.9286685900683014]], [[0.7704285777519355, 0.7704285777519355], [0.7704285777519355, 0.7704285777519355]]], [[[0.2782590013057156, 0.2782590013057156], [0.0, 0.7120052775848371]], [[0.5979763039272417, 0.8127478229873051], [0.0, 0.7120052775848371]]], [[[0.5997948994045568, 0.7394766624663783], [0.0, 0.7137725746782235]], [[0.5997948994045568, 0.7394766624663783], [0.0, 0.7137725746782235]]]], [[[0.32350105046513156, 0.932510855765826], [0.8440481801564738, 0.8440481801564738]], [[0.31356888849845505, 0.8230123943523817], [0.9226755118380149, 0.8401255687089054]]], [[[[0.664914616604435, 0.664914616604435], [0.9316622300845411, 0.9388093911855635]], [[0.8345227804589697, 0.8345227804589697], [0.8345227804589697, 0.8345227804589697]]], [[[0.6281768940515688, 0.6281768940515688], [0.14860864761294973, 0.8007090760868363]], [[0.8115538939716896, 0.8821856852723146], [0.14860864761294973, 0.8007090760868363]]], [[[0.7836467194578719, 0.7864669576788845], [0.15795232815656263, 0.785731603514357]], [[0.7836467194578719, 0.7864669576788845], [0.15795232815656263, 0.785731603514357]]]]]  # fmt: skip  # noqa: E501


@pytest.mark.parametrize("index", range(len(ROAD_FOLDS)))
def test_road_games_stay_on_the_principal_branch(index):
    u = np.array(ROAD_FOLDS[index])
    for got, want in zip(logit_qre(u, QRE_LAMBDA), gambit(u, QRE_LAMBDA), strict=True):
        np.testing.assert_allclose(got, want, atol=1e-6)


def test_lambda_zero_is_uniform_and_a_single_action_is_certain():
    u = np.random.default_rng(3).random((2, 3, 2))
    assert [s.tolist() for s in logit_qre(u, 0.0)] == [[1 / 3] * 3, [0.5, 0.5]]
    one = np.random.default_rng(4).random((2, 1, 2))
    sigma = logit_qre(one, 10.0)
    assert sigma[0].tolist() == [1.0] and sigma[1].sum() == pytest.approx(1.0)


def test_joint_is_the_product_of_the_strategies():
    u = np.random.default_rng(5).random((3, 2, 2, 2))
    s0, s1, s2 = logit_qre(u)
    np.testing.assert_allclose(qre_joint(u), np.einsum("a,b,c->abc", s0, s1, s2), atol=1e-15)


@pytest.mark.parametrize("lam", [-1.0, math.inf, math.nan])
def test_refuses_a_bad_lambda(lam):
    with pytest.raises(GameError, match="lambda"):
        logit_qre(np.zeros((2, 2, 2)), lam)


def test_stops_at_the_budgets_deadline():
    budget = Budget(seconds=1e-9)
    with pytest.raises(BudgetExceeded):
        qre_joint(np.random.default_rng(6).random((2, 2, 2)), budget=budget)


def test_cg_qre_decides_by_the_qre_at_step_3():
    # No dominance, two pure NE: step 3, with the QRE's joint.
    u = [[[0.2, 0.6], [0.9, 0.1]], [[0.0, 1.0], [1.0, 0.0]]]
    d = solve(Game.create(u), "cg-qre")
    assert d.step == "expected_utility"
    joint = qre_joint(np.array(u))
    np.testing.assert_allclose(d.joint_probabilities, joint, atol=1e-15)
    eu = (joint * np.array(u)[0]).sum(axis=1)
    np.testing.assert_allclose(d.expected_utility, eu, atol=1e-12)
    assert d.action == int(np.argmax(eu))


# The compiled continuation of 2x2x2 games (the ``fast`` extra, numba): the Python one's bits.


def _games() -> list[np.ndarray]:
    """Random 2x2x2 games (a third with payoffs on a grid of quarters: ties, flat gains), and the
    roundabout-3p games whose branch folds."""
    rng = np.random.default_rng(11)
    games = [rng.random((3, 2, 2, 2)) for _ in range(300)]
    games += [np.round(rng.random((3, 2, 2, 2)) * 4) / 4 for _ in range(150)]
    return games + [np.array(u) for u in ROAD_FOLDS if np.shape(u) == (3, 2, 2, 2)]


def _traced(game: qre._TripleGame, lam: float, compiled: bool) -> tuple[object, bytes]:
    """The branch's point at ``lam`` (as bytes), or the error's type."""
    branch = qre._compiled_branch_point if compiled else qre._branch_point
    try:
        return None, np.array(branch(game, lam, UNLIMITED)).tobytes()
    except (GameError, np.linalg.LinAlgError) as exc:
        return type(exc), b""


@pytest.mark.parametrize("lam", [0.5, 3.0, qre.QRE_LAMBDA, 30.0])
def test_the_compiled_branch_is_the_python_one_bit_for_bit(lam):
    pytest.importorskip("numba")
    qre.load_compiled()
    assert qre._compiled, "numba is installed: the compiled continuation loads"
    differ = []
    for index, u in enumerate(_games()):
        game = qre._TripleGame(u)
        if _traced(game, lam, compiled=True) != _traced(game, lam, compiled=False):
            differ.append(index)
    assert not differ, f"{len(differ)} traces differ, first {differ[:5]}"


def test_cg_qre_traces_3_player_games_compiled_and_keeps_the_budget(monkeypatch):
    pytest.importorskip("numba")
    u = np.array(ROAD_FOLDS[0])
    assert qre.unique_triple(u, qre.QRE_LAMBDA) is None  # so logit_qre traces it
    qre.load_compiled()
    calls = []
    real = qre._compiled_branch_point
    monkeypatch.setattr(qre, "_compiled_branch_point", lambda *a: calls.append(1) or real(*a))
    python = qre._branch_point(qre._TripleGame(u), qre.QRE_LAMBDA, UNLIMITED)
    sigma = qre.logit_qre(u)
    assert calls and [s[1] for s in sigma] == [qre.sigmoid(y) for y in python]
    with pytest.raises(BudgetExceeded):
        qre.logit_qre(u, budget=Budget(seconds=1e-9))
