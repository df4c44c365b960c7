"""Every Nash equilibrium of a 2x2 or 2x2x2 game, in closed form on Python floats.

With two actions a strategy is one number, ``p = P(action 0)``. Player i's gain
``D_i = v_i(0) - v_i(1)`` from playing 0 rather than 1 is affine in each other player's p, so
the indifference conditions ``D_i = 0`` solve in closed form: for 2x2 one interior point; for
2x2x2 every pair of players mixing against a pure third, and all three mixing (one quadratic).
Player i's regret at ``p_i`` is ``(1 - p_i) D_i`` if ``D_i > 0``, else ``-p_i D_i``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from itertools import product

import numpy as np

from .common import PROB_TOL, REGRET_TOL, TIE_TOL, Distinct, equilibrium_key
from .pure import pure_nash_on_lists

Gain = Callable[[tuple[float, ...]], float]
"""``D_i`` as a function of every player's p."""
Candidates = tuple[tuple[Gain, ...], list[tuple[float, ...]]]
"""Each player's gain and the unverified mixed candidates of a game."""


def binary_equilibria(
    payoffs: np.ndarray, pure_ne: Sequence[tuple[int, ...]] | None = None
) -> list[tuple[float, ...]]:
    """Every NE of a 2x2 or 2x2x2 game as ``(p_0, ..., p_{n-1})``: pure ones first (in
    lexicographic order), then the mixed ones, each verified and kept once (``pure_ne``: the
    game's pure equilibria, if the caller has them already)."""
    n = payoffs.shape[0]
    flat = payoffs.reshape(n, -1).tolist()
    shape = payoffs.shape[1:]
    found: Distinct[tuple[float, ...]] = Distinct()
    if pure_ne is None:
        pure_ne = pure_nash_on_lists(flat, shape)
    for profile in pure_ne:
        pure = tuple(1.0 - a for a in profile)
        found.setdefault(pure, pure)  # 0.0 and 1.0 are their own 9-decimal keys
    gains, raw = _CANDIDATES[shape](flat)
    for candidate in raw:
        snapped = tuple(_snap(p) for p in candidate)
        if None in snapped:
            continue
        key = equilibrium_key(snapped)
        if key in found:
            continue
        if all(_regret(g(snapped), snapped[i]) <= REGRET_TOL for i, g in enumerate(gains)):
            found.setdefault(key, snapped)
    return list(found.values())


def _regret(gain: float, p: float) -> float:
    return (1.0 - p) * gain if gain > 0.0 else -p * gain


def _snap(p: float) -> float | None:
    """A probability within PROB_TOL of [0, 1], snapped to the bounds; else ``None``."""
    if not -PROB_TOL <= p <= 1.0 + PROB_TOL:
        return None
    return 0.0 if p < PROB_TOL else 1.0 if p > 1.0 - PROB_TOL else p


def _two_player(flat: list[list[float]]) -> Candidates:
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


def _three_player(flat: list[list[float]]) -> Candidates:
    """Gains and the mixed candidates of a 2x2x2 game: two players mixing, or all three."""

    co = []
    for i, (b00, b01, b10, b11, stride) in enumerate(_GAIN_CELLS):
        # D_i = c + b p_j + g p_k + e p_j p_k with j < k the other players; d_jk is i's gain
        # from action 0 when j plays a_j and k plays a_k.
        u = flat[i]
        d00, d01 = u[b00] - u[b00 + stride], u[b01] - u[b01 + stride]
        d10, d11 = u[b10] - u[b10 + stride], u[b11] - u[b11 + stride]
        co.append((d11, d01 - d11, d10 - d11, d00 - d01 - d10 + d11))
    others = ((1, 2), (0, 2), (0, 1))

    def gain_of(i: int) -> Gain:
        c, b, g, e = co[i]
        j, k = others[i]
        return lambda p: c + b * p[j] + g * p[k] + e * p[j] * p[k]

    gains = tuple(gain_of(i) for i in range(3))
    raw: list[tuple[float, ...]] = []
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


def _gain_cells() -> tuple[tuple[int, int, int, int, int], ...]:
    """Per player i of a 2x2x2 game: the flat index (C order) where i plays 0 while the other
    two (j < k) play ``(a_j, a_k)`` = 00, 01, 10, 11, and i's stride (its action 1 is there
    plus the stride)."""
    strides = (4, 2, 1)
    cells = []
    for i in range(3):
        j, k = (x for x in range(3) if x != i)
        bases = [aj * strides[j] + ak * strides[k] for aj, ak in product((0, 1), repeat=2)]
        cells.append((*bases, strides[i]))
    return tuple(cells)


_GAIN_CELLS = _gain_cells()

_CANDIDATES: dict[tuple[int, ...], Callable[[list[list[float]]], Candidates]] = {
    (2, 2): _two_player,
    (2, 2, 2): _three_player,
}
SHAPES = frozenset(_CANDIDATES)
"""The game shapes :func:`binary_equilibria` solves."""


def _affine_in(
    coef: tuple[float, float, float, float], slots: tuple[int, int], free: int, value: float
) -> tuple[float, float]:
    """``c + b p_x + g p_y + e p_x p_y`` (slots = (x, y)) with the other p = value, as
    (constant, slope) in p_free."""
    c, b, g, e = coef
    if slots[0] == free:
        return c + g * value, b + e * value
    return c + b * value, g + e * value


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
