"""Strict dominance, pure Nash equilibria and mixed Nash equilibria of normal-form games.

All functions take the payoff array of a :class:`~qgdm_service.engine.game.Game`, shape
``(n, k_0, ..., k_{n-1})``. Mixed equilibria are computed exactly where the spec asks for it:

* 2 players, any sizes: support enumeration over equal-size supports (each a small linear
  system, batched), plus singular supports by least squares;
* 3 players with 2 actions each: closed form — every pair of players mixing against a pure third
  player, and all three mixing (the indifference conditions reduce to one quadratic);
* anything larger: pure equilibria plus a numerical search (``scipy.optimize.least_squares``
  on every equal-size support profile), which may miss equilibria.

Every equilibrium returned has been verified: no player gains more than ``REGRET_TOL`` by a
unilateral deviation. Probabilities within ``PROB_TOL`` of zero are snapped to zero, so no
equilibrium is lost to a ``-1e-17`` coming out of a linear solve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from itertools import combinations, product

import numpy as np

TIE_TOL = 1e-12
"""Payoff differences up to this are ties (for strict dominance and best responses)."""
REGRET_TOL = 1e-9
"""Largest gain from a unilateral deviation that still counts as an equilibrium."""
PROB_TOL = 1e-9
"""Probabilities in ``[-PROB_TOL, 0)`` are snapped to zero; below that a support is invalid."""


@dataclass(frozen=True, slots=True, eq=False)
class MixedEquilibrium:
    """One Nash equilibrium as a probability vector per player (pure ones are one-hot)."""

    strategies: tuple[np.ndarray, ...]

    @property
    def support_size(self) -> int:
        """Total number of actions played with positive probability, over all players."""
        return sum(int((s > PROB_TOL).sum()) for s in self.strategies)

    def joint(self) -> np.ndarray:
        """The product distribution over profiles, shape ``(k_0, ..., k_{n-1})``."""
        p = self.strategies[0]
        for s in self.strategies[1:]:
            p = np.multiply.outer(p, s)
        return p


# --------------------------------------------------------------------------- dominance, pure NE


def strictly_dominant(payoffs: np.ndarray, player: int = 0) -> int | None:
    """The action of ``player`` strictly better than each other one against every profile."""
    u = np.moveaxis(payoffs[player], player, 0)
    k = u.shape[0]
    if k == 1:
        return 0
    u = u.reshape(k, -1)
    if k == 2:
        d = u[0] - u[1]
        if (d > TIE_TOL).all():
            return 0
        if (d < -TIE_TOL).all():
            return 1
        return None
    # An action is dominant iff its worst margin over every other action is positive.
    best = int(np.argmax(u.min(axis=1)))
    others = np.delete(u, best, axis=0)
    return best if ((u[best] - others) > TIE_TOL).all() else None


def best_response_mask(payoffs: np.ndarray, player: int) -> np.ndarray:
    """Boolean array over profiles: is ``player``'s action a best response to the others'?"""
    u = payoffs[player]
    return u >= u.max(axis=player, keepdims=True) - TIE_TOL


def pure_nash(payoffs: np.ndarray) -> list[tuple[int, ...]]:
    """All pure Nash equilibria (weak: ties allowed), in lexicographic order."""
    mask = best_response_mask(payoffs, 0)
    for i in range(1, payoffs.shape[0]):
        mask &= best_response_mask(payoffs, i)
    return [tuple(int(a) for a in row) for row in np.argwhere(mask)]


# --------------------------------------------------------------------------- mixed NE


def action_values(payoffs: np.ndarray, strategies: tuple[np.ndarray, ...], player: int) -> np.ndarray:
    """Expected payoff of each of ``player``'s pure actions against the others' mixed strategies."""
    u = payoffs[player]
    for j in range(len(strategies) - 1, -1, -1):
        if j != player:
            u = u @ strategies[j] if j == u.ndim - 1 else np.tensordot(u, strategies[j], ([j], [0]))
    return u


def regret(payoffs: np.ndarray, strategies: tuple[np.ndarray, ...]) -> float:
    """Largest gain any player gets by a unilateral deviation from ``strategies``."""
    worst = 0.0
    for i, s in enumerate(strategies):
        v = action_values(payoffs, strategies, i)
        worst = max(worst, float(v.max() - v @ s))
    return worst


def mixed_nash(payoffs: np.ndarray) -> list[MixedEquilibrium]:
    """Nash equilibria, pure and mixed (see the module docstring for exactness)."""
    n = payoffs.shape[0]
    shape = payoffs.shape[1:]
    if n == 1:
        return [_pure_as_mixed(p, shape) for p in pure_nash(payoffs)]
    if n == 2:
        return _two_player(payoffs)
    if n == 3 and shape == (2, 2, 2):
        return _three_player_binary(payoffs)
    return _numeric(payoffs)


def select_cg_ms(payoffs: np.ndarray, equilibria: list[MixedEquilibrium]) -> MixedEquilibrium:
    """The spec's CG-MS rule: largest total support, then higher ego payoff, then lexicographic."""
    if not equilibria:
        raise ValueError("no equilibrium to select from")

    def key(eq: MixedEquilibrium) -> tuple:
        ego = float((eq.joint() * payoffs[0]).sum())
        flat = tuple(round(float(x), 12) for s in eq.strategies for x in s)
        return (-eq.support_size, -round(ego, 12), flat)

    return min(equilibria, key=key)


