"""The 3-step QGDM decision for the ego (player 0), with its explanation.

1. a strictly dominant ego action; 2. the ego's action in the unique pure Nash equilibrium;
3. ``argmax_a EU(a)`` with ``EU(a) = sum_{a_-0} p(a, a_-0) u_0(a, a_-0)`` under the joint
distribution ``p`` of the method's probability source (ties within 1e-9: larger worst-case
payoff, then lower index); a source that ``plays`` a fixed action (``go``) plays it instead.

``eu = "conditional"`` (not the paper's) weighs the ego's payoffs by ``p(a_-0 | a)``, the joint
with the ego's own marginal divided out, so the source's lean on the ego's actions no longer
counts, only what it says about the others; an ego action without mass (marginal below
``MARGINAL_TOL``) is weighed by the others' marginal.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from operator import mul

import numpy as np

from .budget import UNLIMITED, Budget
from .equilibria import dominant_row, pure_nash, pure_nash_on_lists, strictly_dominant
from .game import SMALL_GAME, Game, GameError
from .quantum import CircuitSpec
from .sources import QUANTUM_METHODS, circuit_spec, probabilities, source

EU_TIE_TOL = 1e-9
STEPS = ("dominant", "unique_pure_ne", "expected_utility")
EU_MODES = ("joint", "conditional")
"""How step 3 weighs the ego's payoffs: by the joint ``p`` (the paper) or by ``p(a_-0 | a)``."""
MARGINAL_TOL = 1e-12


@dataclass(frozen=True, slots=True, eq=False)
class Decision:
    """The ego's action and why: the step that decided and what each step saw."""

    action: int
    action_label: str
    step: str
    method: str
    dominant: int | None
    pure_ne: list[tuple[int, ...]]
    joint_probabilities: np.ndarray | None
    expected_utility: np.ndarray | None
    leakage: float

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form (the ``qgdm solve`` output contract)."""
        return {
            "action": self.action,
            "action_label": self.action_label,
            "step": self.step,
            "method": self.method,
            "dominant": self.dominant,
            "pure_ne": [list(p) for p in self.pure_ne],
            "joint_probabilities": None
            if self.joint_probabilities is None
            else self.joint_probabilities.tolist(),
            "expected_utility": None
            if self.expected_utility is None
            else self.expected_utility.tolist(),
            "leakage": self.leakage,
        }


def _choose(
    payoffs: np.ndarray, p: np.ndarray, rows: list[list[float]] | None
) -> tuple[int, np.ndarray]:
    """Step 3: the ego action of largest ``EU`` and ``EU`` per ego action, under the joint ``p``;
    ``rows[a]``: the ego's payoffs for action ``a`` (None: taken from ``payoffs``)."""
    k0 = payoffs.shape[1]
    if rows is None:
        rows = payoffs[0].reshape(k0, -1).tolist()
    if k0 * len(rows[0]) <= SMALL_GAME:
        eu = [
            sum(map(mul, pr, ur)) for pr, ur in zip(p.reshape(k0, -1).tolist(), rows, strict=True)
        ]
        return _argmax(rows, eu), np.array(eu)
    eu_array = (p * payoffs[0]).reshape(k0, -1).sum(axis=1)
    return _argmax(rows, eu_array.tolist()), eu_array


def conditional(p: np.ndarray) -> np.ndarray:
    """``p(a_-0 | a)`` for each ego action ``a`` (same shape as ``p``); an ego action whose
    marginal is below ``MARGINAL_TOL`` gets the others' marginal (uniform if ``p`` is all 0)."""
    k0 = p.shape[0]
    rows = p.reshape(k0, -1)
    marginal = rows.sum(axis=1)
    others = rows.sum(axis=0)
    total = others.sum()
    others = others / total if total > MARGINAL_TOL else np.full(others.size, 1.0 / others.size)
    out = np.empty_like(rows)
    for a in range(k0):
        out[a] = rows[a] / marginal[a] if marginal[a] > MARGINAL_TOL else others
    return out.reshape(p.shape)


def _argmax(rows: list[list[float]], eu: list[float]) -> int:
    """The best ``EU``; ties within ``EU_TIE_TOL``: larger worst-case payoff, then lower index."""
    best = max(eu)
    tied = [a for a, v in enumerate(eu) if v >= best - EU_TIE_TOL]
    if len(tied) == 1:
        return tied[0]
    worst = {a: min(rows[a]) for a in tied}
    top = max(worst.values())
    return next(a for a in tied if worst[a] >= top - EU_TIE_TOL)


def solve(
    game: Game,
    method: str = "qgdm-g",
    quantum: CircuitSpec | Mapping[str, object] | None = None,
    budget: Budget = UNLIMITED,
    eu: str = "joint",
) -> Decision:
    """Decide the ego's action in ``game`` with ``method`` (quantum overrides optional;
    ``eu``: one of :data:`EU_MODES`).

    ``budget`` bounds the step-3 search, which only cg-ms makes exponential: a game whose
    estimated cost is over its limit, or a search past its deadline, raises
    :class:`~.budget.BudgetExceeded`.
    """
    plays = source(method).plays
    if eu not in EU_MODES:
        raise GameError(f"eu: expected one of {', '.join(EU_MODES)}, got {eu!r}")
    shape = game.shape
    spec: CircuitSpec | None = None
    if quantum is not None:
        if method not in QUANTUM_METHODS:
            raise GameError(f"quantum: parameters only apply to {QUANTUM_METHODS}, not {method!r}")
        spec = quantum if isinstance(quantum, CircuitSpec) else circuit_spec(method, shape, quantum)
        spec.check_shape(shape)
    u = game.payoffs
    labels = game.actions[0]
    rows: list[list[float]] | None = None
    if math.prod(shape) <= SMALL_GAME:  # steps 1 to 3 on one list of the payoffs
        flat = u.reshape(u.shape[0], -1).tolist()
        ego, width = flat[0], len(flat[0]) // shape[0]
        rows = [ego[start : start + width] for start in range(0, len(ego), width)]
        dominant, pure_ne = dominant_row(rows), pure_nash_on_lists(flat, shape)
    else:
        dominant, pure_ne = strictly_dominant(u, 0), pure_nash(u)
    if dominant is not None:
        return Decision(
            dominant, labels[dominant], "dominant", method, dominant, pure_ne, None, None, 0.0
        )
    if len(pure_ne) == 1:
        a = pure_ne[0][0]
        return Decision(a, labels[a], "unique_pure_ne", method, None, pure_ne, None, None, 0.0)
    p, leakage = probabilities(method, u, pure_ne, spec, budget)
    a, values = _choose(u, p if eu == "joint" else conditional(p), rows)
    if plays is not None:
        a = plays
    return Decision(a, labels[a], "expected_utility", method, None, pure_ne, p, values, leakage)
