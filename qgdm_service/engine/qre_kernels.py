"""The principal-branch continuation of :mod:`.qre` for a 2x2x2 game as one compiled loop
(numba, the ``fast`` extra), used when numba is installed.

Why compiled: a 3-player road game whose QRE cannot be proven unique is traced in about 50
predictor-corrector steps, some 100 evaluations of the system and 150 4x4 solves; in Python
that is about a millisecond, most of a decision's time. The Python code (:func:`.qre._branch_point`
with :class:`.qre._TripleGame`, :func:`.qre_unique._solve4`) is the reference: the loop does each
of its operations in its order on float64, without fused multiply-adds, ``exp`` from the same C
library, Python's ``sum`` as a left-to-right sum from 0 and its ``max``/``min`` as the same
comparisons, so every point of the branch is bit for bit the same
(``tests/engine/test_qre.py``, ``tests/engine/test_qre_unique.py``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["TRACED", "triple_branch", "unique_triple_point"]

TRACED, NOT_REACHED, SINGULAR_TANGENT = 0, 1, 2
""":func:`triple_branch`'s status: the point at ``end``; the branch did not reach it (the
step shrank below its minimum, or too many steps); a tangent's system was singular."""
PROVEN, UNPROVEN = 0, 1
""":func:`unique_triple_point`'s status: one QRE, solved (its log-odds and box); or no proof
(several QREs, a bound too weak, or Newton failed)."""

_BRANCH = numba.types.Tuple((numba.int64, numba.float64[::1]))(
    numba.float64[:, ::1],
    numba.float64,
    numba.float64,
    numba.float64,
    numba.int64,
    numba.int64,
    numba.float64,
    numba.float64,
    numba.float64,
    numba.float64,
    numba.float64,
    numba.float64,
)


_UNIQUE = numba.types.Tuple(
    (numba.int64, numba.float64[::1], numba.float64[::1], numba.float64[::1])
)(
    numba.float64[:, ::1],
    numba.float64,
    numba.int64,
    numba.float64,
    numba.float64,
    numba.int64,
    numba.float64,
)


@numba.njit(cache=True)
def _sigmoid(v):
    if v < -700.0:
        return 0.0
    return 1.0 / (1.0 + math.exp(-v))


@numba.njit(cache=True)
def _larger(a, b):
    """Python's ``max(a, b)``: ``a`` unless ``b`` is larger."""
    return b if b > a else a


@numba.njit(cache=True)
def _smaller(a, b):
    """Python's ``min(a, b)``: ``a`` unless ``b`` is smaller."""
    return b if b < a else a


@numba.njit(cache=True)
def _system(forms, z, h, jacobian, d, p, slope):
    """:meth:`.qre._TripleGame.system` at ``(y, lam) = z``: ``H`` into ``h``, the augmented
    Jacobian ``[J_y | -D]`` into the first three rows of ``jacobian``, ``D`` into ``d``
    (``p``, ``slope``: scratch of 3, the caller's, so that no call allocates)."""
    lam = z[3]
    for r in range(3):
        p[r] = _sigmoid(z[r])
        slope[r] = p[r] * (1.0 - p[r])
    for r in range(3):
        for c in range(3):
            jacobian[r, c] = 1.0 if r == c else 0.0
    for f in range(3):
        i, j, k = int(forms[f, 0]), int(forms[f, 1]), int(forms[f, 2])
        c, cj, ck, cjk = forms[f, 3], forms[f, 4], forms[f, 5], forms[f, 6]
        d[i] = c + cj * p[j] + ck * p[k] + cjk * p[j] * p[k]
        h[i] = z[i] - lam * d[i]
        jacobian[i, j] = -lam * (cj + cjk * p[k]) * slope[j]
        jacobian[i, k] = -lam * (ck + cjk * p[j]) * slope[k]
    for r in range(3):
        jacobian[r, 3] = -d[r]


@numba.njit(cache=True)
def _solve4(a, b, x):
    """:func:`.qre_unique._solve4` into ``x``; False if ``a`` is singular."""
    a00, a01, a02, a03 = a[0, 0], a[0, 1], a[0, 2], a[0, 3]
    a10, a11, a12, a13 = a[1, 0], a[1, 1], a[1, 2], a[1, 3]
    a20, a21, a22, a23 = a[2, 0], a[2, 1], a[2, 2], a[2, 3]
    a30, a31, a32, a33 = a[3, 0], a[3, 1], a[3, 2], a[3, 3]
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
        return False
    b0, b1, b2, b3 = b[0], b[1], b[2], b[3]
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
    x[0] = (i00 * b0 + i01 * b1 + i02 * b2 + i03 * b3) / det
    x[1] = (i10 * b0 + i11 * b1 + i12 * b2 + i13 * b3) / det
    x[2] = (i20 * b0 + i21 * b1 + i22 * b2 + i23 * b3) / det
    x[3] = (i30 * b0 + i31 * b1 + i32 * b2 + i33 * b3) / det
    return True