def _pure_as_mixed(profile: tuple[int, ...], shape: tuple[int, ...]) -> MixedEquilibrium:
    strategies = []
    for a, k in zip(profile, shape, strict=True):
        s = np.zeros(k)
        s[a] = 1.0
        strategies.append(s)
    return MixedEquilibrium(tuple(strategies))


def _clean(s: np.ndarray) -> np.ndarray | None:
    """Snap tiny negatives to zero and renormalise; ``None`` if ``s`` is not a distribution."""
    if not np.isfinite(s).all() or (s < -PROB_TOL).any():
        return None
    s = np.where(s < PROB_TOL, 0.0, s)
    total = s.sum()
    if total <= 0.0:
        return None
    return s / total


class _Collector:
    """Verified, de-duplicated equilibria in discovery order."""

    def __init__(self, payoffs: np.ndarray) -> None:
        self.payoffs = payoffs
        self.seen: set[tuple[float, ...]] = set()
        self.found: list[MixedEquilibrium] = []

    def offer(self, strategies: list[np.ndarray] | tuple[np.ndarray, ...]) -> None:
        cleaned = []
        for s in strategies:
            c = _clean(np.asarray(s, dtype=float))
            if c is None:
                return
            cleaned.append(c)
        key = tuple(round(float(x), 9) for s in cleaned for x in s)
        if key in self.seen:
            return
        strategies = tuple(cleaned)
        if regret(self.payoffs, strategies) <= REGRET_TOL:
            self.seen.add(key)
            self.found.append(MixedEquilibrium(strategies))


