"""Wire codec: bytes to messages and back, nothing else.

``decode_world_state`` turns a payload into a vetted :class:`WorldState` or raises
:class:`WorldError` with a stable ``code`` and the JSON ``path`` of the offending value;
``encode`` / ``encode_error`` write replies. The whole request lives in :mod:`.handler`.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterator, Sequence
from typing import Annotated, Any

import msgspec

from .errors import WorldError, clip
from .schema import (
    BATCH_REPLY_SCHEMA,
    BATCH_SCHEMA,
    MAX_BATCH_STATES,
    MAX_PAYLOAD_BYTES,
    MAX_VEHICLES,
    SCENARIOS,
    WORLD_SCHEMA,
    DecisionMsg,
    ErrorMsg,
    WorldState,
)
from .vetting import unsupported_schema, vet


class _Header(msgspec.Struct):
    """The two fields read from a payload that failed to decode (for the error reply)."""

    request_id: Any = None
    schema: Any = None


_ENCODER = msgspec.json.Encoder()
_WORLD_DECODER = msgspec.json.Decoder(WorldState)
_DECISION_DECODER = msgspec.json.Decoder(DecisionMsg)
_ERROR_DECODER = msgspec.json.Decoder(ErrorMsg)
_HEADER_DECODER = msgspec.json.Decoder(_Header)

_AT_PATH = re.compile(r" - at `(\$[^`]*)`$")
_MISSING = re.compile(r"^Object missing required field `([^`]+)`$")
_BAD_TYPE = re.compile(r"^Expected `[^`]+`, got `[^`]+`$")
_BAD_ENUM = re.compile(r"^Invalid enum value ")
_MALFORMED_AT = re.compile(r"\(byte (\d+)\)")
_NON_FINITE_TOKENS = (b"NaN", b"Infinity")
_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def encode(msg: msgspec.Struct) -> bytes:
    """The JSON bytes of a schema message."""
    return _ENCODER.encode(msg)


def error_reply(error: WorldError, request_id: str | None = None) -> ErrorMsg:
    """The reply for ``error``; ``request_id`` defaults to the one read from the payload."""
    return ErrorMsg(
        code=error.code,
        message=error.message,
        path=error.path,
        request_id=error.request_id if request_id is None else request_id,
    )


def encode_error(error: ErrorMsg) -> bytes:
    """Encode an error reply, even one whose text cannot be encoded as UTF-8."""
    try:
        return _ENCODER.encode(error)
    except UnicodeEncodeError:
        error.message = error.message.encode("utf-8", "replace").decode()
        error.request_id = None
        return _ENCODER.encode(error)


def decode_world_state(payload: bytes | str) -> WorldState:
    """Parse and vet one world-state message; raise :class:`WorldError` on anything invalid."""
    if isinstance(payload, str):
        try:
            payload = payload.encode()
        except UnicodeEncodeError as exc:
            raise WorldError("malformed_json", f"payload is not valid UTF-8: {exc}") from None
    if len(payload) > MAX_PAYLOAD_BYTES:
        raise WorldError(
            "payload_too_large",
            f"payload is {len(payload)} bytes; the limit is {MAX_PAYLOAD_BYTES}",
        )
    try:
        state = _WORLD_DECODER.decode(payload)
    except msgspec.DecodeError as exc:
        raise _rejection(payload, exc) from None
    except RecursionError:
        raise _too_deep() from None
    vet(state)
    return state


def decode_decision(payload: bytes) -> DecisionMsg:
    """Parse a decision reply; raise :class:`WorldError` if it is not one."""
    return _decode_reply(_DECISION_DECODER, payload)


def decode_error(payload: bytes) -> ErrorMsg:
    """Parse an error reply; raise :class:`WorldError` if it is not one."""
    return _decode_reply(_ERROR_DECODER, payload)


def _decode_reply(decoder: msgspec.json.Decoder, payload: bytes):
    try:
        return decoder.decode(payload)
    except msgspec.DecodeError as exc:
        raise _translate(payload, exc) from None
    except RecursionError:
        raise _too_deep() from None


def _too_deep() -> WorldError:
    return WorldError("malformed_json", "JSON nested too deeply")


def _rejection(payload: bytes, exc: msgspec.DecodeError) -> WorldError:
    """The error for a world state msgspec refused, with its request_id when readable."""
    payload = bytes(payload)
    error = _translate(payload, exc)
    header = _read_header(payload)
    if header is not None:
        if isinstance(header.schema, str) and header.schema != WORLD_SCHEMA:
            error = unsupported_schema(header.schema, None)  # a newer message is not a broken one
        if isinstance(header.request_id, str):
            error.request_id = header.request_id[:128]
    return error


def _read_header(payload: bytes) -> _Header | None:
    try:
        return _HEADER_DECODER.decode(payload)
    except RecursionError:
        return None
    except msgspec.DecodeError:
        tree = _lenient_tree(payload)  # e.g. a NaN token makes the payload invalid JSON
        if not isinstance(tree, dict):
            return None
        return _Header(tree.get("request_id"), tree.get("schema"))


def _translate(payload: bytes, exc: msgspec.DecodeError) -> WorldError:
    """Map a msgspec error (its text names the path) to a stable code and path."""
    payload = bytes(payload)
    text = str(exc)
    if not isinstance(exc, msgspec.ValidationError):
        at = _MALFORMED_AT.search(text)
        if at and payload[int(at.group(1)) :].startswith(_NON_FINITE_TOKENS):
            path = _token_path(payload, int(at.group(1)))
            return WorldError("non_finite", "NaN and Infinity are not JSON numbers", path)
        return WorldError("malformed_json", text)
    found = _AT_PATH.search(text)
    path = found.group(1) if found else "$"
    detail = text[: found.start()] if found else text
    missing = _MISSING.match(detail)
    if missing:
        field = missing.group(1)
        return WorldError(
            "missing_field", f"required field {field!r} is missing", _join(path, field)
        )
    if detail == "Number out of range":
        infinite = _overflow_path(payload, path)
        if infinite is not None:
            return WorldError("non_finite", "number overflows to infinity", infinite)
        return WorldError("invalid_value", "number out of range", path)
    if _BAD_TYPE.match(detail):
        return WorldError("invalid_type", _json_words(detail), path)
    if _BAD_ENUM.match(detail) and path == "$.scenario":
        return WorldError(
            "unknown_scenario",
            f"{clip(detail)}; expected one of {', '.join(SCENARIOS)}",
            path,
        )
    if path == "$.vehicles" and f"length <= {MAX_VEHICLES}" in detail:
        return WorldError("too_many_vehicles", f"at most {MAX_VEHICLES} vehicles", path)
    return WorldError("invalid_value", _json_words(detail), path)


_JSON_NAMES = {"float": "number", "int": "integer", "str": "string", "bool": "boolean"}
_QUOTED_TYPE = re.compile(r"`(\w+)`")


def _json_words(detail: str) -> str:
    """msgspec's wording in JSON's terms: "Expected `float` > 0.0" -> "expected number > 0.0"."""
    text = _QUOTED_TYPE.sub(lambda m: _JSON_NAMES.get(m.group(1), m.group(1)), detail)
    return text[:1].lower() + text[1:]


_INFINITE = object()
_MARK = "\x00qgdm-non-finite\x00"


def _lenient_tree(payload: bytes) -> Any:
    """Parse with the stdlib, NaN / Infinity / overflowing numbers as a marker; None if invalid."""

    def parse_float(token: str) -> object:
        value = float(token)
        return value if math.isfinite(value) else _INFINITE

    try:
        return json.loads(payload, parse_constant=lambda _t: _INFINITE, parse_float=parse_float)
    except (ValueError, RecursionError):
        return None


def _paths(root: Any) -> Iterator[tuple[str, Any]]:
    """Every (JSON path, value) of a parsed document, in document order (no recursion)."""
    stack: list[tuple[str, Any]] = [("$", root)]
    while stack:
        path, node = stack.pop()
        yield path, node
        if isinstance(node, dict):
            stack.extend((_join(path, k), v) for k, v in reversed(node.items()))
        elif isinstance(node, list):
            stack.extend((f"{path}[{i}]", v) for i, v in reversed(list(enumerate(node))))


def _token_path(payload: bytes, offset: int) -> str:
    """The JSON path of the NaN / Infinity token msgspec stopped at (byte ``offset``)."""
    start = offset - 1 if payload[offset - 1 : offset] == b"-" else offset
    end = offset + (3 if payload[offset:].startswith(b"NaN") else 8)
    marked = payload[:start] + json.dumps(_MARK).encode() + payload[end:]
    return next((p for p, v in _paths(_lenient_tree(marked)) if v == _MARK), "$")


def _overflow_path(payload: bytes, reported: str) -> str | None:
    """Where msgspec's "Number out of range" at ``reported`` is an infinity; None if it is not.

    msgspec writes a dict value's path as ``[...]``: the first infinity under that prefix.
    """
    prefix = reported.split("[...]")[0]
    infinite = (p for p, v in _paths(_lenient_tree(payload)) if v is _INFINITE)
    if "[...]" not in reported:
        return reported if reported in infinite else None
    return next((p for p in infinite if p.startswith((f"{prefix}.", f"{prefix}["))), None)


def _join(path: str, key: str) -> str:
    """``path`` extended by object key ``key`` (a long key cut short: paths echo input)."""
    key = clip(key)
    if _IDENTIFIER.match(key):
        return f"{path}.{key}"
    return f"{path}[{json.dumps(key, ensure_ascii=False)}]"


# Batches: a message of many world states, a reply of one result per state.

BATCH_OVERHEAD_BYTES = 1024
"""Room a batch message's envelope takes besides its states (schema, request_id, brackets)."""


