"""Probability sources for step 3, one :class:`Source` per game method, declared in :data:`SOURCES`.

Each source turns a game into a joint distribution ``p`` over profiles (and a leakage). The
QGDM paper's methods:

* ``qgdm-u`` / ``qgdm-g``: the EWL circuit with the paper's presets (per game shape), any
  parameter overridable;
* ``cg-ms``: the product of one Nash equilibrium, chosen by the CG-MS rule (largest support,
  then the ego's payoff; see :func:`~.equilibria.select_cg_ms`);
* ``cg-epd``: uniform over all profiles;
* ``cg-ne``: uniform over the pure Nash equilibria, uniform over all profiles if there are none.

Beside them, to take the paper's result apart (not in the paper):

* ``go``: step 3 plays the ego's action 0 (its ``p``: the ego on action 0, the others uniform),
  the lean the paper's 2-player ``qgdm-g`` preset has in every dilemma;
* ``cg-qre``: the product of the logit quantal response equilibrium at
  :data:`~.qre.QRE_LAMBDA` (classical bounded rationality, :mod:`.qre`).

Adding a game method: one :class:`Source` entry in :data:`SOURCES`; the pipeline, the world
model's method registry, the wire schema and the benchmarks pick it up from there.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .budget import UNLIMITED, Budget
from .equilibria import cg_ms_joint
from .game import GameError
from .qre import qre_joint
from .quantum import CircuitSpec, Operator, distribution


@lru_cache(maxsize=256)
def preset(method: str, shape: tuple[int, ...]) -> CircuitSpec:
    """The circuit parameters for ``method`` on a game of this shape (the QGDM paper, Sec. IV,
    Table I: quantum parameters of QGDM-U and QGDM-Q, the latter served as ``qgdm-g``)."""
    n = len(shape)
    if method == "qgdm-u":
        ops = (Operator(theta=math.pi / 2),) + (Operator(theta=0.0),) * (n - 1)
        return CircuitSpec(ops, gamma=0.0, psi0="epd")
    if method == "qgdm-g":
        if shape == (2, 2):
            return CircuitSpec(
                (Operator(gate="I"), Operator(gate="Y")), math.pi / 2, (0.0, 0.0, 1.0, 0.0)
            )
        ops = (Operator(gate="H"),) + (Operator(gate="X"),) * (n - 1)
        return CircuitSpec(ops, gamma=math.pi / 3, psi0="epd")
    raise GameError(f"method: {method!r} has no circuit; quantum methods are {QUANTUM_METHODS}")


def _operator(raw: object, where: str) -> Operator:
    if isinstance(raw, Operator):
        return raw
    if not isinstance(raw, Mapping) or set(raw) - {"gate", "theta"}:
        raise GameError(f'{where}: expected {{"gate": NAME}} or {{"theta": NUMBER}}, got {raw!r}')
    gate, theta = raw.get("gate"), raw.get("theta")
    if theta is not None and (isinstance(theta, bool) or not isinstance(theta, int | float)):
        raise GameError(f"{where}.theta: expected a number, got {theta!r}")
    if gate is not None and not isinstance(gate, str):
        raise GameError(f"{where}.gate: expected a gate name, got {gate!r}")
    try:
        return Operator(gate=gate, theta=None if theta is None else float(theta))
    except GameError as exc:
        raise GameError(f"{where}: {exc}".replace("operator: ", "")) from None


def circuit_spec(
    method: str, shape: tuple[int, ...], overrides: Mapping[str, object] | None = None
) -> CircuitSpec:
    """The preset for ``method`` and ``shape``, any of gamma/operators/psi0/encoding replaced."""
    spec = preset(method, shape)
    if not overrides:
        return spec
    unknown = set(overrides) - {"gamma", "operators", "psi0", "encoding"}
    if unknown:
        raise GameError(f"quantum: unknown field(s) {sorted(unknown)}")
    operators = spec.operators
    if "operators" in overrides:
        raw = overrides["operators"]
        if not isinstance(raw, Sequence) or isinstance(raw, str) or len(raw) != len(shape):
            raise GameError(f"quantum.operators: expected one operator per player ({len(shape)})")
        operators = tuple(_operator(op, f"quantum.operators[{i}]") for i, op in enumerate(raw))
    gamma = overrides.get("gamma", spec.gamma)
    if isinstance(gamma, bool) or not isinstance(gamma, int | float):
        raise GameError(f"quantum.gamma: expected a number, got {gamma!r}")
    psi0 = overrides.get("psi0", spec.psi0)
    if not isinstance(psi0, str):
        if not isinstance(psi0, Sequence) or not all(
            isinstance(x, int | float) and not isinstance(x, bool) for x in psi0
        ):
            raise GameError("quantum.psi0: expected 'epd' or a list of probabilities")
        psi0 = tuple(float(x) for x in psi0)
    encoding = overrides.get("encoding", spec.encoding)
    if not isinstance(encoding, str):
        raise GameError(f"quantum.encoding: expected a string, got {encoding!r}")
    return CircuitSpec(operators, float(gamma), psi0, encoding)


@lru_cache(maxsize=256)
def _uniform(shape: tuple[int, ...]) -> np.ndarray:
    p = np.full(shape, 1.0 / math.prod(shape))
    p.setflags(write=False)
    return p


Profiles = list[tuple[int, ...]]
Distribution = tuple[np.ndarray, float]
"""A joint distribution over profiles and the probability leaked by the circuit's read-out."""
Joint = Callable[[np.ndarray, Profiles, CircuitSpec | None, Budget], Distribution]
"""``(payoffs, pure NE, circuit or None, budget) -> (p, leakage)``: a source's step-3
distribution; a search that can run long admits its cost and checks the budget's deadline."""


