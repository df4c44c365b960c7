"""``qgdm decide`` and ``qgdm schema`` as a user runs them (real subprocesses)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from qgdm_service.world.schema import (
    BATCH_REPLY_SCHEMA,
    BATCH_SCHEMA,
    DECISION_SCHEMA,
    ERROR_SCHEMA,
    MAX_VEHICLES,
    METHODS,
)

ROOT = Path(__file__).resolve().parents[2]
QGDM = Path(sys.executable).with_name("qgdm")
EXAMPLES = sorted((ROOT / "examples" / "world").glob("*.json"))


def qgdm(*args: str, stdin: bytes | None = None) -> subprocess.CompletedProcess[bytes]:
    return subprocess.run(
        [str(QGDM), *args], input=stdin, capture_output=True, cwd=ROOT, timeout=60, check=False
    )


def conforms(value: object, schema: dict, root: dict) -> bool:
    """A small JSON Schema check (the keywords msgspec emits): ``value`` matches ``schema``."""
    if "$ref" in schema:
        name = schema["$ref"].removeprefix("#/$defs/")
        if not conforms(value, root["$defs"][name], root):
            return False
    if "anyOf" in schema and not any(conforms(value, s, root) for s in schema["anyOf"]):
        return False
    if "enum" in schema and value not in schema["enum"]:
        return False
    kind = schema.get("type")
    types = {"object": dict, "array": list, "string": str, "boolean": bool, "null": type(None)}
    if kind in types and not isinstance(value, types[kind]):
        return False
    if kind in ("number", "integer"):
        wanted = int if kind == "integer" else (int, float)
        if isinstance(value, bool) or not isinstance(value, wanted):
            return False
        if not schema.get("minimum", value) <= value <= schema.get("maximum", value):
            return False
        if "exclusiveMinimum" in schema and not value > schema["exclusiveMinimum"]:
            return False
    if kind == "string" and not schema.get("minLength", 0) <= len(value) <= schema.get(
        "maxLength", len(value)
    ):
        return False
    if kind == "array":
        if not schema.get("minItems", 0) <= len(value) <= schema.get("maxItems", len(value)):
            return False
        return all(conforms(item, schema.get("items", {}), root) for item in value)
    if kind == "object":
        if any(key not in value for key in schema.get("required", ())):
            return False
        props = schema.get("properties", {})
        return all(conforms(v, props[k], root) for k, v in value.items() if k in props)
    return True


@pytest.fixture(scope="module")
def schemas() -> dict:
    done = qgdm("schema")
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_schema_prints_the_three_messages_with_descriptions(schemas):
    assert set(schemas) == {"world", "decision", "error"}
    world = schemas["world"]["$defs"]
    assert world["WorldState"]["required"] == [
        "request_id", "time", "scenario", "method", "ego_id", "vehicles", "road"
    ]  # fmt: skip
    assert world["WorldState"]["properties"]["method"]["enum"] == list(METHODS)
    assert world["WorldState"]["properties"]["vehicles"]["maxItems"] == MAX_VEHICLES
    assert "right-most" in world["Vehicle"]["properties"]["lane"]["description"]
    for defs in (s["$defs"] for s in schemas.values()):
        for struct in defs.values():
            assert struct["description"]
            assert all(p.get("description") for p in struct["properties"].values())


def test_schema_of_one_message():
    done = qgdm("schema", "error")
    assert done.returncode == 0
    error = json.loads(done.stdout)
    assert error["$ref"] == "#/$defs/ErrorMsg"
    assert qgdm("schema", "nonsense").returncode == 2


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda p: p.stem)
def test_schema_accepts_the_examples(schemas, example):
    world = schemas["world"]
    value = json.loads(example.read_bytes())
    assert conforms(value, world, world)
    broken = {**value, "vehicles": [{**value["vehicles"][0], "length": -1.0}]}
    assert not conforms(broken, world, world)
    assert not conforms({k: v for k, v in value.items() if k != "road"}, world, world)


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda p: p.stem)
def test_decide_an_example_file(schemas, example):
    done = qgdm("decide", str(example.relative_to(ROOT)))
    assert done.returncode == 0, done.stderr
    assert done.stdout.count(b"\n") == 1
    decision = json.loads(done.stdout)
    assert decision["schema"] == DECISION_SCHEMA
    assert decision["request_id"] == json.loads(example.read_bytes())["request_id"]
    assert conforms(decision, schemas["decision"], schemas["decision"])


@pytest.mark.parametrize("method", METHODS)
def test_decide_every_method_on_every_example_from_stdin(method):
    """One process per method (each start loads the kernels): the examples go in as one batch
    message, which ``qgdm decide`` answers with one decision per state, in order."""
    requests = [{**json.loads(example.read_bytes()), "method": method} for example in EXAMPLES]
    batch = {"schema": BATCH_SCHEMA, "request_id": f"every-{method}", "states": requests}
    done = qgdm("decide", "-", stdin=json.dumps(batch).encode())
    assert done.returncode == 0, done.stderr
    reply = json.loads(done.stdout)
    assert reply["schema"] == BATCH_REPLY_SCHEMA and len(reply["results"]) == len(EXAMPLES)
    for request, decision in zip(requests, reply["results"], strict=True):
        assert decision["schema"] == DECISION_SCHEMA, (request["request_id"], decision)
        assert (decision["method"], decision["ego_id"]) == (method, request["ego_id"])
        assert decision["request_id"] == request["request_id"]


def test_decide_pretty_prints():
    done = qgdm("decide", "--pretty", str(EXAMPLES[0]))
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(b"{\n  ") and json.loads(done.stdout)


@pytest.mark.parametrize(
    ("stdin", "code", "path"),
    [
        (b"{not json", "malformed_json", "$"),
        (b'{"request_id": "r", "time": NaN}', "non_finite", "$.time"),
        (b'{"request_id": "r"}', "missing_field", "$.time"),
    ],
)
def test_decide_bad_input_gives_exit_2_and_one_json_line(schemas, stdin, code, path):
    done = qgdm("decide", stdin=stdin)
    assert done.returncode == 2
    assert done.stdout == b""
    assert done.stderr.count(b"\n") == 1
    error = json.loads(done.stderr)
    assert (error["code"], error["path"], error["schema"]) == (code, path, ERROR_SCHEMA)
    assert conforms(error, schemas["error"], schemas["error"])


def test_decide_unknown_method_keeps_the_request_id(schemas):
    request = json.loads(EXAMPLES[0].read_bytes())
    request["method"] = "magic"
    done = qgdm("decide", "-", stdin=json.dumps(request).encode())
    assert done.returncode == 2
    error = json.loads(done.stderr)
    assert (error["code"], error["request_id"]) == ("unknown_method", request["request_id"])


def test_decide_unreadable_file():
    done = qgdm("decide", "no/such/world.json")
    assert done.returncode == 2
    assert done.stderr.startswith(b"qgdm decide: error: cannot read no/such/world.json")
