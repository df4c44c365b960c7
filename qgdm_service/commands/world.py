"""``qgdm decide`` (one world state in, one decision out) and ``qgdm schema`` (JSON Schemas)."""

from __future__ import annotations

import argparse
import sys

import msgspec

from ..world.codec import decode_error
from ..world.handler import handle
from ..world.schema import DecisionMsg, ErrorMsg, WorldState
from . import read_input

SCHEMAS: dict[str, type[msgspec.Struct]] = {
    "world": WorldState,
    "decision": DecisionMsg,
    "error": ErrorMsg,
}
JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "decide",
        help="decide for the ego of one world-state message (JSON in, JSON out, in-process)",
        description="Read one world-state JSON message and print the decision message (a batch "
        "message: the batch reply, one decision or error per state, docs/protocol.md). Invalid "
        "input: exit code 2 and the structured error as one line of JSON on stderr "
        "(an internal failure: exit code 1, same form).",
    )
    p.add_argument("file", nargs="?", default="-", help="world-state JSON file, or - for stdin")
    p.add_argument("--pretty", action="store_true", help="indent the decision")
    p.set_defaults(func=run_decide)

    p = sub.add_parser(
        "schema",
        help="print the JSON Schema of the wire messages",
        description="Print the JSON Schema (draft 2020-12) of one message, or of all three in "
        "one object keyed by name.",
    )
    p.add_argument("message", nargs="?", choices=tuple(SCHEMAS), help="default: all three")
    p.set_defaults(func=run_schema)


def run_decide(args: argparse.Namespace) -> int:
    raw = read_input(args.file, "decide")
    if raw is None:
        return 2
    reply, ok = handle(raw)
    if not ok:
        sys.stderr.write(reply.decode() + "\n")
        return 1 if decode_error(reply).code == "internal" else 2
    sys.stdout.write((msgspec.json.format(reply, indent=2) if args.pretty else reply).decode())
    sys.stdout.write("\n")
    return 0


def message_schema(name: str) -> dict[str, object]:
    """The JSON Schema of message ``name`` (world, decision or error), with descriptions."""
    return {"$schema": JSON_SCHEMA_DIALECT, **msgspec.json.schema(SCHEMAS[name])}


def run_schema(args: argparse.Namespace) -> int:
    if args.message:
        doc: dict[str, object] = message_schema(args.message)
    else:
        doc = {name: message_schema(name) for name in SCHEMAS}
    sys.stdout.write(msgspec.json.format(msgspec.json.encode(doc), indent=2).decode() + "\n")
    return 0