class _Kind(msgspec.Struct):
    """The one field that tells a batch from a world state."""

    schema: Any = None


class _BatchEnvelope(msgspec.Struct, forbid_unknown_fields=False):
    """A batch whose states are kept as raw JSON, so each is read (or refused) on its own."""

    schema: str
    states: Annotated[list[msgspec.Raw], msgspec.Meta(min_length=1, max_length=MAX_BATCH_STATES)]
    request_id: Annotated[str, msgspec.Meta(max_length=128)] = ""


class RawBatchReply(msgspec.Struct, forbid_unknown_fields=False):
    """A batch reply with its results still raw JSON (each a decision or an error)."""

    request_id: str
    results: list[msgspec.Raw]
    schema: str = BATCH_REPLY_SCHEMA


_KIND_DECODER = msgspec.json.Decoder(_Kind)
_BATCH_NAME = BATCH_SCHEMA.encode()
_BATCH_DECODER = msgspec.json.Decoder(_BatchEnvelope)
_BATCH_REPLY_DECODER = msgspec.json.Decoder(RawBatchReply)


def is_batch(payload: bytes) -> bool:
    """Whether ``payload`` is a batch message (its ``schema`` says so) within the size limit."""
    if len(payload) > MAX_PAYLOAD_BYTES:
        return False
    # A batch names its schema, literally or with escapes: bytes with neither are none (the
    # scan costs a tenth of a decode).
    if isinstance(payload, bytes) and _BATCH_NAME not in payload and b"\\" not in payload:
        return False
    try:
        return _KIND_DECODER.decode(payload).schema == BATCH_SCHEMA
    except (msgspec.DecodeError, RecursionError):
        return False


