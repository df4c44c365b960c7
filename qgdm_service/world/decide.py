"""``decide(state) -> DecisionMsg``: the in-process decision for one world state.

Game methods: build the scenario's game (:mod:`.games`), its payoffs (:mod:`.payoffs`),
solve it with the engine's 3-step pipeline. Baselines (:mod:`.baselines`) answer the same
state with ``step = "baseline"``; ``cor-mp`` also reports the game it maximised over. Which
is which, and what each accepts, is in :mod:`.methods`.

How an action becomes a maneuver (each game action carries it, see ``games.base.Action``;
each scenario module builds its ego's actions):

* ``merge`` -> maneuver ``merge``, target lane 0, acceleration of the action (0: keep speed);
* ``accelerate`` / ``decelerate`` -> ``+params.accel`` / ``-params.decel``, same lane;
* ``lane_left`` / ``lane_right`` / ``idle`` (highway) -> the IDM acceleration behind the
  leader of the target lane, target lane = current lane +1 / -1 / +0;
* baselines give their own acceleration (IDM) and lane.

``target_speed = max(0, v + target_accel * horizon)``: the speed the action reaches at the end
of the prediction horizon.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from time import perf_counter_ns

import numpy as np

from ..engine import Budget, BudgetExceeded, Game, GameError, solve
from ..engine.qre import load_compiled as load_qre_kernels
from .adaptive import BASE_METHOD, shipped_table
from .baselines import BASELINES, SCORED_BASELINES
from .errors import QUOTED_MESSAGE_LIMIT, WorldError, clip
from .games.base import ScenarioGame
from .games.registry import build_game
from .methods import BASELINE_STEP, QUANTUM_METHODS, Method, lookup
from .params import Params, parse_params
from .payoffs import payoff_array, payoff_arrays
from .prediction import load_compiled
from .schema import DecisionMsg, GameInfo, WorldState

FALLBACK_STEP = "fallback"
"""The ``step`` of a decision the client's fallback rule took (no replica answered in time);
beside the pipeline's steps and ``BASELINE_STEP``, the last value a decision's step can take."""
COST_LIMIT_MS = 50.0
"""The largest estimated cost (ms, measured on the reference machine) of an exponential search a
decision may start; a costlier request is refused before computing (docs/protocol.md, Limits)."""
TIME_BUDGET_S = 0.2
"""Wall-clock time after which a decision's searches stop themselves, whatever their estimate
(below the 0.25 s a default client waits for one replica before it tries another)."""


def request_budget() -> Budget:
    """The budget of one message, from now: a batch's states share it (docs/protocol.md, Limits)."""
    return Budget(TIME_BUDGET_S, COST_LIMIT_MS)


def decide(state: WorldState, budget: Budget | None = None) -> DecisionMsg:
    """Decide the ego's maneuver for ``state`` with ``state.method`` (WorldError if invalid),
    within ``budget`` (default: a :func:`request_budget` of its own)."""
    budget = _ready(budget)
    staged = _stage(state, perf_counter_ns())
    start = perf_counter_ns()
    if staged.scored:
        staged.payoffs = payoff_array(staged.game, staged.params)
    return _decision(staged, budget, start)


def decide_many(
    states: Sequence[WorldState], budget: Budget | None = None
) -> list[DecisionMsg | Exception]:
    """:func:`decide` of each state, in order, its exception (a WorldError if the state is
    invalid) in its place; the states' searches share ``budget`` (default: one
    :func:`request_budget`).

    In stages, so that a batch's games share the payoff passes (:func:`.payoffs.payoff_arrays`):
    every state's game is built, then the payoffs of every game that needs them (the game
    methods', COR-MP's) are computed together, then each game is solved (or its baseline
    applied). Each decision is the one the state would get alone; its
    ``elapsed_us`` is its own stages plus its share of the shared payoff pass.
    """
    budget = _ready(budget)
    staged: list[_Staged | Exception] = []
    for state in states:
        start = perf_counter_ns()
        try:
            staged.append(_stage(state, start))
        except Exception as exc:  # reported in the state's place
            staged.append(exc)
    playing = [s for s in staged if isinstance(s, _Staged) and s.scored]
    if playing:
        start = perf_counter_ns()
        payoffs = _payoffs(playing)
        share = (perf_counter_ns() - start) / len(playing)
        for entry, u in zip(playing, payoffs, strict=True):
            entry.payoffs, entry.elapsed_ns = u, entry.elapsed_ns + share
    return [s if isinstance(s, Exception) else _finish(s, budget) for s in staged]


def load_kernels() -> float:
    """Load every compiled loop a decision may use (the ``fast`` extra: the payoff pass's,
    :mod:`.kernels`, and the engine's QRE continuation, :mod:`..engine.qre_kernels`) if numba
    is installed and this process has not yet; the seconds it took, 0 once done."""
    return load_compiled() + load_qre_kernels()