@numba.njit(cache=True)
def _norm(v):
    """``math.sqrt(sum(x * x for x in v))``: Python's sum, from 0, left to right."""
    total = 0.0
    for x in v:
        total += x * x
    return math.sqrt(total)


@numba.njit(_BRANCH, cache=True)
def triple_branch(
    forms,
    end,
    tol,
    trace_tol,
    max_steps,
    max_corrections,
    min_step,
    first_step,
    max_step,
    max_accel,
    max_dist,
    max_contraction,
):
    """:func:`.qre._branch_point` of a :class:`.qre._TripleGame` (``forms``: its three
    :data:`~.qre_unique.Form`, ``(3, 7)``) with its step controls: the status (:data:`TRACED`,
    ...) and the log-odds of the branch's point at ``lam = end``."""
    h, d, delta, rhs = np.empty(3), np.empty(3), np.empty(4), np.empty(4)
    p, slope = np.empty(3), np.empty(3)
    jacobian = np.empty((4, 4))
    z = np.zeros(4)
    _system(forms, z, h, jacobian, d, p, slope)
    tangent = np.empty(4)
    tangent[:3] = d
    tangent[3] = 1.0
    tangent /= _norm(tangent)
    at_end = np.array([0.0, 0.0, 0.0, 1.0])
    guess, trial = np.empty(4), np.empty(4)
    step = first_step
    for _ in range(max_steps):
        last = z[3] + step * tangent[3] >= end
        if last:
            step = (end - z[3]) / tangent[3]
        for r in range(4):
            guess[r] = z[r] + step * tangent[r]
        normal = at_end if last else tangent
        goal = tol if last else trace_tol
        # The corrector (qre._corrected): Newton within the plane through guess normal to
        # normal, refused (None) when its first move is too long or it contracts too slowly.
        trial[:] = guess
        decel = 1.0 / max_accel
        first = 0.0
        converged = False
        for iteration in range(max_corrections):
            _system(forms, trial, h, jacobian, d, p, slope)
            if not (math.isfinite(h[0]) and math.isfinite(h[1]) and math.isfinite(h[2])):
                break
            jacobian[3, :] = normal
            along = 0.0
            for r in range(4):
                along += normal[r] * (trial[r] - guess[r])
            for r in range(3):
                rhs[r] = -h[r]
            rhs[3] = -along
            if not _solve4(jacobian, rhs, delta):
                break
            for r in range(4):
                trial[r] = trial[r] + delta[r]
            size = _norm(delta)
            if size < goal:
                converged = True
                break
            if iteration == 0:
                first = size
                if size > max_dist:
                    break
                decel = _larger(decel, math.sqrt(size / max_dist) * max_accel)
            elif iteration == 1:
                contraction = size / first
                if contraction > max_contraction:
                    break
                decel = _larger(decel, math.sqrt(contraction / max_contraction) * max_accel)
        if not converged:
            step /= max_accel
            if step < min_step:
                break
            continue
        if last:
            return TRACED, trial[:3].copy()
        # The tangent: the null vector of [J_y | -D] (the corrector's last iterate's, still in
        # the first three rows), oriented like the previous one.
        jacobian[3, :] = tangent
        rhs[:] = at_end
        if not _solve4(jacobian, rhs, delta):
            return SINGULAR_TANGENT, trial[:3].copy()
        norm = _norm(delta)
        for r in range(4):
            tangent[r] = delta[r] / norm
        z[:] = trial
        step = _smaller(step / _larger(decel, 1.0 / max_accel), max_step)
    return NOT_REACHED, z[:3].copy()


@numba.njit(cache=True)
def _peak(low, high):
    """:func:`.qre_unique._peak`: the largest ``q (1 - q)`` for ``q`` in ``[low, high]``."""
    if low <= 0.5 <= high:
        return 0.25
    return _larger(low * (1.0 - low), high * (1.0 - high))


@numba.njit(cache=True)
def _contracts(bound):
    """:func:`.qre_unique._contracts`, ``bound``: rows ``(i, j, k, M_ij, M_ik)``."""
    x = np.ones(3)
    mx = np.empty(3)
    for _ in range(4):
        mx[:] = 0.0
        for r in range(3):
            i, j, k = int(bound[r, 0]), int(bound[r, 1]), int(bound[r, 2])
            mx[i] = bound[r, 3] * x[j] + bound[r, 4] * x[k]
        if mx[0] < x[0] and mx[1] < x[1] and mx[2] < x[2]:
            return True
        top = mx[0]
        for r in range(1, 3):
            top = _larger(top, mx[r])
        for r in range(3):
            x[r] = _larger(mx[r] / top, 1e-12)
    return False


