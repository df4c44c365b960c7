"""``qgdm-a``: qgdm-g's EWL circuit chosen per game from its context, by a learned table.

The context of a game is its scenario, its game shape (``2x2``: two players of two actions)
and a few buckets of the ego's payoffs (:data:`FEATURES`). The table (a small versioned data file
shipped in the package, :data:`TABLE_FILE`, written by ``qgdm-bench adapt``) maps keys to circuits
of the paper's EWL family (``params.quantum`` of qgdm-g): a ``scenario:shape`` key is the default
circuit of every game of that scenario and shape, a ``scenario:shape:buckets`` key an exception
for one context. A game with neither plays the paper's preset. The pipeline and the joint
expected utility are qgdm-g's, unchanged: only the circuit parameters vary, so a decision is a
pure function of the world state and the file.
"""

from __future__ import annotations

import json
from bisect import bisect_right
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property, lru_cache
from itertools import pairwise
from pathlib import Path

import numpy as np

from ..engine import GameError
from ..engine.quantum import CircuitSpec
from ..engine.sources import circuit_spec

BASE_METHOD = "qgdm-g"
"""The method whose pipeline, source and preset qgdm-a plays."""
FORMAT = "qgdm-a"
VERSIONS = (1, 2)
"""The table versions this module reads (the file's ``version``): 1 holds context keys only,
2 adds game-shape defaults and preset exceptions (``quantum`` null)."""
VERSION = 2
"""The version ``qgdm-bench adapt`` writes and the package ships."""
TABLE_NAME = f"{FORMAT}.v{VERSION}"
"""Which table qgdm-a decides with: part of a run's identity when the run plays qgdm-a."""
TABLE_FILE = Path(__file__).parent / "data" / f"{TABLE_NAME}.json"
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
    """A learned table: bucket edges per feature, circuits per game shape and per context."""

    edges: dict[str, tuple[float, ...]]
    """Feature -> increasing bucket edges: bucket b holds ``edges[b-1] <= value < edges[b]``."""
    circuits: dict[str, CircuitSpec | None]
    """Key -> the circuit played there (None: the paper's preset): ``scenario:shape`` (the
    shape's default) or ``scenario:shape:buckets`` (one context's exception)."""
    names: dict[str, str]
    """Key -> the name of its candidate circuit (for reports)."""

    def context(self, scenario: str, u: np.ndarray) -> str:
        """The context key of a game of ``scenario`` with payoffs ``u`` (shape ``(n, k...)``)."""
        return f"{shape_key(scenario, u)}:{self._buckets(u[0])}"

    def circuit(self, scenario: str, u: np.ndarray) -> CircuitSpec | None:
        """The circuit of this game: its context's, else its shape's default, else None (the
        paper's preset)."""
        shape = shape_key(scenario, u)
        if shape not in self._with_exceptions:  # no context of this shape has its own circuit
            return self.circuits.get(shape)
        context = f"{shape}:{self._buckets(u[0])}"
        return self.circuits.get(context if context in self.circuits else shape)

    @cached_property
    def _with_exceptions(self) -> frozenset[str]:
        """The shape keys some of whose contexts have a circuit of their own."""
        return frozenset(key.rpartition(":")[0] for key in self.circuits if key.count(":") == 2)

    def _buckets(self, u0: np.ndarray) -> str:
        """The buckets part of a context key, from the ego's payoffs ``u0``."""
        # bisect_right: numpy's searchsorted(side="right") on a tuple, a NaN past every edge.
        return ",".join(
            f"{name}{bisect_right(edges, FEATURES[name](u0))}" for name, edges in self.edges.items()
        )


def shape_key(scenario: str, u: np.ndarray) -> str:
    """The key of the default circuit of ``scenario``'s games of ``u``'s shape, ``merge:2x2x2``."""
    return f"{scenario}:{'x'.join(map(str, u.shape[1:]))}"


def parse_table(raw: Mapping[str, object], where: str = "table") -> Table:
    """A :class:`Table` from a decoded table file (TableError on anything invalid)."""
    if raw.get("format") != FORMAT or raw.get("version") not in VERSIONS:
        raise TableError(f"{where}: expected format {FORMAT!r}, version one of {VERSIONS}")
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
    circuits: dict[str, CircuitSpec | None] = {}
    names: dict[str, str] = {}
    for key, entry in entries.items():
        quantum = entry.get("quantum", ()) if isinstance(entry, Mapping) else ()
        if not isinstance(quantum, Mapping | None):
            raise TableError(
                f"{where}.table[{key!r}]: expected {{'name': ..., 'quantum': {{}} or null}}"
            )
        shape = _shape_of(key, where)
        if quantum is None:  # the paper's preset: an exception to its shape's default
            circuits[key], names[key] = None, str(entry.get("name", ""))  # type: ignore[union-attr]
            continue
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
    """The game shape of a key ``scenario:2x2x2`` or ``scenario:2x2x2:buckets``."""
    parts = key.split(":")
    sizes = parts[1].split("x") if len(parts) in (2, 3) else []
    if not sizes or not all(size.isdigit() and int(size) >= 1 for size in sizes):
        raise TableError(
            f"{where}.table[{key!r}]: expected a key 'scenario:2x2' or 'scenario:2x2:buckets'"
        )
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
