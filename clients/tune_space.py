"""The study file of ``qgdm-bench tune`` and its search space: the file read and checked, a
trial's parameters as a qgdm-g circuit, and the in-process deciders that play a circuit (or
``params.eu``) in an episode.

A family's circuits: gamma in [0, π/2], one operator per player from {H, X, Y, Z, I} or
U(theta), psi_0 the equal superposition or one basis state, the read-out encoding where some
player has 3 actions. A game with fewer players than its family (an IV out of the window) gets
the first players' part of the circuit.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec

from qgdm_service.world.schema import DecisionMsg, WorldState

GATES = ("H", "X", "Y", "Z", "I")
OPERATORS = (*GATES, "U")
"""Per-player choices: a gate, or U(theta) with theta in [0, π]."""


class StudyError(ValueError):
    """A study file that cannot be run as written (the text says where and why)."""


@dataclass(frozen=True)
class Family:
    """One scenario family: its scenario, its game shape (players x actions), trials and, for an
    expensive scenario, fewer training / evaluation episodes or compared methods than the
    study's (None: the study's)."""

    scenario: str
    shape: tuple[int, ...]
    trials: int
    training_episodes: int | None = None
    evaluation_episodes: int | None = None
    compare: tuple[str, ...] | None = None

    @property
    def qubits(self) -> tuple[int, ...]:
        """Qubits per player in the family's circuit."""
        return tuple((k - 1).bit_length() for k in self.shape)

    @property
    def encodings(self) -> tuple[str, ...]:
        """The read-outs that differ on this shape (hamming only where some k_i = 3)."""
        return ("binary", "hamming") if 3 in self.shape else ("binary",)


def suggest(trial: Any, family: Family) -> None:
    """Optuna's define-by-run space of one family (θ_i only when player i plays U)."""
    trial.suggest_float("gamma", 0.0, math.pi / 2)
    for i in range(len(family.shape)):
        if trial.suggest_categorical(f"op{i}", OPERATORS) == "U":
            trial.suggest_float(f"theta{i}", 0.0, math.pi)
    states = 1 << sum(family.qubits)
    trial.suggest_categorical("psi0", ["epd", *(str(b) for b in range(states))])
    trial.suggest_categorical("encoding", family.encodings)


def quantum_override(config: Mapping[str, Any], family: Family, shape: tuple[int, ...]) -> dict:
    """``params.quantum`` of ``config`` for a game of ``shape``.

    A game with fewer players than the family (an IV out of the window) keeps the first
    players' operators and, of a basis-state psi_0, the first players' bits.
    """
    n = len(shape)
    if n > len(family.shape):
        raise StudyError(f"a {shape} game in the {family.shape} family {family.scenario}")
    operators = [
        {"theta": float(config[f"theta{i}"])}
        if config[f"op{i}"] == "U"
        else {"gate": config[f"op{i}"]}
        for i in range(n)
    ]
    psi0: str | list[float] = "epd"
    if config["psi0"] != "epd":
        basis, rest, codes = int(config["psi0"]), sum(family.qubits), []
        for q in family.qubits:  # the basis state as one code per player, big-endian
            rest -= q
            codes.append((basis >> rest) & ((1 << q) - 1))
        index = 0
        for code, k in zip(codes[:n], shape, strict=True):
            own = (k - 1).bit_length()
            index = (index << own) | (code & ((1 << own) - 1))
        psi0 = [0.0] * (1 << sum((k - 1).bit_length() for k in shape))
        psi0[index] = 1.0
    encoding = config["encoding"]
    if encoding == "hamming" and any(k != (k - 1).bit_length() + 1 for k in shape):
        encoding = "binary"
    return {
        "gamma": float(config["gamma"]),
        "operators": operators,
        "psi0": psi0,
        "encoding": encoding,
    }


def tuned_decider(config: Mapping[str, Any], family: Family) -> Callable[[WorldState], DecisionMsg]:
    """In-process decisions of the base method with ``config``'s circuit.

    Steps 1 and 2 do not depend on the circuit, so a state is decided once as is and again with
    the circuit (fitted to the game's shape) only when step 3 decided.
    """
    from qgdm_service.world.decide import decide

    def decide_with(state: WorldState) -> DecisionMsg:
        first = decide(state)
        if first.step != "expected_utility":
            return first
        shape = tuple(len(actions) for actions in first.game.actions)
        quantum = quantum_override(config, family, shape)
        return decide(msgspec.structs.replace(state, params={**state.params, "quantum": quantum}))

    return decide_with


