"""Strict dominance, pure Nash equilibria and mixed Nash equilibria of normal-form games.

All functions take the payoff array of a :class:`~qgdm_service.engine.game.Game`, shape
``(n, k_0, ..., k_{n-1})``. Mixed equilibria are computed exactly where the spec asks for it:

* 2 players, any sizes: support enumeration over equal-size supports (each a small linear
  system, batched), plus singular supports by least squares;
* 3 players with 2 actions each: closed form — every pair of players mixing against a pure third
  player, and all three mixing (the indifference conditions reduce to one quadratic);
* anything larger: exact for every equilibrium in which some player plays a pure action (that
  player is fixed and the smaller game solved recursively), plus a numerical search
  (``scipy.optimize.least_squares``) for those in which every player mixes, which may miss some.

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


SMALL_GAME = 64
"""Games with at most this many profiles are solved on Python floats (numpy calls cost more)."""


@cache
def profiles(shape: tuple[int, ...]) -> tuple[tuple[int, ...], ...]:
    """Every profile of a game of this shape, in C (flat index) order."""
    return tuple(product(*(range(k) for k in shape)))


@cache
def deviation_groups(shape: tuple[int, ...]) -> tuple[tuple[tuple[int, ...], ...], ...]:
    """Per player, the flat indices of each set of profiles that differ only in its own action."""
    strides = [math.prod(shape[i + 1 :]) for i in range(len(shape))]
    out = []
    for i, k in enumerate(shape):
        bases = [
            sum(a * st for a, st in zip(prof, strides, strict=True))
            for prof in profiles(shape)
            if prof[i] == 0
        ]
        out.append(tuple(tuple(b + a * strides[i] for a in range(k)) for b in bases))
    return tuple(out)


def dominant_flat(u0: list[float], k0: int) -> int | None:
    """:func:`strictly_dominant` for the ego on its flat payoff list (C order, ego axis first)."""
    if k0 == 1:
        return 0
    m = len(u0) // k0
    rows = [u0[a * m : (a + 1) * m] for a in range(k0)]
    # A dominant action has the strictly largest worst case; check only that candidate.
    mins = [min(r) for r in rows]
    best = mins.index(max(mins))
    top = rows[best]
    for b, row in enumerate(rows):
        if b != best and not all(x - y > TIE_TOL for x, y in zip(top, row, strict=True)):
            return None
    return best


def pure_nash_flat(flat: list[list[float]], shape: tuple[int, ...]) -> list[tuple[int, ...]]:
    """:func:`pure_nash` on flat payoff lists, one per player (C order)."""
    ok = [True] * len(flat[0])
    for ui, groups in zip(flat, deviation_groups(shape), strict=True):
        for group in groups:
            if len(group) == 2:
                a, b = group
                if ui[a] < ui[b] - TIE_TOL:
                    ok[a] = False
                elif ui[b] < ui[a] - TIE_TOL:
                    ok[b] = False
            else:
                top = max(ui[j] for j in group) - TIE_TOL
                for j in group:
                    if ui[j] < top:
                        ok[j] = False
    return [prof for prof, good in zip(profiles(shape), ok, strict=True) if good]


def strictly_dominant(payoffs: np.ndarray, player: int = 0) -> int | None:
    """The action of ``player`` strictly better than each other one against every profile."""
    u = np.moveaxis(payoffs[player], player, 0)
    k = u.shape[0]
    if k == 1:
        return 0
    return dominant_flat(u.reshape(-1).tolist(), k)


def best_response_mask(payoffs: np.ndarray, player: int) -> np.ndarray:
    """Boolean array over profiles: is ``player``'s action a best response to the others'?"""
    u = payoffs[player]
    return u >= u.max(axis=player, keepdims=True) - TIE_TOL


def pure_nash(payoffs: np.ndarray) -> list[tuple[int, ...]]:
    """All pure Nash equilibria (weak: ties allowed), in lexicographic order."""
    n = payoffs.shape[0]
    shape = payoffs.shape[1:]
    if math.prod(shape) <= SMALL_GAME:
        return pure_nash_flat(payoffs.reshape(n, -1).tolist(), shape)
    mask = best_response_mask(payoffs, 0)
    for i in range(1, n):
        mask &= best_response_mask(payoffs, i)
    return [tuple(int(a) for a in row) for row in np.argwhere(mask)]


# --------------------------------------------------------------------------- mixed NE


def action_values(
    payoffs: np.ndarray, strategies: tuple[np.ndarray, ...], player: int
) -> np.ndarray:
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
    if shape in _BINARY_CANDIDATES:
        return [
            MixedEquilibrium(tuple(np.array([p, 1.0 - p]) for p in eq))
            for eq in _binary_profiles(payoffs)
        ]
    if n == 2:
        return _two_player(payoffs)
    return _reduced(payoffs)


def cg_ms_joint(payoffs: np.ndarray) -> np.ndarray:
    """The joint distribution of the CG-MS equilibrium (:func:`select_cg_ms` of all NE).

    2x2 and 2x2x2 games skip the array form: equilibria stay tuples of P(action 0).
    """
    shape = payoffs.shape[1:]
    if shape not in _BINARY_CANDIDATES:
        return select_cg_ms(payoffs, mixed_nash(payoffs)).joint()
    equilibria = _binary_profiles(payoffs)
    support = [sum(2 if 0.0 < p < 1.0 else 1 for p in eq) for eq in equilibria]
    widest = [eq for eq, size in zip(equilibria, support, strict=True) if size == max(support)]
    best = widest[0]
    if len(widest) > 1:
        u0 = payoffs[0].reshape(-1).tolist()
        profiles_ = profiles(shape)

        def key(eq: tuple[float, ...]) -> tuple:
            ego = 0.0
            for u, prof in zip(u0, profiles_, strict=True):
                weights = (p if a == 0 else 1.0 - p for p, a in zip(eq, prof, strict=True))
                ego += u * math.prod(weights)
            return (-round(ego, 12), tuple(round(x, 12) for p in eq for x in (p, 1.0 - p)))

        best = min(widest, key=key)
    joint = np.array([best[0], 1.0 - best[0]])
    for p in best[1:]:
        joint = np.multiply.outer(joint, [p, 1.0 - p])
    return joint


def select_cg_ms(payoffs: np.ndarray, equilibria: list[MixedEquilibrium]) -> MixedEquilibrium:
    """The spec's CG-MS rule: largest total support, then higher ego payoff, then lexicographic."""
    if not equilibria:
        raise ValueError("no equilibrium to select from")
    largest = max(eq.support_size for eq in equilibria)
    widest = [eq for eq in equilibria if eq.support_size == largest]
    if len(widest) == 1:
        return widest[0]

    def key(eq: MixedEquilibrium) -> tuple:
        ego = float((eq.joint() * payoffs[0]).sum())
        flat = tuple(round(float(x), 12) for s in eq.strategies for x in s)
        return (-round(ego, 12), flat)

    return min(widest, key=key)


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