@cache
def _support_systems(k0: int, k1: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays of every (row support, column support) pair of size m."""
    rows = np.array(list(combinations(range(k0), m)), dtype=np.intp)
    cols = np.array(list(combinations(range(k1), m)), dtype=np.intp)
    pairs = np.array(list(product(range(len(rows)), range(len(cols)))), dtype=np.intp)
    return rows[pairs[:, 0]], cols[pairs[:, 1]]


def _indifference_batch(m_payoffs: np.ndarray) -> np.ndarray:
    """Systems ``[M -1; 1 0] [s; v] = [0; 1]`` for each (P, m, m) block in ``m_payoffs``."""
    p, m, _ = m_payoffs.shape
    system = np.zeros((p, m + 1, m + 1))
    system[:, :m, :m] = m_payoffs
    system[:, :m, m] = -1.0
    system[:, m, :m] = 1.0
    return system


def _solve_batch(system: np.ndarray) -> np.ndarray:
    """Solve each system of a batch; singular ones by least squares (degenerate games)."""
    rhs = np.zeros(system.shape[:2])
    rhs[:, -1] = 1.0
    det = np.linalg.det(system)
    regular = np.abs(det) > 1e-13
    out = np.empty_like(rhs)
    if regular.any():
        out[regular] = np.linalg.solve(system[regular], rhs[regular][..., None])[..., 0]
    for idx in np.flatnonzero(~regular):
        out[idx] = np.linalg.lstsq(system[idx], rhs[idx], rcond=None)[0]
    return out


def _two_player(payoffs: np.ndarray) -> list[MixedEquilibrium]:
    a, b = payoffs[0], payoffs[1]
    k0, k1 = a.shape
    found = _Collector(payoffs)
    for profile in pure_nash(payoffs):
        found.offer(_pure_as_mixed(profile, (k0, k1)).strategies)
    for m in range(2, min(k0, k1) + 1):
        rows, cols = _support_systems(k0, k1, m)
        # y (column player) makes the row player indifferent on its support, and vice versa.
        a_blocks = a[rows[:, :, None], cols[:, None, :]]
        b_blocks = b[rows[:, :, None], cols[:, None, :]]
        y_sol = _solve_batch(_indifference_batch(a_blocks))[:, :m]
        x_sol = _solve_batch(_indifference_batch(np.swapaxes(b_blocks, 1, 2)))[:, :m]
        plausible = (x_sol >= -PROB_TOL).all(axis=1) & (y_sol >= -PROB_TOL).all(axis=1)
        for idx in np.flatnonzero(plausible):
            x = np.zeros(k0)
            y = np.zeros(k1)
            x[rows[idx]] = x_sol[idx]
            y[cols[idx]] = y_sol[idx]
            found.offer((x, y))
    return found.found


def _bilinear(d: list[list[float]]) -> tuple[float, float, float, float]:
    """Coefficients (c, p, q, pq) of sum_{a,b} w_a(p) w_b(q) d[a][b], w_0(p) = p, w_1(p) = 1-p."""
    return (
        d[1][1],
        d[0][1] - d[1][1],
        d[1][0] - d[1][1],
        d[0][0] - d[0][1] - d[1][0] + d[1][1],
    )


def _three_player_binary(payoffs: np.ndarray) -> list[MixedEquilibrium]:
    """Exact equilibria of a 2x2x2 game; p_i denotes the probability of player i's action 0."""
    found = _Collector(payoffs)
    for profile in pure_nash(payoffs):
        found.offer(_pure_as_mixed(profile, (2, 2, 2)).strategies)
    u = payoffs.tolist()

    def strat(p: float) -> np.ndarray:
        return np.array([p, 1.0 - p])

    # Two players mix against a pure third one: a 2x2 interior equilibrium of the subgame.
    for k in range(3):
        i, j = (x for x in range(3) if x != k)
        for s in (0, 1):

            def sub(player: int, ai: int, aj: int, k: int = k, i: int = i, j: int = j, s: int = s) -> float:
                idx = [0, 0, 0]
                idx[i], idx[j], idx[k] = ai, aj, s
                return u[player][idx[0]][idx[1]][idx[2]]

            den_j = sub(i, 0, 0) - sub(i, 0, 1) - sub(i, 1, 0) + sub(i, 1, 1)
            den_i = sub(j, 0, 0) - sub(j, 0, 1) - sub(j, 1, 0) + sub(j, 1, 1)
            if abs(den_i) <= TIE_TOL or abs(den_j) <= TIE_TOL:
                continue
            p_j = (sub(i, 1, 1) - sub(i, 0, 1)) / den_j
            p_i = (sub(j, 1, 1) - sub(j, 1, 0)) / den_i
            if -PROB_TOL <= p_i <= 1 + PROB_TOL and -PROB_TOL <= p_j <= 1 + PROB_TOL:
                strategies = [None, None, None]
                strategies[i], strategies[j] = strat(p_i), strat(p_j)
                strategies[k] = np.eye(2)[s]
                found.offer(strategies)

    # All three mix. Player i's indifference D_i is bilinear in the other two probabilities.
    def diff(i: int) -> tuple[float, float, float, float]:
        j, k = (x for x in range(3) if x != i)
        d = [[0.0, 0.0], [0.0, 0.0]]
        for aj, ak in product((0, 1), repeat=2):
            hi = [0, 0, 0]
            hi[j], hi[k] = aj, ak
            lo = list(hi)
            hi[i], lo[i] = 0, 1
            d[aj][ak] = u[i][hi[0]][hi[1]][hi[2]] - u[i][lo[0]][lo[1]][lo[2]]
        return _bilinear(d)

    c0, b0, g0, e0 = diff(0)  # D_0 = c0 + b0 p1 + g0 p2 + e0 p1 p2
    c1, b1, g1, e1 = diff(1)  # D_1 = c1 + b1 p0 + g1 p2 + e1 p0 p2
    c2, b2, g2, e2 = diff(2)  # D_2 = c2 + b2 p0 + g2 p1 + e2 p0 p1
    # From D_0 = 0: p1 = N1(p2) / Q1(p2); from D_1 = 0: p0 = N0(p2) / Q0(p2); all linear in p2.
    n1, q1 = (-c0, -g0), (b0, e0)
    n0, q0 = (-c1, -g1), (b1, e1)

    def mul(f: tuple[float, float], g: tuple[float, float]) -> tuple[float, float, float]:
        return (f[0] * g[0], f[0] * g[1] + f[1] * g[0], f[1] * g[1])

    # D_2 * Q0 * Q1 = c2 Q0 Q1 + b2 N0 Q1 + g2 N1 Q0 + e2 N0 N1: a quadratic in p2.
    terms = [mul(q0, q1), mul(n0, q1), mul(n1, q0), mul(n0, n1)]
    poly = [c2 * terms[0][d] + b2 * terms[1][d] + g2 * terms[2][d] + e2 * terms[3][d] for d in range(3)]
    candidates = _quadratic_roots(*poly)
    if candidates is None:  # identically zero: a continuum; sample it
        candidates = [0.25, 0.5, 0.75]
    # Where Q0 or Q1 vanishes the division above is void: those p2 values are checked apart.
    for q in (q0, q1):
        if abs(q[1]) > TIE_TOL:
            candidates.append(-q[0] / q[1])
    lin = lambda f, x: f[0] + f[1] * x  # noqa: E731
    for p2 in candidates:
        if not -PROB_TOL <= p2 <= 1 + PROB_TOL:
            continue
        den0, den1 = lin(q0, p2), lin(q1, p2)
        if abs(den0) > TIE_TOL and abs(den1) > TIE_TOL:
            pairs = [(lin(n0, p2) / den0, lin(n1, p2) / den1)]
        elif abs(den0) > TIE_TOL:  # p1 free: D_2 is linear in p1 once p0 is known
            p0 = lin(n0, p2) / den0
            slope = g2 + e2 * p0
            pairs = [(p0, -(c2 + b2 * p0) / slope)] if abs(slope) > TIE_TOL else []
        elif abs(den1) > TIE_TOL:  # p0 free
            p1 = lin(n1, p2) / den1
            slope = b2 + e2 * p1
            pairs = [(-(c2 + g2 * p1) / slope, p1)] if abs(slope) > TIE_TOL else []
        else:
            pairs = []
        for p0, p1 in pairs:
            found.offer([strat(p0), strat(p1), strat(p2)])
    return found.found


def _quadratic_roots(c: float, b: float, a: float) -> list[float] | None:
    """Real roots of ``a x^2 + b x + c``; ``None`` when the polynomial is identically zero."""
    scale = max(abs(a), abs(b), abs(c))
    if scale <= TIE_TOL:
        return None
    a, b, c = a / scale, b / scale, c / scale
    if abs(a) <= 1e-12:
        return [] if abs(b) <= 1e-12 else [-c / b]
    disc = b * b - 4 * a * c
    if disc < -1e-12:
        return []
    root = math.sqrt(max(disc, 0.0))
    # Numerically stable pair of roots.
    qv = -0.5 * (b + math.copysign(root, b))
    roots = [qv / a]
    if qv != 0.0:
        roots.append(c / qv)
    return roots


def _numeric(payoffs: np.ndarray) -> list[MixedEquilibrium]:
    """Pure equilibria plus a least-squares search on every equal-size support profile."""
    from scipy.optimize import least_squares

    shape = payoffs.shape[1:]
    found = _Collector(payoffs)
    for profile in pure_nash(payoffs):
        found.offer(_pure_as_mixed(profile, shape).strategies)
    for m in range(2, min(shape) + 1):
        for supports in product(*(combinations(range(k), m) for k in shape)):

            def unpack(z: np.ndarray, supports: tuple = supports) -> list[np.ndarray]:
                strategies = []
                for i, sup in enumerate(supports):
                    s = np.zeros(shape[i])
                    s[list(sup)] = z[i * m : (i + 1) * m]
                    strategies.append(s)
                return strategies

            def residual(z: np.ndarray, supports: tuple = supports) -> np.ndarray:
                strategies = tuple(unpack(z))
                res = []
                for i, sup in enumerate(supports):
                    v = action_values(payoffs, strategies, i)[list(sup)]
                    res.extend(v[1:] - v[0])
                    res.append(strategies[i].sum() - 1.0)
                return np.array(res)

            z0 = np.full(len(shape) * m, 1.0 / m)
            sol = least_squares(residual, z0, bounds=(0.0, 1.0), xtol=1e-15, ftol=1e-15, gtol=1e-15)
            found.offer(unpack(sol.x))
    return found.found
