"""The options of the world model (a world state's ``params``), their defaults and bounds.

Each block is a frozen msgspec Struct whose fields carry their allowed range, so a field's
name, type, default and bounds are written once. :func:`parse_params` validates a request's
``params`` object against them and reports the first bad value as ``invalid_value`` with its
JSON path (``$.params.weights.safety``). docs/payoffs.md explains what each option does.
"""

from __future__ import annotations

import itertools
import re
from typing import Annotated, Any, Literal

import msgspec

from .errors import WorldError, clip


def _range(low: float, high: float) -> msgspec.Meta:
    return msgspec.Meta(ge=low, le=high)


Weight = Annotated[float, _range(0.0, 100.0)]


class Weights(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Weights of the payoff resources (see docs/payoffs.md)."""

    safety: Weight = 0.5
    comfort: Weight = 0.2
    efficiency: Weight = 0.3
    objective: Weight = 0.3
    energy: Weight = 0.1


class IdmParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Intelligent Driver Model parameters (``v0`` None: the desired speed)."""

    a: Annotated[float, _range(0.1, 20.0)] = 1.5
    b: Annotated[float, _range(0.1, 20.0)] = 2.0
    T: Annotated[float, _range(0.0, 10.0)] = 1.5
    s0: Annotated[float, _range(0.0, 50.0)] = 2.0
    delta: Annotated[float, _range(0.5, 20.0)] = 4.0
    v0: Annotated[float, _range(0.1, 150.0)] | None = None


LaneChangeProfile = Annotated[
    tuple[tuple[Annotated[float, _range(0.0, 10.0)], Annotated[float, _range(0.0, 1.0)]], ...],
    msgspec.Meta(min_length=2, max_length=64),
]
"""A lateral profile: from ``(0, 0)``, times increasing, shares non-decreasing, to share 1."""


class Params(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Every option of the world model, with its default and its allowed range."""

    horizon: Annotated[float, _range(0.1, 10.0)] = 3.0
    steps: Annotated[int, _range(1, 20)] = 6
    lane_change_time: Annotated[float, _range(0.1, 10.0)] = 2.0
    lane_change_profile: LaneChangeProfile | None = None
    """How a lane change moves sideways, as the front end executes it: ``(t, share)`` points
    (s, share of the lane width done), linear between them; None: linear over
    ``lane_change_time``. Given, it replaces ``lane_change_time`` (its last ``t``)."""
    players: Annotated[int, _range(0, 4)] | None = None
    window: Annotated[float, _range(1.0, 1000.0)] = 50.0
    accel: Annotated[float, _range(0.0, 10.0)] = 1.5
    decel: Annotated[float, _range(0.0, 10.0)] = 2.0
    desired_speed: Annotated[float, _range(0.1, 150.0)] | None = None
    safe_gap: Annotated[float, _range(0.0, 100.0)] = 2.0
    safe_headway: Annotated[float, _range(0.0, 10.0)] = 1.0
    ttc_ref: Annotated[float, _range(0.1, 60.0)] = 3.0
    comfort_accel: Annotated[float, _range(0.1, 50.0)] = 3.0
    energy_power: Annotated[float, _range(0.1, 1e4)] = 60.0
    urgency_distance: Annotated[float, _range(1.0, 1e4)] = 100.0
    urgency_wait: Annotated[float, _range(0.1, 1e4)] = 5.0
    urgency_gain: Annotated[float, _range(0.0, 100.0)] = 3.0
    waited: Annotated[float, _range(0.0, 1e6)] | None = None
    apriori_lane: Annotated[int, _range(-1, 15)] | None = None
    weights: Weights = Weights()
    idm: IdmParams = IdmParams()
    mobil_politeness: Annotated[float, _range(0.0, 10.0)] = 0.5
    mobil_threshold: Annotated[float, _range(0.0, 50.0)] = 0.2
    mobil_b_safe: Annotated[float, _range(0.1, 50.0)] = 4.0
    quantum: dict[str, Any] | None = None
    """The quantum game methods' circuit options, checked by the engine."""
    eu: Literal["joint", "conditional"] = "joint"
    """Step 3's expected utility under the joint ``p`` (the paper) or ``p(a_-0 | a)``."""


DEFAULT_PARAMS = Params()


def lane_change_phases(
    lane_change_time: float, profile: tuple[tuple[float, float], ...] | None
) -> tuple[float, float]:
    """When a lane change is half across and when it ends, s: from the lateral ``profile`` if
    one is given, else a linear move over ``lane_change_time``."""
    if profile is None:
        return 0.5 * lane_change_time, lane_change_time
    for (t0, s0), (t1, s1) in itertools.pairwise(profile):
        if s1 >= 0.5:
            return t0 + (t1 - t0) * (0.5 - s0) / (s1 - s0), profile[-1][0]
    return profile[-1][0], profile[-1][0]  # unreachable: a valid profile ends at share 1


_BLOCKS: dict[str, type[msgspec.Struct]] = {"$": Params, "$.weights": Weights, "$.idm": IdmParams}
_AT = re.compile(r" - at `(\$[^`]*)`$")
_UNKNOWN = re.compile(r"^Object contains unknown field `(.*)`$", re.DOTALL)
_OUT_OF_RANGE = re.compile(r"^Expected `\w+` [<>]=")
_JSON_NAMES = {"float": "number", "int": "integer", "str": "string", "bool": "boolean"}
_QUOTED_TYPE = re.compile(r"`([\w |]+)`")


def parse_params(raw: dict[str, Any]) -> Params:
    """The world state's ``params`` as :class:`Params`; WorldError on unknown keys or values."""
    if not raw:
        return DEFAULT_PARAMS
    try:
        params = msgspec.convert(raw, Params)
    except msgspec.ValidationError as exc:
        raise _invalid(str(exc), raw) from None
    w = params.weights
    if w.comfort + w.efficiency + w.objective + w.energy <= 0.0 or w.safety > 1.0:
        raise WorldError(
            "invalid_value",
            "weights: safety must be <= 1 and the other weights must not all be 0",
            "$.params.weights",
        )
    if params.lane_change_profile is not None:
        _check_profile(params.lane_change_profile)
    return params


def _check_profile(profile: tuple[tuple[float, float], ...]) -> None:
    """WorldError unless ``profile`` starts at ``(0, 0)``, moves forward in time, never back
    sideways, and ends the lane change (share 1)."""
    times, shares = zip(*profile, strict=True)
    ordered = all(a < b for a, b in itertools.pairwise(times)) and all(
        a <= b for a, b in itertools.pairwise(shares)
    )
    if profile[0] != (0.0, 0.0) or shares[-1] != 1.0 or not ordered:
        raise WorldError(
            "invalid_value",
            "lane_change_profile: (t, share) points from (0, 0), t increasing, share"
            " non-decreasing, ending at share 1",
            "$.params.lane_change_profile",
        )


def _invalid(text: str, raw: dict[str, Any]) -> WorldError:
    """msgspec's complaint about ``params`` as an ``invalid_value`` at its ``$.params`` path."""
    found = _AT.search(text)
    where = found.group(1) if found else "$"
    detail = text[: found.start()] if found else text
    path = "$.params" + where[1:]
    unknown = _UNKNOWN.match(detail)
    if unknown:
        key = clip(unknown.group(1))
        known = ", ".join(_names(_BLOCKS[where]))
        return WorldError("invalid_value", f"unknown key {key!r}; known: {known}", f"{path}.{key}")
    if _OUT_OF_RANGE.match(detail) and "[" not in where:  # a profile point: generic text
        keys = where[2:].split(".")
        value, kind = raw, msgspec.inspect.type_info(Params)
        for key in keys:
            value = value[key]
            kind = next(f.type for f in kind.fields if f.name == key)
        if isinstance(kind, msgspec.inspect.UnionType):  # an optional key: ``T | None``
            kind = kind.types[0]
        return WorldError("invalid_value", f"{value!r} is outside [{kind.ge}, {kind.le}]", path)
    words = _QUOTED_TYPE.sub(
        lambda m: " or ".join(_JSON_NAMES.get(t, t) for t in m.group(1).split(" | ")), detail
    )
    return WorldError("invalid_value", words[:1].lower() + words[1:], path)


def _names(block: type[msgspec.Struct]) -> list[str]:
    return [field.name for field in msgspec.structs.fields(block)]
