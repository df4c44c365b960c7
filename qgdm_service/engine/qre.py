"""The logit quantal response equilibrium (QRE) at a fixed rationality ``lam``.

Each player i plays ``sigma_i(a) ∝ exp(lam · V_i(a))`` against the others' strategies, where
``V_i(a)`` is its expected payoff of action a (McKelvey and Palfrey's logit QRE): the classical
model of boundedly rational, "noisy" players. ``lam = 0`` is uniform play; as ``lam`` grows the
principal branch (the curve of QREs that starts at the uniform profile) converges to a Nash
equilibrium. A game can have several QREs at one ``lam``; :func:`logit_qre` returns the first
point of the principal branch at ``lam`` (as Gambit's ``logit_solve_lambda`` does), found by
pseudo-arclength continuation from ``lam = 0``, so the answer is unique and deterministic.

The continuation costs 30-45 Newton evaluations. Most games met on the road have one QRE at
``lam``, which is then the branch's point: for 2x2 and 2x2x2 games :func:`logit_qre` first
tries to prove that (:mod:`.qre_unique`) and, where it can, solves for that point directly, in
microseconds; where it cannot (several QREs, or a bound too weak) it traces the branch. With
numba installed (the ``fast`` extra), a 2x2x2 game's uniqueness test and continuation run as
compiled loops (:mod:`.qre_kernels`) to the same bits, some 45 times faster.
"""

from __future__ import annotations

import itertools
import math
from types import ModuleType

import numpy as np

from .budget import UNLIMITED, Budget
from .compiled import import_compiled
from .game import GameError
from .qre_unique import (
    TOL,
    sigmoid,
    solve,
    triple_forms,
    unique_pair,
    unique_triple,
)

QRE_LAMBDA = 10.0
"""The rationality of ``cg-qre``, per unit of payoff (the driving payoffs lie in [0, 1]).

At 10 an advantage of 0.1 payoff (a tenth of the payoff range) makes the better action
e ≈ 2.7 times as likely, 0.3 about 20 times: players clearly prefer the better action but
still err between near ties, between uniform play (``lam = 0``, cg-epd) and a Nash
equilibrium (``lam -> inf``, close to cg-ms)."""
_TRACE_TOL = 1e-4
"""Newton move below which a traced point is on the branch (the point at ``lam``: 1e-12)."""
_MAX_CORRECTIONS = 6
_MAX_STEPS = 400
_MIN_STEP = 1e-7
_FIRST_STEP = 0.3
_MAX_STEP = 0.25
"""Longest step along the branch: longer ones can cross an S-shaped fold unseen (steps of 1.0
jumped folds of 4 of 1,277 road games onto another QRE)."""
_MAX_ACCEL = 2.0
_MAX_DIST = 0.4
_MAX_CONTRACTION = 0.6


