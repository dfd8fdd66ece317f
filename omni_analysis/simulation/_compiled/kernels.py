"""Compiled right-hand sides of the simulator: model matrices, the three vector fields, inputs.

Every function mirrors one of the interpreted core (``_plant.py``, ``inputs.py``,
``references.py``) operation for operation, so the two cores agree to round-off. Data is
passed as flat arrays and tuples of arrays (numba's nopython mode has no classes here):

- ``prm`` = ``(m, Iv, p0, p1, p2, R, D_in, D_out, sector_width)``, ``dirs`` (N, 2);
- the discrete state ``disc`` (see :func:`new_discrete_state`);
- the input ``inp`` (see :func:`input_at`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Compiled once per machine (cached on disk), IEEE arithmetic without Python's division
#: checks (a zero division gives inf/nan as in numpy, which the step control rejects).
kernel = njit(cache=True, error_model="numpy", nogil=True)
#: The same, inlined into the caller (small hot helpers).
inline_kernel = njit(cache=True, error_model="numpy", nogil=True, inline="always")

M, IV, P0, P1, P2, RW, D_IN, D_OUT, SECTOR = range(9)
# ist (int64 array of the discrete state): mode, any sliding, fixed model, filippov, rows
I_MODE, I_ANY, I_FIXED, I_FILIPPOV, I_ROWS = range(5)
# input kinds
HARMONIC, LINE, CONSTANT, SAMPLED = range(4)
# event-row kinds (as in _hybrid.py)
UP, LO, EXIT_LO, EXIT_UP = range(4)


@inline_kernel
def copy_into(dst, src):  # type: ignore[no-untyped-def]
    """``dst[:] = src`` for 1-D arrays, as a loop (no broadcasting checks to compile)."""
    for j in range(src.size):
        dst[j] = src[j]


@kernel
def radius_of_sector(prm: np.ndarray, s: int) -> float:
    """Even sectors touch on ``D_out``, odd ones on ``D_in``."""
    return prm[D_OUT] if (s & 1) == 0 else prm[D_IN]


@kernel
def frame_matrices(prm, dirs, radii, omega, M2, C2):  # type: ignore[no-untyped-def]
    """Eq. (9): fill ``M2`` and ``C2`` (3, 3) for contact radii ``radii``; ``B2 = p2 J^T``."""
    N = dirs.shape[0]
    for a in range(3):
        for b in range(3):
            acc = 0.0
            for i in range(N):
                ja = dirs[i, a] if a < 2 else radii[i]
                jb = dirs[i, b] if b < 2 else radii[i]
                acc += ja * jb
            M2[a, b] = prm[P0] * acc
            C2[a, b] = prm[P1] * acc
    M2[0, 0] += prm[M]
    M2[1, 1] += prm[M]
    M2[2, 2] += prm[IV]
    C2[0, 1] -= prm[M] * omega
    C2[1, 0] += prm[M] * omega


@kernel
def solve3(A, b, x):  # type: ignore[no-untyped-def]
    """``x = A^-1 b`` for a 3x3 ``A``: LU with partial pivoting (LAPACK's gesv order)."""
    a = np.empty((3, 3))
    r = np.empty(3)
    for i in range(3):
        r[i] = b[i]
        for j in range(3):
            a[i, j] = A[i, j]
    for k in range(3):
        p = k
        for i in range(k + 1, 3):
            if abs(a[i, k]) > abs(a[p, k]):
                p = i
        if p != k:
            for j in range(3):
                a[k, j], a[p, j] = a[p, j], a[k, j]
            r[k], r[p] = r[p], r[k]
        for i in range(k + 1, 3):
            f = a[i, k] / a[k, k]
            a[i, k] = f
            for j in range(k + 1, 3):
                a[i, j] -= f * a[k, j]
            r[i] -= f * r[k]
    for k in range(2, -1, -1):
        acc = r[k]
        for j in range(k + 1, 3):
            acc -= a[k, j] * x[j]
        x[k] = acc / a[k, k]


@kernel
def mode_matrix(prm, dirs, radii, P):  # type: ignore[no-untyped-def]
    """``P`` with ``d/dt (V, phi) = P @ [V, omega*V, u]`` for fixed radii (eqs. 7, 9)."""
    N = dirs.shape[0]
    M2 = np.empty((3, 3))
    C2 = np.empty((3, 3))
    frame_matrices(prm, dirs, radii, 0.0, M2, C2)
    Minv = np.empty((3, 3))
    e = np.zeros(3)
    col = np.empty(3)
    for k in range(3):
        for i in range(3):
            e[i] = 1.0 if i == k else 0.0
        solve3(M2, e, col)
        for i in range(3):
            Minv[i, k] = col[i]
    m = prm[M]
    P.fill(0.0)
    for a in range(3):
        for b in range(3):
            acc = 0.0
            for k in range(3):
                acc += Minv[a, k] * C2[k, b]
            P[a, b] = -acc
        # -Minv @ (m S), S = [[0, -1, 0], [1, 0, 0], [0, 0, 0]]
        P[a, 3] = -(Minv[a, 1] * m)
        P[a, 4] = -(Minv[a, 0] * -m)
        P[a, 5] = 0.0
        for i in range(N):
            acc = 0.0
            for k in range(3):
                jk = dirs[i, k] if k < 2 else radii[i]
                acc += Minv[a, k] * (prm[P2] * jk)
            P[a, 6 + i] = acc
    for i in range(N):
        P[3 + i, 0] = dirs[i, 0] / prm[RW]
        P[3 + i, 1] = dirs[i, 1] / prm[RW]
        P[3 + i, 2] = radii[i] / prm[RW]


@inline_kernel
def pose_rates(y, OUT, r):  # type: ignore[no-untyped-def]
    """Eq. (2): world-frame pose rates from the body velocity, into ``OUT[r, :3]``."""
    c, s = math.cos(y[2]), math.sin(y[2])
    OUT[r, 0] = c * y[3] - s * y[4]
    OUT[r, 1] = s * y[3] + c * y[4]
    OUT[r, 2] = y[5]


@inline_kernel
def load_z(y, U, s, z):  # type: ignore[no-untyped-def]
    """``z = [V, omega V, u]`` with ``u = U[s]``."""
    vx, vy, w = y[3], y[4], y[5]
    z[0], z[1], z[2] = vx, vy, w
    z[3], z[4], z[5] = w * vx, w * vy, w * w
    for i in range(U.shape[1]):
        z[6 + i] = U[s, i]


@inline_kernel
def fixed_rhs(P, y, U, s, OUT, r, z):  # type: ignore[no-untyped-def]
    """One mode's vector field into ``OUT[r]``: ``P @ [V, omega V, u]`` with ``u = U[s]``.

    The shaft rows of ``P`` vanish beyond the velocity columns (eq. 7), so only those are
    summed (adding exact zeros would not change a bit).
    """
    load_z(y, U, s, z)
    rows, cols = P.shape
    for a in range(3):
        acc = 0.0
        for b in range(cols):
            acc += P[a, b] * z[b]
        OUT[r, 3 + a] = acc
    for a in range(3, rows):
        acc = 0.0
        for b in range(3):
            acc += P[a, b] * z[b]
        OUT[r, 3 + a] = acc
    pose_rates(y, OUT, r)


@kernel
def equivalent_radii(dirs, y, base, sliding, radii):  # type: ignore[no-untyped-def]
    """Contact radii with ``L* = -(d.v)/omega`` for the sliding wheels."""
    for i in range(base.size):
        if sliding[i]:
            radii[i] = -(dirs[i, 0] * y[3] + dirs[i, 1] * y[4]) / y[5]
        else:
            radii[i] = base[i]


@kernel
def shaft_rates(prm, dirs, y, radii, sliding, OUT, r):  # type: ignore[no-untyped-def]
    """Eq. (7)'s shaft rates into ``OUT[r, 6:]``, zero for sliding wheels."""
    for i in range(radii.size):
        if sliding[i]:
            OUT[r, 6 + i] = 0.0
        else:
            OUT[r, 6 + i] = (dirs[i, 0] * y[3] + dirs[i, 1] * y[4] + radii[i] * y[5]) / prm[RW]


@kernel
def sliding_rhs(prm, dirs, base, sliding, y, U, s, OUT, r):  # type: ignore[no-untyped-def]
    """Eq. (9) with the equivalent radius of each sliding wheel (NaN where it is not finite)."""
    N = base.size
    radii = np.empty(N)
    equivalent_radii(dirs, y, base, sliding, radii)
    for i in range(N):
        if not math.isfinite(radii[i]):
            for j in range(OUT.shape[1]):
                OUT[r, j] = np.nan
            return
    M2 = np.empty((3, 3))
    C2 = np.empty((3, 3))
    frame_matrices(prm, dirs, radii, y[5], M2, C2)
    rhs3 = np.empty(3)
    for a in range(3):
        acc = 0.0
        for i in range(N):
            ja = dirs[i, a] if a < 2 else radii[i]
            acc += prm[P2] * ja * U[s, i]
        rhs3[a] = acc - (C2[a, 0] * y[3] + C2[a, 1] * y[4] + C2[a, 2] * y[5])
    vdot = np.empty(3)
    solve3(M2, rhs3, vdot)
    OUT[r, 3], OUT[r, 4], OUT[r, 5] = vdot[0], vdot[1], vdot[2]
    shaft_rates(prm, dirs, y, radii, sliding, OUT, r)
    pose_rates(y, OUT, r)


@kernel
def filippov_rhs(prm, dirs, base, sliding, Pst, idx, L_lo, L_up, k, y, U, s, OUT, r, z):  # type: ignore[no-untyped-def]
    """Filippov's convex combination of the corner modes whose shaft rates cancel."""
    N = base.size
    radii = np.empty(N)
    equivalent_radii(dirs, y, base, sliding, radii)
    load_z(y, U, s, z)
    acc3 = np.zeros(3)
    cols = Pst.shape[2]
    for c in range(1 << k):
        weight = 1.0
        for j in range(k):
            lam = (L_up[j] - radii[idx[j]]) / (L_up[j] - L_lo[j])
            weight *= (1.0 - lam) if (c >> (k - 1 - j)) & 1 else lam
        for a in range(3):
            acc = 0.0
            for b in range(cols):
                acc += Pst[c, a, b] * z[b]
            acc3[a] += weight * acc
    OUT[r, 3], OUT[r, 4], OUT[r, 5] = acc3[0], acc3[1], acc3[2]
    shaft_rates(prm, dirs, y, radii, sliding, OUT, r)
    pose_rates(y, OUT, r)


@kernel
def interpolate(T, Us, t, U, j):  # type: ignore[no-untyped-def]
    """``U[j] = `` the samples ``Us`` (N, K) at ``T`` interpolated linearly at ``t``."""
    K = T.size
    if t <= T[0] or t >= T[K - 1]:
        edge = 0 if t <= T[0] else K - 1
        for i in range(Us.shape[0]):
            U[j, i] = Us[i, edge]
        return
    lo, hi = 0, K - 1
    while hi - lo > 1:  # T[lo] <= t < T[hi]
        mid = (lo + hi) // 2
        if T[mid] <= t:
            lo = mid
        else:
            hi = mid
    for i in range(Us.shape[0]):
        slope = (Us[i, hi] - Us[i, lo]) / (T[hi] - T[lo])
        U[j, i] = slope * (t - T[lo]) + Us[i, lo]


@kernel
def input_at(inp, times, U):  # type: ignore[no-untyped-def]
    """Fill ``U`` (len(times), N) with the built-in input at ``times``.

    ``inp = (kind, fpar, coef, K_acc, K_damp, K_cor, T, Us)``: a circle's inverse dynamics
    (``coef @ [1, cos chi, sin chi]``, ``chi = fpar[0] t + fpar[1]``), a line's
    (``fpar = start, rate``; ``K_acc Vdot + K_damp V + omega K_cor V``), constant voltages
    (``Us[:, 0]``), or samples ``Us`` at ``T`` interpolated linearly.
    """
    kind, fpar, coef, K_acc, K_damp, K_cor, T, Us = inp
    N = U.shape[1]
    for j in range(times.size):
        t = times[j]
        if kind[0] == HARMONIC:
            chi = fpar[0] * t + fpar[1]
            cc, ss = math.cos(chi), math.sin(chi)
            for i in range(N):
                U[j, i] = coef[i, 0] * 1.0 + coef[i, 1] * cc + coef[i, 2] * ss
        elif kind[0] == LINE:
            th = fpar[2] + fpar[5] * t
            c, s = math.cos(th), math.sin(th)
            qd0, qd1, qd2 = fpar[3], fpar[4], fpar[5]
            V0 = c * qd0 + s * qd1
            V1 = -s * qd0 + c * qd1
            V2 = qd2
            D0 = c * 0.0 + s * 0.0 + qd2 * V1
            D1 = -s * 0.0 + c * 0.0 - qd2 * V0
            D2 = 0.0
            for i in range(N):
                acc = K_acc[i, 0] * D0 + K_acc[i, 1] * D1 + K_acc[i, 2] * D2
                damp = K_damp[i, 0] * V0 + K_damp[i, 1] * V1 + K_damp[i, 2] * V2
                cor = K_cor[i, 0] * V0 + K_cor[i, 1] * V1 + K_cor[i, 2] * V2
                U[j, i] = acc + damp + V2 * cor
        elif kind[0] == CONSTANT:
            for i in range(N):
                U[j, i] = Us[i, 0]
        else:
            interpolate(T, Us, t, U, j)
