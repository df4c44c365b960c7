"""The logit QRE of a small game that provably has only one, solved directly (for :mod:`.qre`).

At a rationality ``lam`` where a game has a single logit QRE, that QRE is the principal
branch's point, and no continuation is needed to find it. These tests prove uniqueness for
2x2 and 2x2x2 games (box sweeps that contain every QRE, then a contraction bound on the box)
and solve for the point by Newton, in microseconds; where a test cannot prove it (several QREs,
or a bound too weak) it answers None and :mod:`.qre` traces the branch. Also the scalar
numerics both modules share. Games of 2-action players, ``p_j = sigma_j(1)``; ``D_i`` is
player i's expected payoff advantage of action 1 (as in :mod:`.qre`).
"""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np

TOL = 1e-12
"""The Newton move at which a QRE is solved."""
_SLACK = 1e-12
"""Each bound of the box is widened by this much: a rounding error never drops a QRE."""
_SWEEPS = 60
"""Most box-shrinking sweeps of a 2x2 game's uniqueness test (scalar: cheap)."""
_STALL = 0.98
"""A sweep that leaves more than this share of the box's width: the box will not shrink."""
_TRIPLE_SWEEPS = 12
_TRIPLE_STALL = 0.9
"""The same for a 2x2x2 game, whose sweeps cost more: it gives up sooner."""
_ROOT_STEPS = 200
"""Most Newton (or bisection) steps of the direct solve before it gives up."""


def sigmoid(v: float) -> float:
    """``1 / (1 + e^-v)``, 0 far below (no overflow)."""
    if v < -700.0:
        return 0.0
    return 1.0 / (1.0 + math.exp(-v))


def solve(a: list[list[float]], b: list[float]) -> list[float]:
    """``a x = b`` by Gaussian elimination with partial pivoting (a is small and square;
    3x3 and 4x4, the augmented systems of 2x2 and 2x2x2 games, by Cramer's rule)."""
    size = len(b)
    if size == 3:
        return _solve3(a, b)
    if size == 4:
        return _solve4(a, b)
    rows = [[*a[r], b[r]] for r in range(size)]
    for col in range(size):
        pivot, best = col, abs(rows[col][col])
        for r in range(col + 1, size):
            if abs(rows[r][col]) > best:
                pivot, best = r, abs(rows[r][col])
        if best < 1e-300:
            raise np.linalg.LinAlgError("singular")
        rows[col], rows[pivot] = rows[pivot], rows[col]
        top = rows[col]
        head = top[col]
        for r in range(col + 1, size):
            row = rows[r]
            f = row[col] / head
            if f:
                row[col:] = [x - f * t for x, t in zip(row[col:], top[col:], strict=True)]
    x = [0.0] * size
    for r in range(size - 1, -1, -1):
        row = rows[r]
        total = row[size]
        for c in range(r + 1, size):
            total -= row[c] * x[c]
        x[r] = total / row[r]
    return x