class _Game:
    """The game flattened for the scalar loops below (the games are small: pure Python beats
    numpy's per-call overhead here by an order of magnitude)."""

    __slots__ = ("m", "n", "offsets", "profiles", "shape")

    def __init__(self, payoffs: np.ndarray) -> None:
        self.shape = payoffs.shape[1:]
        self.n = len(self.shape)
        offsets = [0]
        for k in self.shape:
            offsets.append(offsets[-1] + k - 1)
        self.offsets = offsets
        self.m = offsets[-1]
        flat = payoffs.reshape(self.n, -1).T.tolist()
        self.profiles = list(zip(np.ndindex(*self.shape), flat, strict=True))

    def strategies(self, y: list[float]) -> list[list[float]]:
        """Each player's mixed strategy from the stacked log-odds ``y``."""
        out = []
        for start, stop in itertools.pairwise(self.offsets):
            logits = [0.0, *y[start:stop]]
            top = max(logits)
            e = [math.exp(v - top) for v in logits]
            total = sum(e)
            out.append([v / total for v in e])
        return out

    def system(
        self, y: list[float], lam: float
    ) -> tuple[list[float], list[list[float]], list[float]]:
        """``H(y, lam)``, its Jacobian in ``y`` and ``D(y)`` (``dH/dlam = -D``)."""
        n, shape, offsets, m = self.n, self.shape, self.offsets, self.m
        sigma = self.strategies(y)
        values = [[0.0] * k for k in shape]  # V_i(a)
        # cells[i][j][a][b]: sigma_j(b) V_i(a | j plays b), for the players j that can move
        cells = [{j: [[0.0] * shape[j] for _ in range(shape[i])]
                  for j in range(n) if j != i and shape[j] > 1} for i in range(n)]  # fmt: skip
        for profile, u in self.profiles:
            probs = [sigma[j][a] for j, a in enumerate(profile)]
            for i in range(n):
                ai = profile[i]
                w = u[i]
                for j in range(n):
                    if j != i:
                        w *= probs[j]
                values[i][ai] += w
                for j, cell in cells[i].items():
                    cell[ai][profile[j]] += w
        d = [0.0] * m
        jac = [[0.0] * m for _ in range(m)]
        for i in range(n):
            v = values[i]
            for a in range(1, shape[i]):
                d[offsets[i] + a - 1] = v[a] - v[0]
        for i in range(n):
            for j, cell in cells[i].items():
                s_j = sigma[j]
                for a in range(1, shape[i]):
                    row = jac[offsets[i] + a - 1]
                    d_ia = d[offsets[i] + a - 1]
                    for b in range(1, shape[j]):
                        # dD_i[a]/dy_j[b] = sigma_j(b) (V_i(a | b) - V_i(0 | b) - D_i[a])
                        row[offsets[j] + b - 1] = -lam * (cell[a][b] - cell[0][b] - s_j[b] * d_ia)
        h = [y[r] - lam * d[r] for r in range(m)]
        for r in range(m):
            jac[r][r] += 1.0
        return h, jac, d


class _BinaryGame:
    """A game in which every player has 2 actions, as multilinear polynomials: ``D_i`` (the
    payoff advantage of action 1) is ``sum_S c_i[S] prod_{j in S} p_j`` over the sets S of the
    other players, ``p_j = sigma_j(1)``. Same interface as :class:`_Game`, 3-5x faster."""

    __slots__ = ("derivatives", "m", "terms")

    def __init__(self, payoffs: np.ndarray) -> None:
        n = payoffs.shape[0]
        self.m = n
        self.terms: list[list[tuple[int, float]]] = []  # per player: (set S as bits, c_i[S])
        self.derivatives: list[list[tuple[int, int, float]]] = []  # (j, S without j, c_i[S])
        for i in range(n):
            gain = np.moveaxis(payoffs[i], i, 0)
            gain = (gain[1] - gain[0]).reshape(-1).tolist()  # by the others' actions, big-endian
            others = [j for j in range(n) if j != i]
            delta = {}
            for index, value in enumerate(gain):
                bits = 0
                for position, j in enumerate(others):
                    if index >> (len(others) - 1 - position) & 1:
                        bits |= 1 << j
                delta[bits] = value
            terms = []
            for subset in delta:  # Möbius inversion: c[S] = sum_{B ⊆ S} (-1)^|S - B| delta[B]
                c = sum(
                    v * (-1) ** (subset ^ b).bit_count()
                    for b, v in delta.items()
                    if b & subset == b
                )
                if c:
                    terms.append((subset, c))
            self.terms.append(terms)
            self.derivatives.append(
                [(j, s ^ (1 << j), c) for s, c in terms for j in range(n) if s >> j & 1]
            )

    def strategies(self, y: list[float]) -> list[list[float]]:
        """Each player's mixed strategy from its log-odds of action 1."""
        return [[sigmoid(-v), sigmoid(v)] for v in y]

    def system(
        self, y: list[float], lam: float
    ) -> tuple[list[float], list[list[float]], list[float]]:
        """``H(y, lam)``, its Jacobian in ``y`` and ``D(y)``, as :meth:`_Game.system`."""
        n = self.m
        p = [sigmoid(v) for v in y]
        slope = [pj * (1.0 - pj) for pj in p]
        mono = [1.0] * (1 << n)  # mono[S] = prod_{j in S} p_j
        for s in range(1, 1 << n):
            low = (s & -s).bit_length() - 1
            mono[s] = mono[s & (s - 1)] * p[low]
        d = [sum(c * mono[s] for s, c in terms) for terms in self.terms]
        jac = []
        for i in range(n):
            row = [0.0] * n
            for j, rest, c in self.derivatives[i]:
                row[j] += c * mono[rest]
            row = [-lam * slope[j] * row[j] for j in range(n)]
            row[i] += 1.0
            jac.append(row)
        return [y[i] - lam * d[i] for i in range(n)], jac, d