def split_entry(entry: str) -> tuple[str, str]:
    """``"qgdm-g/conditional"`` -> ``("qgdm-g", "conditional")``; no suffix: the joint EU."""
    method, _, eu = entry.partition("/")
    return method, eu or "joint"


def eu_decider(eu: str) -> Callable[[WorldState], DecisionMsg]:
    """In-process decisions with ``params.eu = eu``."""
    from qgdm_service.world.decide import decide

    def decide_with(state: WorldState) -> DecisionMsg:
        return decide(msgspec.structs.replace(state, params={**state.params, "eu": eu}))

    return decide_with


@dataclass(frozen=True)
class Study:
    """A study file, read and checked."""

    output: Path
    base_method: str
    baselines: tuple[str, ...]
    compare: tuple[str, ...]
    """Methods played beside the tuned circuit; ``method/conditional``: with ``params.eu``."""
    training: range
    evaluation: range
    families: tuple[Family, ...]
    sampler_seed: int
    workers: int

    def compare_of(self, family: Family) -> tuple[str, ...]:
        """The methods played beside the tuned circuit in ``family``."""
        return self.compare if family.compare is None else family.compare

    def training_of(self, family: Family) -> range:
        """The training seeds of ``family`` (the first of the study's)."""
        return self.training[: family.training_episodes or len(self.training)]

    def evaluation_of(self, family: Family) -> range:
        """The evaluation seeds of ``family`` (the first of the study's)."""
        return self.evaluation[: family.evaluation_episodes or len(self.evaluation)]


def read_study(path: Path) -> Study:
    """The study in ``path`` (StudyError on a missing key, a bad value or overlapping seeds)."""
    try:
        raw = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise StudyError(f"{path}: {exc}") from None
    try:
        training = range(
            raw["training"]["seed"], raw["training"]["seed"] + raw["training"]["episodes"]
        )
        evaluation = range(
            raw["evaluation"]["seed"], raw["evaluation"]["seed"] + raw["evaluation"]["episodes"]
        )
        families = tuple(
            Family(
                f["scenario"],
                tuple(f["shape"]),
                int(f.get("trials", raw.get("trials", 20))),
                f.get("training_episodes"),
                f.get("evaluation_episodes"),
                tuple(f["compare"]) if "compare" in f else None,
            )
            for f in raw["family"]
        )
        study = Study(
            output=Path(raw["output"]),
            base_method=raw.get("base_method", "qgdm-g"),
            baselines=tuple(raw["baselines"]),
            compare=tuple(raw["compare"]),
            training=training,
            evaluation=evaluation,
            families=families,
            sampler_seed=int(raw.get("sampler_seed", 0)),
            workers=int(raw.get("workers", 1)),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise StudyError(f"{path}: missing or bad key {exc}") from None
    from qgdm_service.engine.pipeline import EU_MODES
    from qgdm_service.world.methods import METHODS, QUANTUM_METHODS

    unknown = sorted(
        entry
        for entry in {
            *study.baselines,
            *study.compare,
            *(e for f in families for e in f.compare or ()),
        }
        if split_entry(entry)[0] not in METHODS or split_entry(entry)[1] not in EU_MODES
    )
    if unknown or study.base_method not in QUANTUM_METHODS:
        raise StudyError(
            f"{path}: base_method must be one of {', '.join(QUANTUM_METHODS)} and baselines /"
            " compare known methods (method/conditional: with eu = conditional); unknown:"
            f" {', '.join(unknown) or study.base_method}"
        )
    if not training or not evaluation:
        raise StudyError(f"{path}: training and evaluation need at least one episode each")
    for f in families:
        for count, seeds in ((f.training_episodes, training), (f.evaluation_episodes, evaluation)):
            if count is not None and not 0 < count <= len(seeds):
                raise StudyError(
                    f"{path}: {f.scenario} may play 1 to {len(seeds)} of the study's episodes"
                    f" of a stage, not {count}"
                )
    if max(training.start, evaluation.start) < min(training.stop, evaluation.stop):
        raise StudyError(
            f"{path}: training seeds {training.start}-{training.stop - 1} overlap evaluation"
            f" seeds {evaluation.start}-{evaluation.stop - 1}"
        )
    return study