def _solve3(a: list[list[float]], b: list[float]) -> list[float]:
    """``a x = b`` for a 3x3 ``a``, by Cramer's rule."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    b0, b1, b2 = b
    m0, m1, m2 = a11 * a22 - a12 * a21, a10 * a22 - a12 * a20, a10 * a21 - a11 * a20
    det = a00 * m0 - a01 * m1 + a02 * m2
    if abs(det) < 1e-300:
        raise np.linalg.LinAlgError("singular")
    x0 = b0 * m0 - a01 * (b1 * a22 - a12 * b2) + a02 * (b1 * a21 - a11 * b2)
    x1 = a00 * (b1 * a22 - a12 * b2) - b0 * m1 + a02 * (a10 * b2 - b1 * a20)
    x2 = a00 * (a11 * b2 - b1 * a21) - a01 * (a10 * b2 - b1 * a20) + b0 * m2
    return [x0 / det, x1 / det, x2 / det]


def _solve4(a: list[list[float]], b: list[float]) -> list[float]:
    """``a x = b`` for a 4x4 ``a``: its inverse from the 2x2 minors of its top and bottom
    row pairs (Laplace expansion), times ``b``."""
    (a00, a01, a02, a03), (a10, a11, a12, a13), (a20, a21, a22, a23), (a30, a31, a32, a33) = a
    s0 = a00 * a11 - a10 * a01
    s1 = a00 * a12 - a10 * a02
    s2 = a00 * a13 - a10 * a03
    s3 = a01 * a12 - a11 * a02
    s4 = a01 * a13 - a11 * a03
    s5 = a02 * a13 - a12 * a03
    c5 = a22 * a33 - a32 * a23
    c4 = a21 * a33 - a31 * a23
    c3 = a21 * a32 - a31 * a22
    c2 = a20 * a33 - a30 * a23
    c1 = a20 * a32 - a30 * a22
    c0 = a20 * a31 - a30 * a21
    det = s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0
    if abs(det) < 1e-300:
        raise np.linalg.LinAlgError("singular")
    b0, b1, b2, b3 = b
    i00 = a11 * c5 - a12 * c4 + a13 * c3
    i01 = -a01 * c5 + a02 * c4 - a03 * c3
    i02 = a31 * s5 - a32 * s4 + a33 * s3
    i03 = -a21 * s5 + a22 * s4 - a23 * s3
    i10 = -a10 * c5 + a12 * c2 - a13 * c1
    i11 = a00 * c5 - a02 * c2 + a03 * c1
    i12 = -a30 * s5 + a32 * s2 - a33 * s1
    i13 = a20 * s5 - a22 * s2 + a23 * s1
    i20 = a10 * c4 - a11 * c2 + a13 * c0
    i21 = -a00 * c4 + a01 * c2 - a03 * c0
    i22 = a30 * s4 - a31 * s2 + a33 * s0
    i23 = -a20 * s4 + a21 * s2 - a23 * s0
    i30 = -a10 * c3 + a11 * c1 - a12 * c0
    i31 = a00 * c3 - a01 * c1 + a02 * c0
    i32 = -a30 * s3 + a31 * s1 - a32 * s0
    i33 = a20 * s3 - a21 * s1 + a22 * s0
    return [
        (i00 * b0 + i01 * b1 + i02 * b2 + i03 * b3) / det,
        (i10 * b0 + i11 * b1 + i12 * b2 + i13 * b3) / det,
        (i20 * b0 + i21 * b1 + i22 * b2 + i23 * b3) / det,
        (i30 * b0 + i31 * b1 + i32 * b2 + i33 * b3) / det,
    ]


def unique_pair(payoffs: np.ndarray, lam: float) -> list[list[float]] | None:
    """Both strategies of a 2x2 game's logit QRE at ``lam`` if it is provably the only one,
    else None: the test of
    :func:`unique_triple` for two players, where it reduces to one dimension.

    With ``D_0 = a_0 + b_0 p_1`` and ``D_1 = a_1 + b_1 p_0``, the QREs are the roots of
    ``F(y) = y - lam · D_0(p_1(y))``, ``y`` player 0's log-odds and ``p_1(y) = sigmoid(lam ·
    D_1(sigmoid(y)))``; ``F' = 1 - lam^2 b_0 b_1 sigma_0' sigma_1'``. If ``b_0 b_1 <= 0``,
    ``F' >= 1``: one root. Otherwise the box sweeps shrink to ``[r_min, r_max]`` of the roots
    (the sweeps are the monotone iteration of an increasing map), and ``F' > 0`` on the box
    proves one root. The root is then bracketed and found by safeguarded Newton.
    """
    (u00, u01), (u10, u11) = payoffs[0].tolist()
    (v00, v01), (v10, v11) = payoffs[1].tolist()
    a0, a1 = u10 - u00, v01 - v00
    b0, b1 = u11 - u01 - a0, v11 - v10 - a1
    if not math.isfinite(a0 + a1 + b0 + b1):
        return None
    lo0, hi0, lo1, hi1 = 0.0, 1.0, 0.0, 1.0
    if b0 * b1 > 0.0:
        width, coupling = 2.0, lam * lam * b0 * b1
        for _ in range(_SWEEPS):
            low, high = sorted((sigmoid(lam * (a0 + b0 * lo1)), sigmoid(lam * (a0 + b0 * hi1))))
            lo0, hi0, slope0 = max(lo0, low - _SLACK), min(hi0, high + _SLACK), _peak(low, high)
            low, high = sorted((sigmoid(lam * (a1 + b1 * lo0)), sigmoid(lam * (a1 + b1 * hi0))))
            lo1, hi1, slope1 = max(lo1, low - _SLACK), min(hi1, high + _SLACK), _peak(low, high)
            if coupling * slope0 * slope1 < 1.0:
                break
            shrunk = hi0 - lo0 + hi1 - lo1
            if shrunk > _STALL * width:
                return None
            width = shrunk
        else:
            return None
    left = lam * (a0 + min(b0, 0.0)) - 1.0  # F(left) < 0 < F(right)
    right = lam * (a0 + max(b0, 0.0)) + 1.0
    y = min(max(_logit(0.5 * (lo0 + hi0)), left), right)
    for _ in range(_ROOT_STEPS):
        p0 = sigmoid(y)
        d1 = a1 + b1 * p0
        p1 = sigmoid(lam * d1)
        f = y - lam * (a0 + b0 * p1)
        if f > 0.0:
            right = y
        else:
            left = y
        slope = 1.0 - lam * lam * b0 * b1 * p0 * (1.0 - p0) * p1 * (1.0 - p1)
        target = y - f / slope if slope > 0.0 else left - 1.0
        if not left < target < right:
            target = 0.5 * (left + right)
        move, y = abs(target - y), target
        if move < TOL:
            x1 = lam * (a1 + b1 * sigmoid(y))
            return [[sigmoid(-y), sigmoid(y)], [sigmoid(-x1), sigmoid(x1)]]
    return None


def _peak(low: float, high: float) -> float:
    """The largest ``q (1 - q)`` for ``q`` in ``[low, high]``: a bound on a sigmoid's slope."""
    if low <= 0.5 <= high:
        return 0.25
    return max(low * (1.0 - low), high * (1.0 - high))


