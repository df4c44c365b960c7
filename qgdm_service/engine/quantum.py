"""The EWL (Eisert-Wilkens-Lewenstein) circuit for any number of players and actions.

``psi_f = J(gamma)^dagger (QO_0 ⊗ ... ⊗ QO_{n-1}) J(gamma) psi_0`` with
``J(gamma) = cos(gamma/2) I - i sin(gamma/2) X^{⊗N}`` over all N qubits. Player i owns
``ceil(log2 k_i)`` qubits (big-endian: player 0 most significant) and applies the same one-qubit
operator to each. Reading out maps each basis state to a profile through an encoding; basis states
that carry no action are leakage. For fixed parameters the distribution is a constant, so
:func:`distribution` is cached.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .game import GameError

_SQRT_HALF = 1.0 / math.sqrt(2.0)
GATES: dict[str, np.ndarray] = {
    "I": np.eye(2, dtype=complex),
    "H": np.array([[1, 1], [1, -1]], dtype=complex) * _SQRT_HALF,
    "X": np.array([[0, 1], [1, 0]], dtype=complex),
    "Y": np.array([[0, -1j], [1j, 0]], dtype=complex),
    "Z": np.array([[1, 0], [0, -1]], dtype=complex),
}
ENCODINGS = ("binary", "hamming")


def u_theta(theta: float) -> np.ndarray:
    """``U(theta) = [[cos θ/2, sin θ/2], [-sin θ/2, cos θ/2]]``."""
    c, s = math.cos(theta / 2.0), math.sin(theta / 2.0)
    return np.array([[c, s], [-s, c]], dtype=complex)


@dataclass(frozen=True, slots=True)
class Operator:
    """A player's one-qubit move: a named gate, or ``U(theta)`` with theta in [0, π]."""

    gate: str | None = None
    theta: float | None = None

    def __post_init__(self) -> None:
        if (self.gate is None) == (self.theta is None):
            raise GameError("operator: give exactly one of 'gate' or 'theta'")
        if self.gate is not None and self.gate not in GATES:
            raise GameError(f"operator: unknown gate {self.gate!r}; known: {', '.join(GATES)}")
        if self.theta is not None and not (
            math.isfinite(self.theta) and -1e-12 <= self.theta <= math.pi + 1e-12
        ):
            raise GameError(f"operator: theta must lie in [0, π], got {self.theta}")

    def matrix(self) -> np.ndarray:
        return GATES[self.gate] if self.gate is not None else u_theta(float(self.theta))

    def describe(self) -> dict[str, object]:
        return {"gate": self.gate} if self.gate is not None else {"theta": self.theta}


@dataclass(frozen=True, slots=True)
class CircuitSpec:
    """Everything that fixes the circuit: one operator per player, gamma, psi_0, encoding."""

    operators: tuple[Operator, ...]
    gamma: float
    psi0: str | tuple[float, ...] = "epd"
    encoding: str = "binary"

    def __post_init__(self) -> None:
        if not math.isfinite(self.gamma):
            raise GameError(f"quantum.gamma must be finite, got {self.gamma}")
        if self.encoding not in ENCODINGS:
            raise GameError(f"quantum.encoding must be one of {ENCODINGS}, got {self.encoding!r}")
        if isinstance(self.psi0, str):
            if self.psi0 != "epd":
                raise GameError(
                    f"quantum.psi0 must be 'epd' or a probability vector, got {self.psi0!r}"
                )
        else:
            v = np.asarray(self.psi0, dtype=float)
            if not np.isfinite(v).all() or (v < 0).any() or abs(v.sum() - 1.0) > 1e-9:
                raise GameError(
                    "quantum.psi0: a probability vector must be finite, >= 0 and sum to 1"
                )

    def check_shape(self, shape: tuple[int, ...]) -> None:
        """Refuse a circuit that cannot read out a game of this shape (before anything runs)."""
        if len(self.operators) != len(shape):
            raise GameError(
                f"quantum.operators: {len(self.operators)} operators for {len(shape)} players"
            )
        qubits = qubits_per_player(shape)
        if not isinstance(self.psi0, str) and len(self.psi0) != 1 << sum(qubits):
            raise GameError(
                f"quantum.psi0 has {len(self.psi0)} entries; the circuit has"
                f" {1 << sum(qubits)} basis states"
            )
        if self.encoding == "hamming" and any(
            k != q + 1 for k, q in zip(shape, qubits, strict=True)
        ):
            raise GameError(
                "quantum.encoding: hamming reads a player's action as its number of 1 bits, so it"
                f" needs k_i = qubits + 1 (2 or 3 actions); the game has {shape}"
            )

    def describe(self) -> dict[str, object]:
        return {
            "gamma": self.gamma,
            "operators": [op.describe() for op in self.operators],
            "psi0": self.psi0 if isinstance(self.psi0, str) else list(self.psi0),
            "encoding": self.encoding,
        }