def decode_batch(payload: bytes) -> tuple[str, list[memoryview]]:
    """The request_id and the raw states of a payload :func:`is_batch` accepted; WorldError if
    the envelope is broken (no states, too many, not an array of objects...)."""
    try:
        batch = _BATCH_DECODER.decode(payload)
    except msgspec.DecodeError as exc:
        error = _translate(payload, exc)
        header = _read_header(bytes(payload))
        if header is not None and isinstance(header.request_id, str):
            error.request_id = header.request_id[:128]
        raise error from None
    except RecursionError:
        raise _too_deep() from None
    return batch.request_id, [memoryview(state) for state in batch.states]


def encode_batch(states: Sequence[bytes], request_id: str) -> bytes:
    """A batch message of ``states``, each the bytes of one JSON object (not checked here)."""
    head = b'{"schema":"' + BATCH_SCHEMA.encode() + b'","request_id":'
    return head + _ENCODER.encode(request_id) + b',"states":[' + b",".join(states) + b"]}"


def encode_batch_reply(request_id: str, results: Sequence[bytes]) -> bytes:
    """The reply to a batch: ``results`` (each a decision's or an error's JSON) in order."""
    head = b'{"request_id":' + _ENCODER.encode(request_id) + b',"results":['
    return head + b",".join(results) + b'],"schema":"' + BATCH_REPLY_SCHEMA.encode() + b'"}'


def decode_batch_reply(payload: bytes) -> RawBatchReply:
    """Parse a batch reply, its results left raw; raise :class:`WorldError` if it is not one."""
    return _decode_reply(_BATCH_REPLY_DECODER, payload)


def decode_result(result: bytes) -> DecisionMsg | ErrorMsg:
    """One result of a batch reply: a decision, else an error; WorldError if it is neither."""
    try:
        return _DECISION_DECODER.decode(result)
    except (msgspec.DecodeError, RecursionError):
        return decode_error(result)