Form = tuple[int, int, int, float, float, float, float]
"""Player i's ``D_i = c + cj p_j + ck p_k + cjk p_j p_k`` in a 2x2x2 game, as
``(i, j, k, c, cj, ck, cjk)`` (the others ``j < k``)."""


def triple_forms(payoffs: np.ndarray) -> list[Form]:
    """The three players' :data:`Form` of a 2x2x2 game (shape ``(3, 2, 2, 2)``), from the
    gains ``g[bj][bk]`` of action 1 over action 0 against the others' pure actions."""
    # Player i's payoffs flat: u_i[a0][a1][a2] at 4 a0 + 2 a1 + a2.
    f0, f1, f2 = payoffs.reshape(3, 8).tolist()
    gains = (
        (0, 1, 2, f0[4] - f0[0], f0[5] - f0[1], f0[6] - f0[2], f0[7] - f0[3]),
        (1, 0, 2, f1[2] - f1[0], f1[3] - f1[1], f1[6] - f1[4], f1[7] - f1[5]),
        (2, 0, 1, f2[1] - f2[0], f2[3] - f2[2], f2[5] - f2[4], f2[7] - f2[6]),
    )
    return [
        (i, j, k, g00, g10 - g00, g01 - g00, g11 - g10 - g01 + g00)
        for i, j, k, g00, g01, g10, g11 in gains
    ]