# ---- games where every player has two actions: a strategy is one number p = P(action 0).
# Player i's gain D_i = v_i(0) - v_i(1) from playing 0 rather than 1 is affine in each other p;
# its regret at p_i is (1 - p_i) * D_i if D_i > 0 else -p_i * D_i.


def _binary_regret(gain: float, p: float) -> float:
    return (1.0 - p) * gain if gain > 0.0 else -p * gain


def _snap(p: float) -> float | None:
    """A probability within PROB_TOL of [0, 1], snapped to the bounds; else ``None``."""
    if not -PROB_TOL <= p <= 1.0 + PROB_TOL:
        return None
    return 0.0 if p < PROB_TOL else 1.0 if p > 1.0 - PROB_TOL else p


def _binary_profiles(payoffs: np.ndarray) -> list[tuple[float, ...]]:
    """Every NE of a 2x2 or 2x2x2 game as ``(p_0, ..., p_{n-1})``, verified, de-duplicated."""
    n = payoffs.shape[0]
    flat = payoffs.reshape(n, -1).tolist()
    shape = payoffs.shape[1:]
    pure = [tuple(1.0 - a for a in prof) for prof in pure_nash_flat(flat, shape)]
    gains, raw = _BINARY_CANDIDATES[shape](flat)
    seen = set(pure)
    found = list(pure)
    for cand in raw:
        snapped = tuple(_snap(p) for p in cand)
        if None in snapped:
            continue
        key = tuple(round(p, 9) for p in snapped)
        if key in seen:
            continue
        if all(_binary_regret(g(snapped), snapped[i]) <= REGRET_TOL for i, g in enumerate(gains)):
            seen.add(key)
            found.append(snapped)
    return found