def qubits_per_player(shape: tuple[int, ...]) -> tuple[int, ...]:
    """``ceil(log2 k_i)`` qubits for each player (0 for a player with one action)."""
    return tuple((k - 1).bit_length() for k in shape)


def entangler(gamma: float, n_qubits: int) -> np.ndarray:
    """The dense ``J(gamma)`` matrix (for inspection; the simulation never builds it)."""
    dim = 1 << n_qubits
    x_all = np.eye(dim)[::-1]  # X^{⊗N} maps basis state b to b XOR (2^N - 1)
    return math.cos(gamma / 2.0) * np.eye(dim) - 1j * math.sin(gamma / 2.0) * x_all


def initial_state(psi0: str | tuple[float, ...], n_qubits: int) -> np.ndarray:
    """Amplitudes of ``psi_0``: all ``|+>`` for ``"epd"``, else ``sqrt`` of the vector."""
    dim = 1 << n_qubits
    if isinstance(psi0, str):
        return np.full(dim, 1.0 / math.sqrt(dim), dtype=complex)
    if len(psi0) != dim:
        raise GameError(f"quantum.psi0 has {len(psi0)} entries; the circuit has {dim} basis states")
    return np.sqrt(np.asarray(psi0, dtype=float)).astype(complex)


def final_state(shape: tuple[int, ...], spec: CircuitSpec) -> np.ndarray:
    """The state vector ``psi_f`` (length ``2^N``) of the circuit for a game of this shape."""
    if len(spec.operators) != len(shape):
        raise GameError(
            f"quantum.operators: {len(spec.operators)} operators for {len(shape)} players"
        )
    qubits = qubits_per_player(shape)
    n_qubits = sum(qubits)
    psi = initial_state(spec.psi0, n_qubits)
    c, s = math.cos(spec.gamma / 2.0), math.sin(spec.gamma / 2.0)
    psi = c * psi - 1j * s * psi[::-1]  # J(gamma)
    local = np.ones((1, 1), dtype=complex)
    for op, q in zip(spec.operators, qubits, strict=True):
        m = op.matrix()
        for _ in range(q):
            local = np.kron(local, m)
    psi = local @ psi
    return c * psi + 1j * s * psi[::-1]  # J(gamma)^dagger


@lru_cache(maxsize=1024)
def readout_map(shape: tuple[int, ...], encoding: str) -> np.ndarray:
    """Flat profile index of each basis state, or -1 where the state carries no action."""
    qubits = qubits_per_player(shape)
    n_qubits = sum(qubits)
    out = np.empty(1 << n_qubits, dtype=np.intp)
    for b in range(1 << n_qubits):
        flat, shift = 0, n_qubits
        for q, k in zip(qubits, shape, strict=True):
            shift -= q
            code = (b >> shift) & ((1 << q) - 1)
            action = code if encoding == "binary" else code.bit_count()
            if action >= k:
                flat = -1
                break
            flat = flat * k + action
        out[b] = flat
    out.setflags(write=False)
    return out


@lru_cache(maxsize=1024)
def distribution(shape: tuple[int, ...], spec: CircuitSpec) -> tuple[np.ndarray, float]:
    """Joint distribution over profiles (shape ``shape``) and the leakage, cached."""
    probs = np.abs(final_state(shape, spec)) ** 2
    probs[probs < 1e-15] = 0.0  # round-off of exactly-zero amplitudes, not probability
    index = readout_map(shape, spec.encoding)
    valid = index >= 0
    joint = np.bincount(index[valid], weights=probs[valid], minlength=math.prod(shape))
    joint = joint.reshape(shape)
    joint.setflags(write=False)
    return joint, float(probs[~valid].sum())