@dataclass(frozen=True, slots=True)
class Source:
    """One game method: its step-3 distribution and how the pipeline treats it."""

    name: str
    joint: Joint
    circuit: bool = False
    """Runs the EWL circuit: accepts ``quantum`` overrides of its preset."""
    plays: int | None = None
    """Step 3 plays this ego action whatever the expected utilities say (``go``)."""


def _circuit_of(method: str) -> Joint:
    """The source of a circuit method: its preset for the game's shape, or the given circuit."""

    def joint(
        payoffs: np.ndarray, _ne: Profiles, spec: CircuitSpec | None, _budget: Budget
    ) -> Distribution:
        shape = payoffs.shape[1:]
        return preset_distribution(method, shape) if spec is None else distribution(shape, spec)

    return joint


@lru_cache(maxsize=256)
def preset_distribution(method: str, shape: tuple[int, ...]) -> Distribution:
    """:func:`~.quantum.distribution` of ``method``'s preset circuit for ``shape``, cached by
    name and shape (hashing the circuit itself, on every decision, costs more)."""
    return distribution(shape, preset(method, shape))


def _cg_ms(payoffs: np.ndarray, pure_ne: Profiles, _spec: None, budget: Budget) -> Distribution:
    return cg_ms_joint(payoffs, budget, pure_ne), 0.0


def _cg_epd(payoffs: np.ndarray, _ne: Profiles, _spec: None, _budget: Budget) -> Distribution:
    return _uniform(payoffs.shape[1:]), 0.0


def _cg_ne(payoffs: np.ndarray, pure_ne: Profiles, _spec: None, _budget: Budget) -> Distribution:
    shape = payoffs.shape[1:]
    if not pure_ne:
        return _uniform(shape), 0.0
    p = np.zeros(shape)
    for profile in pure_ne:
        p[profile] = 1.0 / len(pure_ne)
    return p, 0.0


@lru_cache(maxsize=256)
def _ego_first(shape: tuple[int, ...]) -> np.ndarray:
    p = np.zeros(shape)
    p[0] = 1.0 / math.prod(shape[1:])
    p.setflags(write=False)
    return p


def _go(payoffs: np.ndarray, _ne: Profiles, _spec: None, _budget: Budget) -> Distribution:
    return _ego_first(payoffs.shape[1:]), 0.0


def _cg_qre(payoffs: np.ndarray, _ne: Profiles, _spec: None, budget: Budget) -> Distribution:
    return qre_joint(payoffs, budget=budget), 0.0


SOURCES: dict[str, Source] = {
    source.name: source
    for source in (
        Source("qgdm-u", _circuit_of("qgdm-u"), circuit=True),
        Source("qgdm-g", _circuit_of("qgdm-g"), circuit=True),
        Source("cg-ms", _cg_ms),
        Source("cg-epd", _cg_epd),
        Source("cg-ne", _cg_ne),
        Source("go", _go, plays=0),
        Source("cg-qre", _cg_qre),
    )
}
"""Every game method by name, in the order the method lists show them."""
GAME_METHODS = tuple(SOURCES)
QUANTUM_METHODS = tuple(name for name, source in SOURCES.items() if source.circuit)
"""The methods that take ``quantum`` circuit overrides."""
CLASSICAL_METHODS = tuple(name for name in GAME_METHODS if name not in QUANTUM_METHODS)


def source(method: str) -> Source:
    """The source of ``method``; GameError if it is not a game method."""
    found = SOURCES.get(method)
    if found is None:
        raise GameError(f"method: unknown method {method!r}; known: {', '.join(GAME_METHODS)}")
    return found


def probabilities(
    method: str,
    payoffs: np.ndarray,
    pure_ne: list[tuple[int, ...]],
    spec: CircuitSpec | None = None,
    budget: Budget = UNLIMITED,
) -> Distribution:
    """Joint distribution ``p`` (shape ``(k_0, ..., k_{n-1})``) and leakage for step 3; cg-ms's
    search and cg-qre's continuation stop at ``budget``'s deadline (BudgetExceeded)."""
    return source(method).joint(payoffs, pure_ne, spec, budget)