def _two_player_binary_candidates(flat: list[list[float]]):
    """Gains and the interior candidate of a 2x2 game (rows: ego; flat C order)."""
    a00, a01, a10, a11 = flat[0]
    b00, b01, b10, b11 = flat[1]
    c0, e0 = a01 - a11, a00 - a01 - a10 + a11  # D_0(p1) = c0 + e0 p1
    c1, e1 = b10 - b11, b00 - b01 - b10 + b11  # D_1(p0) = c1 + e1 p0
    gains = (lambda p: c0 + e0 * p[1], lambda p: c1 + e1 * p[0])
    raw = []
    if abs(e0) > TIE_TOL and abs(e1) > TIE_TOL:
        raw.append((-c1 / e1, -c0 / e0))
    return gains, raw


def _three_player_binary_candidates(flat: list[list[float]]):
    """Gains and the mixed candidates of a 2x2x2 game: two players mixing, or all three."""

    def coefficients(i: int) -> tuple[float, float, float, float]:
        # D_i = c + b p_j + g p_k + e p_j p_k with j < k the other players.
        j, k = (x for x in range(3) if x != i)
        strides = (4, 2, 1)
        d = [[0.0, 0.0], [0.0, 0.0]]
        for aj, ak in product((0, 1), repeat=2):
            base = aj * strides[j] + ak * strides[k]
            d[aj][ak] = flat[i][base] - flat[i][base + strides[i]]
        return (
            d[1][1],
            d[0][1] - d[1][1],
            d[1][0] - d[1][1],
            d[0][0] - d[0][1] - d[1][0] + d[1][1],
        )

    co = [coefficients(i) for i in range(3)]
    others = ((1, 2), (0, 2), (0, 1))

    def gain_of(i: int):
        c, b, g, e = co[i]
        j, k = others[i]
        return lambda p: c + b * p[j] + g * p[k] + e * p[j] * p[k]

    gains = tuple(gain_of(i) for i in range(3))
    raw: list[tuple[float, float, float]] = []
    # Players i and j mix while k plays pure action s (p_k = 1 - s): D_i and D_j are affine.
    for k in range(3):
        i, j = others[k]
        for pk in (1.0, 0.0):
            # D_i as an affine function of p_j (p_k fixed), D_j as one of p_i.
            di_c, di_s = _affine_in(co[i], others[i], j, pk)
            dj_c, dj_s = _affine_in(co[j], others[j], i, pk)
            if abs(di_s) > TIE_TOL and abs(dj_s) > TIE_TOL:
                p = [0.0, 0.0, 0.0]
                p[j], p[i], p[k] = -di_c / di_s, -dj_c / dj_s, pk
                raw.append(tuple(p))
    # All three mix: from D_0 = 0, p1 = N1/Q1; from D_1 = 0, p0 = N0/Q0 (affine in p2);
    # D_2 * Q0 * Q1 = 0 is then a quadratic in p2.
    c0, b0, g0, e0 = co[0]  # D_0 = c0 + b0 p1 + g0 p2 + e0 p1 p2
    c1, b1, g1, e1 = co[1]  # D_1 = c1 + b1 p0 + g1 p2 + e1 p0 p2
    c2, b2, g2, e2 = co[2]  # D_2 = c2 + b2 p0 + g2 p1 + e2 p0 p1
    n1, q1 = (-c0, -g0), (b0, e0)
    n0, q0 = (-c1, -g1), (b1, e1)

    def mul(f: tuple[float, float], g: tuple[float, float]) -> tuple[float, float, float]:
        return (f[0] * g[0], f[0] * g[1] + f[1] * g[0], f[1] * g[1])

    terms = (mul(q0, q1), mul(n0, q1), mul(n1, q0), mul(n0, n1))
    poly = [
        c2 * terms[0][d] + b2 * terms[1][d] + g2 * terms[2][d] + e2 * terms[3][d] for d in range(3)
    ]
    roots = _quadratic_roots(*poly)
    if roots is None:  # identically zero: a continuum; sample it
        roots = [0.25, 0.5, 0.75]
    # Where Q0 or Q1 vanishes the division is void: those p2 values are solved apart.
    roots += [-q[0] / q[1] for q in (q0, q1) if abs(q[1]) > TIE_TOL]
    for p2 in roots:
        if not -PROB_TOL <= p2 <= 1.0 + PROB_TOL:
            continue
        den0, den1 = q0[0] + q0[1] * p2, q1[0] + q1[1] * p2
        if abs(den0) > TIE_TOL and abs(den1) > TIE_TOL:
            raw.append(((n0[0] + n0[1] * p2) / den0, (n1[0] + n1[1] * p2) / den1, p2))
        elif abs(den0) > TIE_TOL:  # p1 free: D_2 is affine in p1 once p0 is known
            p0 = (n0[0] + n0[1] * p2) / den0
            slope = g2 + e2 * p0
            if abs(slope) > TIE_TOL:
                raw.append((p0, -(c2 + b2 * p0) / slope, p2))
        elif abs(den1) > TIE_TOL:  # p0 free
            p1 = (n1[0] + n1[1] * p2) / den1
            slope = b2 + e2 * p1
            if abs(slope) > TIE_TOL:
                raw.append((-(c2 + g2 * p1) / slope, p1, p2))
    return gains, raw


