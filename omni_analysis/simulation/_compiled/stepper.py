"""Compiled DOP853 step, error norm, continuous extension and scalar root location.

Mirrors ``_dop853.py`` (the tableau is read from there, i.e. from :class:`scipy.integrate.DOP853`)
and the root finding of ``_integrator.py`` (:func:`brent` is Brent's method as in
:func:`scipy.optimize.brentq`, step for step, on the extension's polynomial).
"""

from __future__ import annotations

import math

import numpy as np

from .. import _dop853 as rk
from .discrete import is_fixed, rhs
from .kernels import fixed_rhs, inline_kernel, input_at, kernel
from .laws import CONTINUOUS, applied_input, controller_rates, held_input, is_closed

A_AUG = np.ascontiguousarray(rk._A_AUG)
C_NODES = np.ascontiguousarray(rk._C)
E53 = np.ascontiguousarray(rk._E53)
D_DENSE = np.ascontiguousarray(rk._D)
A_EXTRA = np.ascontiguousarray(rk._A_EXTRA)
C_EXTRA = np.ascontiguousarray(rk._C_EXTRA)
STAGE_NODES = np.ascontiguousarray(rk.STAGE_NODES)
N_STAGES = 12


@kernel
def rk_step(prm, dirs, disc, t, y, f, h, U, W, y_new, z, arg, hA):  # type: ignore[no-untyped-def]
    """One open-loop DOP853 step: stages into ``W[1:]`` (row 13 = ``f_new``), ``y_new``.

    The closed loop has its own :func:`closed_loop_step`, so this hot path stays small;
    ``arg`` (n) and ``hA`` (12) are scratch.
    """
    n = y.size
    for j in range(n):
        W[0, j] = y[j]
        W[1, j] = f[j]
    fixed, P = is_fixed(disc), disc[5]
    for s in range(1, N_STAGES + 1):
        target = arg if s < N_STAGES else y_new
        stage_argument(y, W, h, s, target, hA)
        if fixed:
            fixed_rhs(P, target, U, s, W, s + 1, z)
        else:
            rhs(prm, dirs, disc, target, U, s, W, s + 1, z)


@kernel
def closed_loop_step(prm, dirs, disc, ctl, t, y, f, h, U, W, y_new, z, Ua, arg, hA):  # type: ignore[no-untyped-def]
    """:func:`rk_step` with the loop closed: stage ``s`` gets ``sat(U[s] + law(t_s, y_s))``."""
    n = y.size
    for j in range(n):
        W[0, j] = y[j]
        W[1, j] = f[j]
    fixed, P = is_fixed(disc), disc[5]
    ci, limits, held = ctl[0], ctl[2], ctl[3]
    continuous = ci[0] == CONTINUOUS
    for s in range(1, N_STAGES + 1):
        target = arg if s < N_STAGES else y_new
        stage_argument(y, W, h, s, target, hA)
        t_s = t + C_NODES[s] * h if s < N_STAGES else t + h
        if continuous:
            applied_input(prm, dirs, disc, ctl, t_s, target, U, s, Ua)
        else:
            held_input(ci, limits, held, U, s, Ua)
        if fixed:  # as in rk_step: the mode's linear field without the dispatch
            fixed_rhs(P, target, Ua, 0, W, s + 1, z)
        else:
            rhs(prm, dirs, disc, target, Ua, 0, W, s + 1, z)
        if continuous:
            controller_rates(ctl, dirs.shape[0], target, W, s + 1)


@inline_kernel
def stage_argument(y, W, h, s, out, hA):  # type: ignore[no-untyped-def]
    """``out = y + h * sum_q A[s, q] K_q``: stage ``s``'s argument (row 12: the solution).

    ``hA`` (12) is scratch for the step-scaled coefficients.
    """
    for q in range(s):
        hA[q] = h * A_AUG[s, q + 1]
    for j in range(y.size):
        acc = y[j]
        for q in range(s):
            acc += hA[q] * W[q + 1, j]
        out[j] = acc


@kernel
def error_norm(W, h, scale):  # type: ignore[no-untyped-def]
    """Hairer's combined 5th/3rd-order error estimate, RMS-scaled by ``scale``."""
    n = scale.size
    e5 = 0.0
    e3 = 0.0
    for j in range(n):
        a5 = 0.0
        a3 = 0.0
        for q in range(N_STAGES + 1):
            a5 += E53[0, q] * W[q + 1, j]
            a3 += E53[1, q] * W[q + 1, j]
        a5 /= scale[j]
        a3 /= scale[j]
        e5 += a5 * a5
        e3 += a3 * a3
    denominator = e5 + 0.01 * e3
    if denominator == 0.0:  # both zero, or 0.01 * e3 underflowed (then e5 is 0): no error
        return 0.0
    return abs(h) * e5 / math.sqrt(denominator * n)