def unique_triple(
    payoffs: np.ndarray,
    lam: float,
    kernels: ModuleType | None = None,
    forms: list[Form] | None = None,
    packed: np.ndarray | None = None,
) -> list[list[float]] | None:
    """The strategies of a 2x2x2 game's logit QRE at ``lam`` if it is provably the only one,
    else None.

    Every QRE is a fixed point of ``T_i(p) = sigmoid(lam · D_i(p))`` (``p_j = sigma_j(1)``),
    so every QRE lies in the box the sweeps ``B ← B ∩ T(B)`` shrink ``[0, 1]^3`` to (``D_i``
    is bilinear in the others' ``p``: its range over a box is that over the corners). If on
    ``B`` the bounds ``|dT_i/dp_j| <= M_ij`` give ``M x < x`` for some ``x > 0`` (spectral
    radius below 1), ``T`` is a contraction there (in a weighted max-norm): one fixed point,
    the game's only QRE at ``lam`` and so the principal branch's point. Newton from the box's
    centre then solves it to 1e-12.

    ``kernels``: the compiled loops (:mod:`.qre_kernels`), which run the sweeps and Newton to
    the same bits; ``forms``: the game's :func:`triple_forms`, if the caller has them, and
    ``packed`` the same as one ``(3, 7)`` float array (what the kernels read).
    """
    if forms is None:
        forms = triple_forms(payoffs)
    if kernels is not None:
        if packed is None:
            packed = np.array(forms, dtype=np.float64)
        status, y, lo, hi = kernels.unique_triple_point(
            packed, lam, _TRIPLE_SWEEPS, _TRIPLE_STALL, _SLACK,
            _ROOT_STEPS, TOL,
        )  # fmt: skip
        proven = status == kernels.PROVEN
        return _strategies_in(y.tolist(), lo.tolist(), hi.tolist()) if proven else None
    if not all(math.isfinite(sum(form[3:])) for form in forms):
        return None
    lo, hi = [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]
    width = 3.0
    for _ in range(_TRIPLE_SWEEPS):
        bound = []
        for i, j, k, c, cj, ck, cjk in forms:
            values = [
                c + cj * pj + ck * pk + cjk * pj * pk
                for pj in (lo[j], hi[j])
                for pk in (lo[k], hi[k])
            ]
            low, high = sigmoid(lam * min(values)), sigmoid(lam * max(values))
            lo[i], hi[i] = max(lo[i], low - _SLACK), min(hi[i], high + _SLACK)
            slope = lam * _peak(low, high)
            bound.append(
                (
                    i,
                    j,
                    k,
                    slope * max(abs(cj + cjk * lo[k]), abs(cj + cjk * hi[k])),
                    slope * max(abs(ck + cjk * lo[j]), abs(ck + cjk * hi[j])),
                )
            )
        if _contracts(bound):
            return _triple_newton(forms, lam, lo, hi)
        shrunk = sum(hi) - sum(lo)
        if shrunk > _TRIPLE_STALL * width:
            return None
        width = shrunk
    return None


def _contracts(bound: list[tuple[int, int, int, float, float]]) -> bool:
    """Whether ``M x < x`` for some ``x > 0`` (Collatz-Wielandt: the spectral radius of ``M``
    is below 1), ``M`` given by rows ``(i, j, k, M_ij, M_ik)``, found by power iteration."""
    x = [1.0, 1.0, 1.0]
    for _ in range(4):
        mx = [0.0, 0.0, 0.0]
        for i, j, k, mij, mik in bound:
            mx[i] = mij * x[j] + mik * x[k]
        if all(v < xi for v, xi in zip(mx, x, strict=True)):
            return True
        top = max(mx)
        x = [max(v / top, 1e-12) for v in mx]
    return False


def _triple_newton(
    forms: list[Form],
    lam: float,
    lo: list[float],
    hi: list[float],
) -> list[list[float]] | None:
    """Newton on ``y_i = lam · D_i(p)`` from the box's centre to a move below 1e-12; None if
    it does not converge inside the box."""
    y = [_logit(0.5 * (low + high)) for low, high in zip(lo, hi, strict=True)]
    for _ in range(_ROOT_STEPS):
        p = [sigmoid(v) for v in y]
        slope = [v * (1.0 - v) for v in p]
        h, jac = [0.0, 0.0, 0.0], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        for i, j, k, c, cj, ck, cjk in forms:
            h[i] = y[i] - lam * (c + cj * p[j] + ck * p[k] + cjk * p[j] * p[k])
            jac[i][j] = -lam * (cj + cjk * p[k]) * slope[j]
            jac[i][k] = -lam * (ck + cjk * p[j]) * slope[k]
        try:
            delta = solve(jac, [-v for v in h])
        except np.linalg.LinAlgError:
            return None
        y = [yi + di for yi, di in zip(y, delta, strict=True)]
        if math.sqrt(sum(v * v for v in delta)) < TOL:
            return _strategies_in(y, lo, hi)
    return None


def _strategies_in(y: list[float], lo: list[float], hi: list[float]) -> list[list[float]] | None:
    """The strategies of the log-odds ``y`` Newton ended at, if they lie in the box that holds
    every QRE (else it found another point: None)."""
    inside = all(
        low - 1e-9 <= sigmoid(v) <= high + 1e-9 for v, low, high in zip(y, lo, hi, strict=True)
    )
    return [[sigmoid(-v), sigmoid(v)] for v in y] if inside else None


def _logit(p: float) -> float:
    """The log-odds of ``p``, clipped away from 0 and 1."""
    p = min(max(p, 1e-300), 1.0 - 1e-16)
    return math.log(p) - math.log1p(-p)