_BINARY_CANDIDATES = {
    (2, 2): _two_player_binary_candidates,
    (2, 2, 2): _three_player_binary_candidates,
}


def _affine_in(
    coef: tuple[float, float, float, float], slots: tuple[int, int], free: int, value: float
) -> tuple[float, float]:
    """``c + b p_x + g p_y + e p_x p_y`` (slots = (x, y)) with the other p = value, as
    (constant, slope) in p_free."""
    c, b, g, e = coef
    if slots[0] == free:
        return c + g * value, b + e * value
    return c + b * value, g + e * value


@cache
def _support_pairs(k0: int, k1: int) -> tuple[np.ndarray, ...]:
    """Every (row support, column support) pair of equal size >= 2, as masks and pairings.

    Returns ``row_mask (P, k0)``, ``col_mask (P, k1)``, and for each column slot j of the
    column support the row i paired with it (``pair_row (P, k1)``), and vice versa
    (``pair_col (P, k0)``); off-support slots pair with 0 and are masked out.
    """
    row_mask, col_mask, pair_row, pair_col = [], [], [], []
    for m in range(2, min(k0, k1) + 1):
        for rows in combinations(range(k0), m):
            for cols in combinations(range(k1), m):
                rm, cm = np.zeros(k0, bool), np.zeros(k1, bool)
                rm[list(rows)], cm[list(cols)] = True, True
                pr, pc = np.zeros(k1, np.intp), np.zeros(k0, np.intp)
                pr[list(cols)], pc[list(rows)] = rows, cols
                row_mask.append(rm)
                col_mask.append(cm)
                pair_row.append(pr)
                pair_col.append(pc)
    return tuple(np.array(x) for x in (row_mask, col_mask, pair_row, pair_col))


def _indifference_systems(m: np.ndarray, mask: np.ndarray, pair: np.ndarray) -> np.ndarray:
    """One square system per support pair for the strategy s of the player owning the columns.

    ``m`` is the payoff matrix of the *other* player (rows: its actions, columns: s's actions).
    Slot j on the support says "the paired row action earns v": ``m[pair_j] . s - v = 0``; slot
    j off the support says ``s_j = 0``; the last row says ``sum s = 1``.
    """
    p, k = mask.shape
    system = np.zeros((p, k + 1, k + 1))
    system[:, :k, :k] = np.where(mask[:, :, None], m[pair], np.eye(k))
    system[:, :k, k][mask] = -1.0
    system[:, k, :k] = 1.0
    return system