class _PairGame:
    """A 2x2 game, ``D_0 = a_0 + b_0 p_1`` and ``D_1 = a_1 + b_1 p_0`` (``p_j = sigma_j(1)``):
    :class:`_BinaryGame`'s system written out for two players, about twice as fast."""

    __slots__ = ("a0", "a1", "b0", "b1", "m")

    def __init__(self, payoffs: np.ndarray) -> None:
        (u00, u01), (u10, u11) = payoffs[0].tolist()
        (v00, v01), (v10, v11) = payoffs[1].tolist()
        self.m = 2
        self.a0, self.a1 = u10 - u00, v01 - v00
        self.b0, self.b1 = u11 - u01 - self.a0, v11 - v10 - self.a1

    def strategies(self, y: list[float]) -> list[list[float]]:
        """Each player's mixed strategy from its log-odds of action 1."""
        return [[sigmoid(-v), sigmoid(v)] for v in y]

    def system(
        self, y: list[float], lam: float
    ) -> tuple[list[float], list[list[float]], list[float]]:
        """``H(y, lam)``, its Jacobian in ``y`` and ``D(y)``, as :meth:`_Game.system`."""
        y0, y1 = y
        p0, p1 = sigmoid(y0), sigmoid(y1)
        d0, d1 = self.a0 + self.b0 * p1, self.a1 + self.b1 * p0
        jac = [[1.0, -lam * self.b0 * p1 * (1.0 - p1)], [-lam * self.b1 * p0 * (1.0 - p0), 1.0]]
        return [y0 - lam * d0, y1 - lam * d1], jac, [d0, d1]


class _TripleGame:
    """A 2x2x2 game as three bilinear :data:`~.qre_unique.Form`: :class:`_BinaryGame`'s
    system written out for three players, about twice as fast."""

    __slots__ = ("forms", "m", "packed")

    def __init__(self, payoffs: np.ndarray) -> None:
        self.forms = triple_forms(payoffs)
        self.m = 3
        self.packed = np.array(self.forms, dtype=np.float64)
        """The forms as one ``(3, 7)`` array: what the compiled loops read."""

    def strategies(self, y: list[float]) -> list[list[float]]:
        """Each player's mixed strategy from its log-odds of action 1."""
        return [[sigmoid(-v), sigmoid(v)] for v in y]

    def system(
        self, y: list[float], lam: float
    ) -> tuple[list[float], list[list[float]], list[float]]:
        """``H(y, lam)``, its Jacobian in ``y`` and ``D(y)``, as :meth:`_Game.system`."""
        p = [sigmoid(v) for v in y]
        slope = [v * (1.0 - v) for v in p]
        h, d = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        jac = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        for i, j, k, c, cj, ck, cjk in self.forms:
            d[i] = c + cj * p[j] + ck * p[k] + cjk * p[j] * p[k]
            h[i] = y[i] - lam * d[i]
            jac[i][j] = -lam * (cj + cjk * p[k]) * slope[j]
            jac[i][k] = -lam * (ck + cjk * p[j]) * slope[k]
        return h, jac, d


