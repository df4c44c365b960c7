"""The 3-step QGDM decision for the ego (player 0), with its explanation.

1. a strictly dominant ego action; 2. the ego's action in the unique pure Nash equilibrium;
3. ``argmax_a EU(a)`` with ``EU(a) = sum_{a_-0} p(a, a_-0) u_0(a, a_-0)`` under the joint
distribution ``p`` of the method's probability source (ties within 1e-9: larger worst-case
payoff, then lower index).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .equilibria import pure_nash, strictly_dominant
from .game import Game, GameError
from .quantum import CircuitSpec
from .sources import GAME_METHODS, QUANTUM_METHODS, circuit_spec, probabilities

EU_TIE_TOL = 1e-9
STEPS = ("dominant", "unique_pure_ne", "expected_utility")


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


def expected_utility(payoffs: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``EU(a)`` per ego action under the joint (not conditional) distribution ``p``."""
    k0 = payoffs.shape[1]
    return (p * payoffs[0]).reshape(k0, -1).sum(axis=1)


def argmax_eu(payoffs: np.ndarray, eu: np.ndarray) -> int:
    """The spec's tie-break: best EU, then larger worst-case payoff, then lower index."""
    best = eu.max()
    tied = np.flatnonzero(eu >= best - EU_TIE_TOL)
    if len(tied) == 1:
        return int(tied[0])
    worst = payoffs[0].reshape(payoffs.shape[1], -1).min(axis=1)[tied]
    return int(tied[np.flatnonzero(worst >= worst.max() - EU_TIE_TOL)[0]])


def solve(
    game: Game,
    method: str = "qgdm-g",
    quantum: CircuitSpec | Mapping[str, object] | None = None,
) -> Decision:
    """Decide the ego's action in ``game`` with ``method`` (quantum overrides optional)."""
    if method not in GAME_METHODS:
        raise GameError(f"method: unknown method {method!r}; known: {', '.join(GAME_METHODS)}")
    spec: CircuitSpec | None = None
    if quantum is not None:
        if method not in QUANTUM_METHODS:
            raise GameError(f"quantum: parameters only apply to {QUANTUM_METHODS}, not {method!r}")
        spec = quantum if isinstance(quantum, CircuitSpec) else circuit_spec(method, game.shape, quantum)
        if len(spec.operators) != game.n_players:
            raise GameError(
                f"quantum.operators: {len(spec.operators)} operators for {game.n_players} players"
            )
    u = game.payoffs
    labels = game.actions[0]
    dominant = strictly_dominant(u, 0)
    pure_ne = pure_nash(u)
    if dominant is not None:
        return Decision(dominant, labels[dominant], "dominant", method, dominant, pure_ne, None, None, 0.0)
    if len(pure_ne) == 1:
        a = pure_ne[0][0]
        return Decision(a, labels[a], "unique_pure_ne", method, None, pure_ne, None, None, 0.0)
    p, leakage = probabilities(method, u, pure_ne, spec)
    eu = expected_utility(u, p)
    a = argmax_eu(u, eu)
    return Decision(a, labels[a], "expected_utility", method, None, pure_ne, p, eu, leakage)
