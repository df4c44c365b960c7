"""The decision methods by name: what each is, what it accepts, and which step reports it.

The one list of method names. Game methods come from the engine's registry of probability
sources (:data:`~..engine.sources.SOURCES`: its 3-step pipeline solves the scenario's game; the
quantum ones take ``params.quantum``; every one takes ``params.eu``); baselines answer the same
world state with ``step = "baseline"`` (their rules live in :mod:`.baselines`, keyed by the
names here). The wire schema, ``decide``, the front ends and the benchmarks import these names.

``qgdm-a`` is qgdm-g with its circuit looked up per game (:mod:`.adaptive`); it takes no
``params.quantum``.

Adding a method: a game method is one ``Source`` entry in the engine's ``SOURCES``; a baseline
is a function in :mod:`.baselines` registered in its ``BASELINES`` and an entry in
:data:`BASELINE_METHODS`.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..engine.pipeline import STEPS as PIPELINE_STEPS
from ..engine.sources import SOURCES
from .errors import WorldError, clip

ADAPTIVE_METHODS = ("qgdm-a",)
"""Game methods that play qgdm-g with a circuit chosen per game by a learned table
(:mod:`.adaptive`)."""
GAME_METHODS = (*SOURCES, *ADAPTIVE_METHODS)
"""Methods that solve the scenario's game with the engine's pipeline."""
QUANTUM_METHODS = tuple(name for name, source in SOURCES.items() if source.circuit)
"""Game methods that take ``params.quantum``."""
BASELINE_METHODS = ("cor-mp", "idm", "mobil", "idm-mobil")
"""The QGDM paper's comparison methods."""
METHODS = GAME_METHODS + BASELINE_METHODS
"""Every method a world state may ask for."""

BASELINE_STEP = "baseline"
"""The ``step`` of a decision taken by a baseline rather than the 3-step pipeline."""
DECISION_STEPS = (*PIPELINE_STEPS, BASELINE_STEP)
"""Every ``step`` a decision may report."""


@dataclass(frozen=True, slots=True)
class Method:
    """How ``decide`` treats one method."""

    name: str
    game: bool
    """True: the engine's pipeline solves the game; False: a baseline rule decides."""
    quantum: bool = False
    """Accepts ``params.quantum`` (the circuit options of the quantum game methods)."""
    keep_speed: bool = False
    """Its game gives every IV a 'keep speed' action (COR-MP's assumption)."""
    adaptive: bool = False
    """Plays qgdm-g with the circuit the learned table gives the game's context (qgdm-a)."""


REGISTRY = {
    **{name: Method(name, game=True, quantum=source.circuit) for name, source in SOURCES.items()},
    **{name: Method(name, game=True, adaptive=True) for name in ADAPTIVE_METHODS},
    **{name: Method(name, game=False, keep_speed=name == "cor-mp") for name in BASELINE_METHODS},
}
"""Every method by name."""


def lookup(name: str, request_id: str | None = None) -> Method:
    """The method called ``name``; WorldError ``unknown_method`` if there is none."""
    method = REGISTRY.get(name)
    if method is None:
        raise WorldError(
            "unknown_method",
            f"unknown method {clip(name)!r}; expected one of {', '.join(METHODS)}",
            "$.method",
            request_id,
        )
    return method
