"""``qgdm-a``: qgdm-g's EWL circuit chosen per game from its context, by a learned table.

The context of a game is its scenario, its number of players and a few buckets of the ego's
payoffs (:data:`FEATURES`); the table (a small versioned data file shipped in the package,
:data:`TABLE_FILE`, written by ``qgdm-bench adapt``) maps a context to a circuit of the paper's
EWL family (``params.quantum`` of qgdm-g). A context the table does not name plays the paper's
preset. The pipeline and the joint expected utility are qgdm-g's, unchanged: only the circuit
parameters vary, so a decision is a pure function of the world state and the file.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from itertools import pairwise
from pathlib import Path

import numpy as np

from ..engine import GameError
from ..engine.quantum import CircuitSpec
from ..engine.sources import circuit_spec

BASE_METHOD = "qgdm-g"
"""The method whose pipeline, source and preset qgdm-a plays."""
FORMAT = "qgdm-a"
VERSION = 1
"""The table format this module reads (the file's ``format`` and ``version``)."""
TABLE_FILE = Path(__file__).parent / "data" / f"qgdm-a.v{VERSION}.json"
"""The learned table shipped in the package."""


def _go_vs_go(u0: np.ndarray) -> float:
    return float(u0[(0,) * u0.ndim])


def _go_worst(u0: np.ndarray) -> float:
    return float(u0[0].min())


FEATURES: dict[str, Callable[[np.ndarray], float]] = {
    "go_vs_go": _go_vs_go,
    "go_worst": _go_worst,
}
"""Context features of the ego's payoffs ``u0 = u[0]`` (action 0: merge / accelerate, "go"):
its payoff of going when every other player goes, and its worst payoff of going."""


class TableError(ValueError):
    """A table file that does not validate (the text says where and why)."""


@dataclass(frozen=True)
class Table:
    """A learned table: bucket edges per feature, a circuit per context."""

    edges: dict[str, tuple[float, ...]]
    """Feature -> increasing bucket edges: bucket b holds ``edges[b-1] <= value < edges[b]``."""
    circuits: dict[str, CircuitSpec]
    """Context key -> the circuit played there."""
    names: dict[str, str]
    """Context key -> the name of its candidate circuit (for reports)."""

    def context(self, scenario: str, u: np.ndarray) -> str:
        """The context key of a game of ``scenario`` with payoffs ``u`` (shape ``(n, k...)``)."""
        u0 = u[0]
        buckets = ",".join(
            f"{name}{int(np.searchsorted(edges, FEATURES[name](u0), side='right'))}"
            for name, edges in self.edges.items()
        )
        return f"{scenario}:{'x'.join(map(str, u.shape[1:]))}:{buckets}"

    def circuit(self, scenario: str, u: np.ndarray) -> CircuitSpec | None:
        """The circuit of this game's context; None (the paper's preset) where none is learned."""
        return self.circuits.get(self.context(scenario, u))


def parse_table(raw: Mapping[str, object], where: str = "table") -> Table:
    """A :class:`Table` from a decoded table file (TableError on anything invalid)."""
    if raw.get("format") != FORMAT or raw.get("version") != VERSION:
        raise TableError(f"{where}: expected format {FORMAT!r} version {VERSION}")
    edges_raw, entries = raw.get("edges"), raw.get("table")
    if not isinstance(edges_raw, Mapping) or not isinstance(entries, Mapping):
        raise TableError(f"{where}: expected objects 'edges' and 'table'")
    edges: dict[str, tuple[float, ...]] = {}
    for name, values in edges_raw.items():
        if name not in FEATURES:
            raise TableError(f"{where}.edges: unknown feature {name!r}; known: {list(FEATURES)}")
        if not isinstance(values, list) or not all(
            isinstance(x, int | float) and not isinstance(x, bool) for x in values
        ):
            raise TableError(f"{where}.edges.{name}: expected a list of numbers")
        if any(b <= a for a, b in pairwise(values)):
            raise TableError(f"{where}.edges.{name}: edges must increase")
        edges[name] = tuple(float(x) for x in values)
    circuits: dict[str, CircuitSpec] = {}
    names: dict[str, str] = {}
    for key, entry in entries.items():
        if not isinstance(entry, Mapping) or not isinstance(entry.get("quantum"), Mapping):
            raise TableError(f"{where}.table[{key!r}]: expected {{'name': ..., 'quantum': {{}}}}")
        shape = _shape_of(key, where)
        quantum = entry["quantum"]
        if set(quantum) != {"gamma", "operators", "psi0", "encoding"}:
            raise TableError(f"{where}.table[{key!r}]: expected gamma, operators, psi0, encoding")
        try:
            spec = circuit_spec(BASE_METHOD, shape, quantum)
            spec.check_shape(shape)
        except GameError as exc:
            raise TableError(f"{where}.table[{key!r}]: {exc}") from None
        circuits[key], names[key] = spec, str(entry.get("name", ""))
    return Table(edges, circuits, names)


def _shape_of(key: str, where: str) -> tuple[int, ...]:
    """The game shape of a context key ``scenario:2x2x2:buckets``."""
    parts = key.split(":")
    sizes = parts[1].split("x") if len(parts) == 3 else []
    if not sizes or not all(size.isdigit() and int(size) >= 1 for size in sizes):
        raise TableError(f"{where}.table[{key!r}]: expected a key 'scenario:2x2:buckets'")
    return tuple(int(size) for size in sizes)


def load_table(path: Path) -> Table:
    """The table in ``path`` (TableError if it cannot be read or does not validate)."""
    try:
        raw = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise TableError(f"{path.name}: {exc}") from None
    if not isinstance(raw, Mapping):
        raise TableError(f"{path.name}: expected a JSON object")
    return parse_table(raw, path.name)


@lru_cache(maxsize=1)
def shipped_table() -> Table:
    """The package's table, read once."""
    return load_table(TABLE_FILE)