def _unit(v: list[float]) -> list[float]:
    norm = math.sqrt(sum(x * x for x in v))
    return [x / norm for x in v]


def logit_qre(
    payoffs: np.ndarray, lam: float = QRE_LAMBDA, budget: Budget = UNLIMITED
) -> list[np.ndarray]:
    """Each player's strategy in the principal-branch logit QRE at ``lam`` (>= 0): directly
    where the game provably has one QRE there, else by continuation, which checks
    ``budget``'s deadline at every step (BudgetExceeded)."""
    return [np.array(s) for s in _strategies(payoffs, lam, budget)]


def _strategies(payoffs: np.ndarray, lam: float, budget: Budget) -> list[list[float]]:
    """:func:`logit_qre`'s strategies, as lists of floats."""
    if not (math.isfinite(lam) and lam >= 0.0):
        raise GameError(f"qre: lambda must be a finite number >= 0, got {lam}")
    if lam == 0.0:
        return [[1.0 / k] * k for k in payoffs.shape[1:]]
    budget.check()
    if payoffs.shape == (2, 2, 2):
        found = unique_pair(payoffs, lam)
        if found is not None:
            return found
    if payoffs.shape == (3, 2, 2, 2):
        if _compiled is None:  # a one-time cost, not this computation's (decide loads it first)
            budget.exclude(load_compiled())
        triple = _TripleGame(payoffs)
        found = unique_triple(payoffs, lam, _compiled or None, triple.forms, triple.packed)
        if found is not None:
            return found
        trace = _compiled_branch_point if _compiled else _branch_point
        return triple.strategies(trace(triple, lam, budget))
    shape = payoffs.shape[1:]
    if payoffs.shape == (2, 2, 2):
        game = _PairGame(payoffs)
    else:
        game = _BinaryGame(payoffs) if all(k == 2 for k in shape) else _Game(payoffs)
    return game.strategies(_branch_point(game, lam, budget))


_compiled: ModuleType | bool | None = None
"""The compiled continuation (:mod:`.qre_kernels`) once loaded, False without numba, None: not
looked for yet."""


def load_compiled() -> float:
    """Load the compiled continuation of 2x2x2 games (:mod:`.qre_kernels`) if numba is
    installed and this process has not yet; the seconds it took, 0 once done (a caller keeps it
    out of a request's time, as :func:`qgdm_service.world.decide.decide` does)."""
    global _compiled
    if _compiled is not None:
        return 0.0
    _compiled, seconds = import_compiled(".qre_kernels", __package__)  # False: no numba
    return seconds


def _compiled_branch_point(game: _TripleGame, end: float, budget: Budget) -> list[float]:
    """:func:`_branch_point` of a 2x2x2 game from the compiled loop, to the same bits (the
    budget checked before and after: the loop takes some 30 µs)."""
    assert isinstance(_compiled, ModuleType), "load_compiled() first"
    budget.check()
    status, y = _compiled.triple_branch(
        game.packed, end, TOL, _TRACE_TOL, _MAX_STEPS,
        _MAX_CORRECTIONS, _MIN_STEP, _FIRST_STEP, _MAX_STEP, _MAX_ACCEL, _MAX_DIST,
        _MAX_CONTRACTION,
    )  # fmt: skip
    budget.check()
    if status == _compiled.SINGULAR_TANGENT:
        raise np.linalg.LinAlgError("singular")
    if status != _compiled.TRACED:
        raise GameError(f"qre: the principal branch did not reach lambda = {end}")
    return y.tolist()