def _ready(budget: Budget | None) -> Budget:
    """``budget`` (default: a new :func:`request_budget`) once the compiled loops are
    loaded: a one-time cost per process, no request's own time or budget."""
    loading = load_kernels()
    if budget is None:
        return request_budget()
    budget.exclude(loading)
    return budget


@dataclass(slots=True, eq=False)
class _Staged:
    """A valid state on its way to its decision: its method, parameters and game."""

    state: WorldState
    method: Method
    params: Params
    game: ScenarioGame
    elapsed_ns: float
    """Time spent on this state so far."""
    scored: bool
    """Whether its method decides on the game's payoffs (a game method, COR-MP)."""
    payoffs: np.ndarray | Exception | None = None
    """The game's payoffs if ``scored`` (or why they could not be computed)."""


def _stage(state: WorldState, start: int) -> _Staged:
    """``state`` checked and its game built (WorldError if invalid)."""
    method = lookup(state.method)
    params = parse_params(state.params)
    if params.quantum is not None and not method.quantum:
        raise WorldError(
            "invalid_value",
            f"quantum parameters only apply to {' and '.join(QUANTUM_METHODS)}, "
            f"not {method.name!r}",
            "$.params.quantum",
        )
    if params.eu != "joint" and not method.game:
        raise WorldError(
            "invalid_value", f"eu only applies to game methods, not {method.name!r}", "$.params.eu"
        )
    game = build_game(state, params, keep_speed=method.keep_speed)
    scored = method.game or method.name in SCORED_BASELINES
    return _Staged(state, method, params, game, perf_counter_ns() - start, scored)


def _payoffs(playing: list[_Staged]) -> list[np.ndarray | Exception]:
    """The payoffs of every game, computed together; should that fail, each alone (so that
    the failure is reported for its own state only)."""
    try:
        return list(payoff_arrays([(s.game, s.params) for s in playing]))
    except Exception:
        out: list[np.ndarray | Exception] = []
        for s in playing:
            try:
                out.append(payoff_array(s.game, s.params))
            except Exception as exc:
                out.append(exc)
        return out


def _finish(staged: _Staged, budget: Budget) -> DecisionMsg | Exception:
    """The decision of a staged state (its game solved, or its baseline applied)."""
    try:
        return _decision(staged, budget, perf_counter_ns())
    except Exception as exc:  # reported in the state's place
        return exc


def _decision(staged: _Staged, budget: Budget, start: int) -> DecisionMsg:
    """Solve the staged game with its method (or apply its baseline), from ``start``."""
    state, method, params, game = staged.state, staged.method, staged.params, staged.game
    extra: dict[str, object] = {}
    u = staged.payoffs
    if isinstance(u, Exception):
        raise u
    if method.game:
        assert u is not None, "a game method's payoffs are computed before it is solved"
        labels = game.labels
        engine_method, quantum = method.name, params.quantum
        if method.adaptive:  # qgdm-a: qgdm-g with the learned circuit of this game's context
            engine_method, quantum = BASE_METHOD, shipped_table().circuit(game.scenario, u)
        try:
            result = solve(Game.of_floats(u, labels), engine_method, quantum, budget, eu=params.eu)
        except BudgetExceeded as exc:
            message = f"{exc}; lower params.players or choose another method"
            raise WorldError("too_expensive", message, "$.params") from None
        except GameError as exc:
            if params.quantum is None:
                raise
            # The engine's message quotes the offending value: cut it short.
            message = clip(str(exc), QUOTED_MESSAGE_LIMIT)
            raise WorldError("invalid_value", message, "$.params.quantum") from None
        action = game.actions[0][result.action]
        maneuver, accel, shift = action.maneuver, action.accel, action.lane_shift
        step = result.step
        info = GameInfo([list(a) for a in labels], u.tolist())
        p, eu = result.joint_probabilities, result.expected_utility
        extra = {
            "dominant": result.dominant,
            "pure_ne": [list(profile) for profile in result.pure_ne],
            "joint_probabilities": None if p is None else p.tolist(),
            "expected_utility": None if eu is None else eu.tolist(),
            "leakage": result.leakage,
        }
    else:
        if u is None:
            choice = BASELINES[method.name](game, params)
        else:
            choice = SCORED_BASELINES[method.name](game, params, u)
        maneuver, accel, shift = choice.maneuver, choice.accel, choice.lane_shift
        step, info = BASELINE_STEP, choice.game
        if choice.expected_utility is not None:
            extra = {"expected_utility": choice.expected_utility}
    return DecisionMsg(
        request_id=state.request_id,
        ego_id=state.ego_id,
        maneuver=maneuver,
        target_accel=accel,
        target_speed=max(0.0, game.frame.speed[0] + accel * params.horizon),
        target_lane=int(game.frame.lane[0]) + shift,
        method=method.name,
        step=step,
        players=list(game.players),
        elapsed_us=(staged.elapsed_ns + perf_counter_ns() - start) / 1e3,
        game=info,
        **extra,
    )