@numba.njit(cache=True)
def _solve3(a, b, x):
    """:func:`.qre_unique._solve3` into ``x``; False if ``a`` is singular."""
    a00, a01, a02 = a[0, 0], a[0, 1], a[0, 2]
    a10, a11, a12 = a[1, 0], a[1, 1], a[1, 2]
    a20, a21, a22 = a[2, 0], a[2, 1], a[2, 2]
    b0, b1, b2 = b[0], b[1], b[2]
    m0, m1, m2 = a11 * a22 - a12 * a21, a10 * a22 - a12 * a20, a10 * a21 - a11 * a20
    det = a00 * m0 - a01 * m1 + a02 * m2
    if abs(det) < 1e-300:
        return False
    x0 = b0 * m0 - a01 * (b1 * a22 - a12 * b2) + a02 * (b1 * a21 - a11 * b2)
    x1 = a00 * (b1 * a22 - a12 * b2) - b0 * m1 + a02 * (a10 * b2 - b1 * a20)
    x2 = a00 * (a11 * b2 - b1 * a21) - a01 * (a10 * b2 - b1 * a20) + b0 * m2
    x[0], x[1], x[2] = x0 / det, x1 / det, x2 / det
    return True


@numba.njit(cache=True)
def _logit(p):
    """:func:`.qre_unique._logit`: the log-odds of ``p``, clipped away from 0 and 1."""
    p = _smaller(_larger(p, 1e-300), 1.0 - 1e-16)
    return math.log(p) - math.log1p(-p)


@numba.njit(_UNIQUE, cache=True)
def unique_triple_point(forms, lam, sweeps, stall, slack, root_steps, tol):
    """:func:`.qre_unique.unique_triple` up to its answer: :data:`PROVEN` with the QRE's
    log-odds and the box ``lo``, ``hi`` that holds every QRE (the caller checks the point is
    in it and forms the strategies), else :data:`UNPROVEN`."""
    lo, hi = np.zeros(3), np.ones(3)
    y = np.zeros(3)
    for f in range(3):
        if not math.isfinite(0.0 + forms[f, 3] + forms[f, 4] + forms[f, 5] + forms[f, 6]):
            return UNPROVEN, y, lo, hi
    bound = np.empty((3, 5))
    values = np.empty(4)
    width = 3.0
    proven = False
    for _ in range(sweeps):
        for f in range(3):
            i, j, k = int(forms[f, 0]), int(forms[f, 1]), int(forms[f, 2])
            c, cj, ck, cjk = forms[f, 3], forms[f, 4], forms[f, 5], forms[f, 6]
            n = 0
            for pj in (lo[j], hi[j]):
                for pk in (lo[k], hi[k]):
                    values[n] = c + cj * pj + ck * pk + cjk * pj * pk
                    n += 1
            least, most = values[0], values[0]
            for n in range(1, 4):
                least = _smaller(least, values[n])
                most = _larger(most, values[n])
            low, high = _sigmoid(lam * least), _sigmoid(lam * most)
            lo[i], hi[i] = _larger(lo[i], low - slack), _smaller(hi[i], high + slack)
            slope = lam * _peak(low, high)
            bound[f, 0], bound[f, 1], bound[f, 2] = i, j, k
            bound[f, 3] = slope * _larger(abs(cj + cjk * lo[k]), abs(cj + cjk * hi[k]))
            bound[f, 4] = slope * _larger(abs(ck + cjk * lo[j]), abs(ck + cjk * hi[j]))
        if _contracts(bound):
            proven = True
            break
        shrunk = (0.0 + hi[0] + hi[1] + hi[2]) - (0.0 + lo[0] + lo[1] + lo[2])
        if shrunk > stall * width:
            return UNPROVEN, y, lo, hi
        width = shrunk
    if not proven:
        return UNPROVEN, y, lo, hi
    # Newton on y_i = lam D_i(p) from the box's centre (qre_unique._triple_newton: the same
    # system as the tracer's, at the fixed lam).
    for r in range(3):
        y[r] = _logit(0.5 * (lo[r] + hi[r]))
    z, h, d, rhs, delta = np.empty(4), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    p, slope = np.empty(3), np.empty(3)
    jacobian = np.empty((4, 4))
    z[3] = lam
    for _ in range(root_steps):
        z[:3] = y
        _system(forms, z, h, jacobian, d, p, slope)
        for r in range(3):
            rhs[r] = -h[r]
        if not _solve3(jacobian, rhs, delta):
            return UNPROVEN, y, lo, hi
        for r in range(3):
            y[r] = y[r] + delta[r]
        if _norm(delta) < tol:
            return PROVEN, y, lo, hi
    return UNPROVEN, y, lo, hi
