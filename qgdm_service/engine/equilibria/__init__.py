"""Strict dominance, pure and mixed Nash equilibria, and the CG-MS equilibrium of a game.

Every function takes the payoff array of a :class:`~qgdm_service.engine.game.Game`, shape
``(n, k_0, ..., k_{n-1})``; import them from here (the submodules are the solvers behind them).
Mixed equilibria come from the solver that fits the game:

* 1 player: its pure best responses;
* 2x2 and 2x2x2: closed forms (:mod:`.closed_forms`), exact;
* 2 players, any other sizes: support enumeration (:mod:`.support`), exact;
* anything larger: exact wherever some player is pure, numerical where all mix
  (:mod:`.recursion`).

The searches beyond the closed forms grow exponentially with the game (:mod:`.cost` estimates
their time); they stop at the deadline of the :class:`~..budget.Budget` passed to
:func:`mixed_nash` (raising :class:`~..budget.BudgetExceeded`).

Every equilibrium returned has been verified: no player gains more than ``REGRET_TOL`` (1e-9) by
a unilateral deviation. Probabilities within ``PROB_TOL`` (1e-9) of zero are snapped to zero, so
no equilibrium is lost to a ``-1e-17`` coming out of a linear solve.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from typing import TypeVar

import numpy as np

from ..budget import UNLIMITED, Budget
from .closed_forms import SHAPES as CLOSED_FORM_SHAPES
from .closed_forms import binary_equilibria
from .common import MixedEquilibrium, profiles, regret
from .cost import mixed_nash_cost_ms
from .pure import dominant_row, pure_nash, pure_nash_on_lists, strictly_dominant
from .recursion import larger_game_equilibria
from .support import two_player_equilibria

__all__ = [
    "MixedEquilibrium",
    "cg_ms_joint",
    "dominant_row",
    "mixed_nash",
    "mixed_nash_cost_ms",
    "pure_nash",
    "pure_nash_on_lists",
    "regret",
    "select_cg_ms",
    "strictly_dominant",
]


def mixed_nash(payoffs: np.ndarray, budget: Budget = UNLIMITED) -> list[MixedEquilibrium]:
    """Nash equilibria, pure and mixed, pure ones first (see the module docstring for exactness);
    :class:`~..budget.BudgetExceeded` once ``budget``'s deadline has passed."""
    budget.check()
    n = payoffs.shape[0]
    shape = payoffs.shape[1:]
    if n == 1:
        return [MixedEquilibrium.from_profile(p, shape) for p in pure_nash(payoffs)]
    if shape in CLOSED_FORM_SHAPES:
        return [
            MixedEquilibrium(tuple(np.array([p, 1.0 - p]) for p in eq))
            for eq in binary_equilibria(payoffs)
        ]
    if n == 2:
        return two_player_equilibria(payoffs)
    return larger_game_equilibria(payoffs, mixed_nash, budget)


def select_cg_ms(payoffs: np.ndarray, equilibria: list[MixedEquilibrium]) -> MixedEquilibrium:
    """The equilibrium the CG-MS source plays: the largest total support, then the higher ego
    expected payoff, then the lexicographically smallest probability vector."""
    return _pick_cg_ms(
        equilibria,
        [eq.support_size for eq in equilibria],
        lambda eq: float((eq.joint() * payoffs[0]).sum()),
        MixedEquilibrium.probabilities,
    )


def cg_ms_joint(
    payoffs: np.ndarray,
    budget: Budget = UNLIMITED,
    pure_ne: Sequence[tuple[int, ...]] | None = None,
) -> np.ndarray:
    """The joint distribution over profiles of the CG-MS equilibrium (:func:`select_cg_ms`)
    (``pure_ne``: the game's pure equilibria, if the caller has them already).

    2x2 and 2x2x2 games stay on Python floats (an equilibrium is the tuple of P(action 0)) and
    skip :class:`MixedEquilibrium`: same choice, less numpy overhead. Other games are first
    admitted by ``budget`` on their estimated cost (:func:`mixed_nash_cost_ms`), then solved
    within its deadline (:class:`~..budget.BudgetExceeded` if either fails).
    """
    shape = payoffs.shape[1:]
    if shape not in CLOSED_FORM_SHAPES:
        size = "x".join(map(str, shape))
        budget.admit(
            mixed_nash_cost_ms(shape), f"cg-ms's mixed-equilibrium search on a {size} game"
        )
        return select_cg_ms(payoffs, mixed_nash(payoffs, budget)).joint()
    equilibria = binary_equilibria(payoffs, pure_ne)
    best = _pick_cg_ms(
        equilibria,
        [sum(2 if 0.0 < p < 1.0 else 1 for p in eq) for eq in equilibria],
        lambda eq: _binary_ego_payoff(payoffs, eq),
        lambda eq: (x for p in eq for x in (p, 1.0 - p)),
    )
    joint = [best[0], 1.0 - best[0]]  # the product distribution, flat in C order
    for p in best[1:]:
        joint = [x * q for x in joint for q in (p, 1.0 - p)]
    return np.array(joint).reshape(shape)


E = TypeVar("E")


def _pick_cg_ms(
    equilibria: Sequence[E],
    support_sizes: Sequence[int],
    ego_payoff: Callable[[E], float],
    probabilities: Callable[[E], Iterable[float]],
) -> E:
    """The CG-MS rule: the largest total support (actions played, over all players); among
    those the higher ego expected payoff, then the lexicographically smallest probability
    vector (player 0's first), both compared to 12 decimals.

    The QGDM paper (Sec. IV) computes CG-MS's probabilities "through the mixed strategy
    technique" without saying which equilibrium when there are several; this rule prefers the
    most mixed one, then the ego's interest, and is deterministic.
    """
    if not equilibria:
        raise ValueError("no equilibrium to select from")
    largest = max(support_sizes)
    widest = [eq for eq, size in zip(equilibria, support_sizes, strict=True) if size == largest]
    if len(widest) == 1:
        return widest[0]
    return min(
        widest,
        key=lambda eq: (
            -round(ego_payoff(eq), 12),
            tuple(round(x, 12) for x in probabilities(eq)),
        ),
    )


def _binary_ego_payoff(payoffs: np.ndarray, eq: tuple[float, ...]) -> float:
    """The ego's expected payoff when player i plays action 0 with probability ``eq[i]``."""
    ego = 0.0
    for u, profile in zip(
        payoffs[0].reshape(-1).tolist(), profiles(payoffs.shape[1:]), strict=True
    ):
        ego += u * math.prod(p if a == 0 else 1.0 - p for p, a in zip(eq, profile, strict=True))
    return ego