@kernel
def dense_step(prm, dirs, disc, inp, ctl, t0, h, y0, y1, f0, f1, W, F, z, arg, Ud, times):  # type: ignore[no-untyped-def]
    """The 7th-order continuous extension of the step whose stages are in ``W`` (F: 7 rows).

    ``arg`` (n), ``Ud`` (3, N) and ``times`` (3) are scratch.
    """
    n = y0.size
    for k in range(3):
        times[k] = t0 + C_EXTRA[k] * h
    U = Ud
    input_at(inp, times, U)
    for k in range(3):
        s = N_STAGES + 1 + k
        for j in range(n):
            acc = 0.0
            for q in range(s):
                acc += A_EXTRA[k, q] * W[q + 1, j]
            arg[j] = y0[j] + h * acc
        if is_closed(ctl):
            Ua = np.empty((1, U.shape[1]))
            applied_input(prm, dirs, disc, ctl, times[k], arg, U, k, Ua)
            rhs(prm, dirs, disc, arg, Ua, 0, W, s + 1, z)
            controller_rates(ctl, U.shape[1], arg, W, s + 1)
        else:
            rhs(prm, dirs, disc, arg, U, k, W, s + 1, z)
    for j in range(n):
        dy = y1[j] - y0[j]
        F[0, j] = dy
        F[1, j] = h * f0[j] - dy
        F[2, j] = 2.0 * dy - h * (f1[j] + f0[j])
        for r in range(4):
            acc = 0.0
            for q in range(16):
                acc += D_DENSE[r, q] * W[q + 1, j]
            F[3 + r, j] = h * acc


@kernel
def dense_at(F, t0, h, y0, t, out):  # type: ignore[no-untyped-def]
    """State of the extension at time ``t``, into ``out``."""
    x = (t - t0) / h
    for j in range(y0.size):
        acc = 0.0
        for i in range(7):
            acc += F[6 - i, j]
            acc *= x if i % 2 == 0 else 1.0 - x
        out[j] = acc + y0[j]


@kernel
def row_polynomial(F, y0, G, g0, r, coef):  # type: ignore[no-untyped-def]
    """Coefficients of ``G[r] @ y(t) + g0[r]`` on the extension; returns the constant part."""
    n = y0.size
    for i in range(7):
        acc = 0.0
        for j in range(n):
            acc += F[6 - i, j] * G[r, j]
        coef[i] = acc
    base = 0.0
    for j in range(n):
        base += G[r, j] * y0[j]
    return base + g0[r]


@kernel
def poly_value(coef, base, t0, h, t):  # type: ignore[no-untyped-def]
    """The row's value at ``t`` from :func:`row_polynomial`'s coefficients."""
    x = (t - t0) / h
    xm = 1.0 - x
    acc = 0.0
    for i in range(7):
        acc = (acc + coef[i]) * (x if i % 2 == 0 else xm)
    return acc + base


@kernel
def hermite_min(g0, s0, g1, s1):  # type: ignore[no-untyped-def]
    """Minimum on [0, 1] of the cubic with values g0, g1 and (scaled) slopes s0, s1."""
    a = 2.0 * g0 - 2.0 * g1 + s0 + s1
    b = -3.0 * g0 + 3.0 * g1 - 2.0 * s0 - s1
    c = s0
    cands = np.empty(4)
    cands[0], cands[1] = 0.0, 1.0
    m = 2
    if a != 0.0:
        disc = b * b - 3.0 * a * c
        if disc >= 0.0:
            sq = math.sqrt(disc)
            cands[2] = (-b + sq) / (3.0 * a)
            cands[3] = (-b - sq) / (3.0 * a)
            m = 4
    elif b != 0.0:
        cands[2] = -c / (2.0 * b)
        m = 3
    best = math.inf
    for q in range(m):
        x = cands[q]
        if 0.0 <= x <= 1.0:
            v = ((a * x + b) * x + c) * x + g0
            if v < best:
                best = v
    return best


@kernel
def brent(coef, base, t0, h, xa, xb, xtol, rtol):  # type: ignore[no-untyped-def]
    """Brent's method on the row polynomial (scipy's brentq, 100 iterations).

    Returns ``(root, status)``: status 0 converged, -1 no sign change, -2 not converged.
    """
    xpre, xcur = xa, xb
    xblk, fblk, spre, scur = 0.0, 0.0, 0.0, 0.0
    fpre = poly_value(coef, base, t0, h, xpre)
    fcur = poly_value(coef, base, t0, h, xcur)
    if fpre == 0.0:
        return xpre, 0
    if fcur == 0.0:
        return xcur, 0
    if (fpre < 0.0) == (fcur < 0.0):
        return 0.0, -1
    for _ in range(100):
        if fpre != 0.0 and fcur != 0.0 and (fpre < 0.0) != (fcur < 0.0):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur, 0
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre, scur = scur, stry
            else:
                spre, scur = sbis, sbis
        else:
            spre, scur = sbis, sbis
        xpre, fpre = xcur, fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = poly_value(coef, base, t0, h, xcur)
    return xcur, -2


@kernel
def leave_surface(coef, base, t0, h, t, b):  # type: ignore[no-untyped-def]
    """Where a row that is 0 at ``t`` and negative at ``b`` last is positive, or touches.

    Returns ``(a, g(a))``, as ``_integrator._leave_surface``.
    """
    last_negative = b
    for j in range(1, 48):
        tau = t + (b - t) * 0.5**j
        if tau <= t:
            break
        value = poly_value(coef, base, t0, h, tau)
        if value > 0.0:
            return tau, value
        if value < 0.0:
            last_negative = tau
    return last_negative, 0.0