def _branch_point(
    game: _Game | _BinaryGame | _PairGame | _TripleGame, end: float, budget: Budget
) -> list[float]:
    """The log-odds of the first point of the principal branch at ``lam = end``.

    Predictor-corrector with the step control of Allgower and Georg (as Gambit's tracer):
    a step is refused and shortened when the corrector's first move is longer than
    ``_MAX_DIST`` or Newton contracts worse than ``_MAX_CONTRACTION``, so the corrector never
    lands on another branch; otherwise the step grows by up to ``_MAX_ACCEL``. The step that
    would pass ``end`` is cut to reach it, and corrected at ``lam = end`` exactly.
    """
    m = game.m
    y = [0.0] * m
    if m == 0:
        return y
    _, jy, d = game.system(y, 0.0)
    tangent = _unit([*d, 1.0])
    at_end = [0.0] * m + [1.0]  # the normal of the plane lam = end
    z = [*y, 0.0]
    step = _FIRST_STEP
    for _ in range(_MAX_STEPS):
        budget.check()
        last = z[-1] + step * tangent[-1] >= end
        if last:
            step = (end - z[-1]) / tangent[-1]
        guess = [zi + step * ti for zi, ti in zip(z, tangent, strict=True)]
        moved, decel = _corrected(
            game, guess, at_end if last else tangent, TOL if last else _TRACE_TOL
        )
        if moved is None:
            step /= _MAX_ACCEL
            if step < _MIN_STEP:
                break
            continue
        point, jy, d = moved
        if last:
            return point[:-1]
        # The tangent: the null vector of [J_y | -D], oriented like the previous one.
        jacobian = [[*row, -dr] for row, dr in zip(jy, d, strict=True)] + [tangent]
        tangent = _unit(solve(jacobian, [0.0] * m + [1.0]))
        z = point
        step = min(step / max(decel, 1.0 / _MAX_ACCEL), _MAX_STEP)
    raise GameError(f"qre: the principal branch did not reach lambda = {end}")


def _corrected(
    game: _Game | _BinaryGame | _PairGame | _TripleGame,
    guess: list[float],
    normal: list[float],
    tol: float,
) -> tuple[tuple[list[float], list[list[float]], list[float]] | None, float]:
    """Newton from ``guess`` onto the branch, within the plane through it normal to ``normal``.

    Returns the branch point (with the Jacobian and ``D`` of the last iterate, close enough
    for the next tangent; None if the step must be shortened) and the deceleration factor of
    the next step. Converged: a Newton move shorter than ``tol``.
    """
    z = guess
    decel = 1.0 / _MAX_ACCEL
    first = 0.0
    for iteration in range(_MAX_CORRECTIONS):
        h, jy, d = game.system(z[:-1], z[-1])
        if not all(map(math.isfinite, h)):
            break
        jacobian = [[*row, -dr] for row, dr in zip(jy, d, strict=True)] + [normal]
        along = sum(t * (zi - gi) for t, zi, gi in zip(normal, z, guess, strict=True))
        try:
            delta = solve(jacobian, [-x for x in h] + [-along])
        except np.linalg.LinAlgError:
            break
        z = [zi + di for zi, di in zip(z, delta, strict=True)]
        size = math.sqrt(sum(x * x for x in delta))
        if size < tol:
            return (z, jy, d), decel
        if iteration == 0:
            first = size
            if size > _MAX_DIST:
                break
            decel = max(decel, math.sqrt(size / _MAX_DIST) * _MAX_ACCEL)
        elif iteration == 1:
            contraction = size / first
            if contraction > _MAX_CONTRACTION:
                break
            decel = max(decel, math.sqrt(contraction / _MAX_CONTRACTION) * _MAX_ACCEL)
    return None, _MAX_ACCEL


def qre_joint(
    payoffs: np.ndarray, lam: float = QRE_LAMBDA, budget: Budget = UNLIMITED
) -> np.ndarray:
    """The joint distribution of the logit QRE at ``lam``: the product of its strategies, each
    cell's factors multiplied in player order (as ``np.multiply.outer`` over the players)."""
    sigma = _strategies(payoffs, lam, budget)
    cells = [1.0]
    for strategy in sigma:
        cells = [cell * p for cell in cells for p in strategy]
    return np.array(cells).reshape([len(strategy) for strategy in sigma])
