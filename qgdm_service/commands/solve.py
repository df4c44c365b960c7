"""``qgdm solve [FILE|-]``: one JSON game in, one JSON decision out (the engine alone)."""

from __future__ import annotations

import argparse
import json
import math

from ..engine import Game, GameError, solve
from . import fail, read_input

FIELDS = {"actions", "payoffs", "method", "quantum"}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "solve",
        help="decide the ego's action in one normal-form game (JSON in, JSON out)",
        description="Read one JSON game {actions, payoffs, method, quantum?} and print one JSON "
        "decision. Invalid input: exit code 2 and a one-line message on stderr.",
    )
    p.add_argument("file", nargs="?", default="-", help="game JSON file, or - for stdin (default)")
    p.set_defaults(func=run)


def _reject_constant(token: str) -> float:
    raise ValueError(f"{token} is not a finite number")


def run(args: argparse.Namespace) -> int:
    raw = read_input(args.file, "solve")
    if raw is None:
        return 2
    try:
        request = json.loads(raw, parse_constant=_reject_constant)
    except (ValueError, UnicodeDecodeError, RecursionError) as exc:
        return fail("solve", f"invalid JSON: {exc}")
    if not isinstance(request, dict):
        return fail("solve", "expected a JSON object {actions, payoffs, method, quantum?}")
    unknown = set(request) - FIELDS
    if unknown:
        return fail("solve", f"unknown field(s): {', '.join(sorted(unknown))}")
    if "payoffs" not in request:
        return fail("solve", "missing field: payoffs")
    method = request.get("method", "qgdm-g")
    if not isinstance(method, str):
        return fail("solve", f"method: expected a string, got {method!r}")
    actions = request.get("actions")
    if actions is not None and (
        not isinstance(actions, list)
        or not all(isinstance(p, list) and all(isinstance(a, str) for a in p) for p in actions)
    ):
        return fail("solve", "actions: expected a list of label lists, one per player")
    quantum = request.get("quantum")
    if quantum is not None and not isinstance(quantum, dict):
        return fail("solve", "quantum: expected an object {gamma, operators, psi0, encoding}")
    try:
        game = Game.create(request["payoffs"], actions)
        decision = solve(game, method, quantum)
    except GameError as exc:
        return fail("solve", str(exc))
    out = decision.to_dict()
    if not all(math.isfinite(x) for x in out["expected_utility"] or ()):
        return fail("solve", "expected utility is not finite")
    print(json.dumps(out))
    return 0
