"""One message, bytes to bytes: decode, decide, encode; never raises.

What the server, the clients and ``qgdm decide`` call. A message is one world state or a batch
of them (``qgdm.batch.v1``): each state of a batch is answered as if it came alone, so a
rejected one spoils none of the others. A :class:`WorldError` becomes its structured reply;
any other exception becomes an ``internal`` error reply.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .codec import (
    decode_batch,
    decode_world_state,
    encode,
    encode_batch_reply,
    encode_error,
    error_reply,
    is_batch,
)
from .decide import decide, decide_many, request_budget
from .errors import QUOTED_MESSAGE_LIMIT, WorldError, clip
from .schema import DecisionMsg, ErrorMsg, WorldState


class Handled(NamedTuple):
    """A message's reply and what it held, for the server's counters."""

    reply: bytes
    ok: bool
    """True: a decision or a batch reply; False: an error reply."""
    states: int
    """World states the message asked about (an unreadable message counts as one)."""
    rejected: list[bytes]
    """The error replies among the answers (the reply itself when it is one)."""


def handle(payload: bytes) -> tuple[bytes, bool]:
    """One message: ``(decision or batch-reply JSON, True)`` or ``(error JSON, False)``."""
    handled = respond(payload)
    return handled.reply, handled.ok


def respond(payload: bytes) -> Handled:
    """One message (a world state or a batch), with the counts the server reports."""
    if is_batch(payload):
        return _respond_batch(payload)
    reply, ok = _one(payload)
    return Handled(reply, ok, 1, [] if ok else [reply])


def _respond_batch(payload: bytes) -> Handled:
    """A batch: every state answered on its own, the answers in one reply, in order."""
    try:
        request_id, states = decode_batch(payload)
    except WorldError as exc:
        error = encode_error(error_reply(exc))
        return Handled(error, False, 1, [error])
    decoded: list[WorldState | Exception] = []
    for raw in states:
        try:
            decoded.append(decode_world_state(raw))
        except Exception as exc:  # answered in its place
            decoded.append(exc)
    valid = [state for state in decoded if isinstance(state, WorldState)]
    # One budget for the message: its states' searches share it.
    outcomes = iter(decide_many(valid, request_budget()))
    results = [
        _reply(state, state if isinstance(state, Exception) else next(outcomes))
        for state in decoded
    ]
    reply = encode_batch_reply(request_id, [out for out, _ok in results])
    return Handled(reply, True, len(results), [out for out, ok in results if not ok])


def _one(payload: bytes) -> tuple[bytes, bool]:
    """One world state: its decision or its error reply."""
    try:
        state = decode_world_state(payload)
    except Exception as exc:
        return _reply(exc, exc)
    try:
        outcome: DecisionMsg | Exception = decide(state)
    except Exception as exc:
        outcome = exc
    return _reply(state, outcome)


def _reply(state: WorldState | Exception, outcome: DecisionMsg | Exception) -> tuple[bytes, bool]:
    """The reply to one world state (``state``: the decoded state, or why it is unreadable):
    its decision or its error reply."""
    request_id = state.request_id if isinstance(state, WorldState) else None
    try:
        if isinstance(outcome, Exception):
            raise outcome
        _check_finite(outcome)
        return encode(outcome), True
    except WorldError as exc:
        return encode_error(error_reply(exc, request_id)), False
    except Exception as exc:
        text = clip(" ".join(str(exc).split()), QUOTED_MESSAGE_LIMIT)
        error = ErrorMsg("internal", f"{type(exc).__name__}: {text}", request_id=request_id)
        return encode_error(error), False


def _check_finite(decision: DecisionMsg) -> None:
    """Refuse to send a NaN or infinity (JSON would carry it as null)."""
    values = [decision.target_accel, decision.target_speed, decision.elapsed_us]
    values.extend(decision.expected_utility or ())
    if not all(map(math.isfinite, values)):
        raise ValueError(f"decision for {decision.request_id!r} holds a non-finite number")