def _solve_batch(system: np.ndarray) -> np.ndarray:
    """Solve each system of a batch; singular ones by least squares (degenerate games)."""
    rhs = np.zeros(system.shape[:2])
    rhs[:, -1] = 1.0
    regular = np.abs(np.linalg.det(system)) > 1e-13
    if regular.all():
        return np.linalg.solve(system, rhs[..., None])[..., 0]
    out = np.empty_like(rhs)
    if regular.any():
        out[regular] = np.linalg.solve(system[regular], rhs[regular][..., None])[..., 0]
    for idx in np.flatnonzero(~regular):
        out[idx] = np.linalg.lstsq(system[idx], rhs[idx], rcond=None)[0]
    return out


def _two_player(payoffs: np.ndarray) -> list[MixedEquilibrium]:
    """Support enumeration: every equal-size support pair solved and verified in one batch."""
    a, b = payoffs[0], payoffs[1]
    k0, k1 = a.shape
    found = [_pure_as_mixed(profile, (k0, k1)) for profile in pure_nash(payoffs)]
    row_mask, col_mask, pair_row, pair_col = _support_pairs(k0, k1)
    if not len(row_mask):
        return found
    # y (column player) makes the row player indifferent on its support, and vice versa.
    y = _solve_batch(_indifference_systems(a, col_mask, pair_row))[:, :k1]
    x = _solve_batch(_indifference_systems(b.T, row_mask, pair_col))[:, :k0]
    plausible = (x >= -PROB_TOL).all(axis=1) & (y >= -PROB_TOL).all(axis=1)
    if not plausible.any():
        return found
    x = np.where(x[plausible] < PROB_TOL, 0.0, x[plausible])
    y = np.where(y[plausible] < PROB_TOL, 0.0, y[plausible])
    x /= x.sum(axis=1, keepdims=True)
    y /= y.sum(axis=1, keepdims=True)
    row_values = y @ a.T  # (P, k0): each row action against y
    col_values = x @ b  # (P, k1)
    regrets = np.maximum(
        row_values.max(axis=1) - (x * row_values).sum(axis=1),
        col_values.max(axis=1) - (y * col_values).sum(axis=1),
    )
    good = np.flatnonzero(regrets <= REGRET_TOL)
    # Degenerate games can yield one equilibrium from several supports: keep it once.
    seen = {tuple(np.concatenate(eq.strategies).round(9).tolist()) for eq in found}
    keys = np.hstack([x[good], y[good]]).round(9).tolist()
    for r, key in zip(good, keys, strict=True):
        if tuple(key) not in seen:
            seen.add(tuple(key))
            found.append(MixedEquilibrium((x[r], y[r])))
    return found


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


def _reduced(payoffs: np.ndarray) -> list[MixedEquilibrium]:
    """Equilibria of a larger game: exact where some player is pure, numeric where all mix.

    Fixing a player to a pure action leaves a smaller game solved recursively (exactly, down to
    2 players or 2x2x2); each of its equilibria is kept if the fixed action is a best response.
    Equilibria where every player mixes are searched with least squares from the uniform start
    on every profile of supports of size >= 2.
    """
    from scipy.optimize import least_squares

    n = payoffs.shape[0]
    shape = payoffs.shape[1:]
    found = _Collector(payoffs)
    for profile in pure_nash(payoffs):
        found.offer(_pure_as_mixed(profile, shape).strategies)
    for k in range(n):
        others = np.delete(payoffs, k, axis=0)
        for s in range(shape[k]):
            for eq in mixed_nash(np.take(others, s, axis=k + 1)):
                strategies = list(eq.strategies)
                strategies.insert(k, np.eye(shape[k])[s])
                found.offer(strategies)
    mixing = [[sup for m in range(2, k + 1) for sup in combinations(range(k), m)] for k in shape]
    for supports in product(*mixing):
        offsets = np.cumsum([0] + [len(sup) for sup in supports])

        def unpack(z: np.ndarray, supports: tuple = supports, offsets=offsets) -> list[np.ndarray]:
            strategies = []
            for i, sup in enumerate(supports):
                s = np.zeros(shape[i])
                s[list(sup)] = z[offsets[i] : offsets[i + 1]]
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

        z0 = np.concatenate([np.full(len(sup), 1.0 / len(sup)) for sup in supports])
        sol = least_squares(residual, z0, bounds=(0.0, 1.0), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        found.offer(unpack(sol.x))
    return found.found
